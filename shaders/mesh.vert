#version 450
// Positions and normals come straight from the asset (wavelod::assetPositions / assetNormals);
// the view-projection matrix is the one the LOD selection used.
#extension GL_GOOGLE_include_directive : require
#include "config.h"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;

layout(push_constant) uniform Push
{
    mat4 view_projection;
    vec4 color;
    uint mode;
    uint side;
} push;

layout(location = 0) out vec3 world_normal;

void main()
{
    gl_Position = push.view_projection * vec4(position, 1.0);
    world_normal = normal;
}
