// The interactive path of wavelod-view: a GLFW window (X11 or Wayland) whose swapchain shows the
// offscreen frames. Drag to orbit, scroll to zoom, + and - change the tolerance, W toggles the
// wireframe, Esc closes. The headless path (main.cpp) is the tested one; this one runs under any
// display, Xvfb included (tests/view_test.sh runs it there when xvfb-run is installed).
#pragma once

#include "renderer.h"
#include "scene.h"

#include <string>
#include <vector>

namespace wavelod::sample
{

struct WindowOptions
{
    uint32_t width = 1280, height = 720;
    float tolerance = 1.0f;
    bool wireframe = false;
    bool validation = false;
    int frames = 0;       // stop after this many frames (0: until the window closes)
    int morph_frames = 8; // geomorphs: frames a new vertex takes to reach its place
};

struct WindowReport
{
    int frames = 0;
    double median_lod_ms = 0.0, median_frame_ms = 0.0;
    uint32_t last_triangles = 0;
    uint32_t validation_messages = 0;
    std::string device;
};

// False with a message when there is no display or no device that can present to it.
bool runWindow(Scene& scene, const WindowOptions& options, WindowReport& report, std::string* error);

} // namespace wavelod::sample
