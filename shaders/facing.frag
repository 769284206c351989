#version 450
// Front faces white, back faces red (facing.geom decided which is which).
layout(location = 0) in vec3 world_normal;
layout(location = 1) flat in uint front;
layout(location = 0) out vec4 out_color;

void main()
{
    out_color = front != 0u ? vec4(1.0) : vec4(1.0, 0.0, 0.0, 1.0);
}
