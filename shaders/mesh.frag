#version 450
#extension GL_GOOGLE_include_directive : require
#include "config.h"

layout(push_constant) uniform Push
{
    mat4 view_projection;
    vec4 color;
    uint mode;
    uint side;
} push;

layout(location = 0) in vec3 world_normal;
layout(location = 0) out vec4 out_color;

void main()
{
    if (push.mode == WAVELOD_MODE_FLAT)
    {
        out_color = push.color;
        return;
    }
    vec3 n = normalize(world_normal);
    if (!gl_FrontFacing)
        n = -n;
    const vec3 light = normalize(vec3(WAVELOD_LIGHT_X, WAVELOD_LIGHT_Y, WAVELOD_LIGHT_Z));
    const float diffuse = max(dot(n, light), 0.0);
    out_color = vec4(push.color.rgb * (WAVELOD_AMBIENT + (1.0 - WAVELOD_AMBIENT) * diffuse), 1.0);
}
