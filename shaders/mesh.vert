#version 450
// Positions, normals and morph origins come straight from the asset (wavelod::assetPositions,
// assetNormals, assetMorphOrigins), the morph weights from the Lod (lodMorphWeights); the
// view-projection matrix is the one the LOD selection used.
#extension GL_GOOGLE_include_directive : require
#include "config.h"

layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
layout(location = 2) in vec3 morph_origin; // geomorphs: a new vertex starts at its edge's midpoint
layout(location = 3) in float morph;       // and reaches its place at 1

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
    gl_Position = push.view_projection * vec4(mix(morph_origin, position, morph), 1.0);
    world_normal = normal;
}
