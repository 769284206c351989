// Constants shared by the sample renderer (C++) and its shaders (GLSL): #define only, so that both
// languages read the same file. Each says why it has its value.
#ifndef WAVELOD_SHADER_CONFIG_H
#define WAVELOD_SHADER_CONFIG_H

// What the fragment shader writes (push constant `mode`).
#define WAVELOD_MODE_SHADED 0u    // diffuse lighting of the interpolated normal, both sides lit
#define WAVELOD_MODE_FACING 1u    // front faces white, back faces red: on a closed mesh seen from
                                  // outside, any red pixel is a hole or a crack (facing.geom/.frag)
#define WAVELOD_MODE_FLAT 2u      // the push constant colour: silhouette masks and wireframe lines

// A light from the upper left behind the viewer, in world space (the models are y-up), and enough
// ambient light that faces turned away from it keep their shape.
#define WAVELOD_LIGHT_X -0.35
#define WAVELOD_LIGHT_Y 0.8
#define WAVELOD_LIGHT_Z 0.5
#define WAVELOD_AMBIENT 0.25

#endif
