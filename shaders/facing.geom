#version 450
// The crack test's facing, decided per triangle from its unsnapped clip-space corners (counter-
// clockwise in y-up NDC is front): the rasterizer's own decision, made after snapping the corners
// to its sub-pixel grid, can flip a sliver at a silhouette and would show a back face where there
// is none. `side` keeps one side per draw, so front faces can be drawn over back faces.
#extension GL_GOOGLE_include_directive : require
#include "config.h"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

layout(push_constant) uniform Push
{
    mat4 view_projection;
    vec4 color;
    uint mode;
    uint side; // 0: back faces only, 1: front faces only
} push;

layout(location = 0) in vec3 normal_in[];
layout(location = 0) out vec3 world_normal;
layout(location = 1) flat out uint front;

void main()
{
    vec2 p[3];
    bool behind = false;
    for (int i = 0; i < 3; ++i)
    {
        behind = behind || gl_in[i].gl_Position.w <= 0.0;
        p[i] = gl_in[i].gl_Position.xy / gl_in[i].gl_Position.w;
    }
    const float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[1].y - p[0].y) * (p[2].x - p[0].x);
    const uint is_front = (behind || area > 0.0) ? 1u : 0u;
    if (is_front != push.side)
        return;
    for (int i = 0; i < 3; ++i)
    {
        gl_Position = gl_in[i].gl_Position;
        world_normal = normal_in[i];
        front = is_front;
        EmitVertex();
    }
    EndPrimitive();
}
