// What the viewer and the frame tests share: an asset loaded from a file with its Lod, cameras
// around it, and the view-projection matrices in both forms (the Camera the runtime selects with,
// the matrix the renderer draws with: the same one).
#pragma once

#include "wavelod/wavelod.h"

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>

#include <string>
#include <vector>

namespace wavelod::sample
{

struct Scene
{
    std::vector<char> bytes;
    size_t received = 0; // of `bytes`, what the asset was given (all of them unless streaming)
    std::string path;
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    glm::vec3 center{0.0f};
    float radius = 1.0f; // of the bounding sphere around the bounding box

    Scene() = default;
    Scene(const Scene&) = delete;
    Scene& operator=(const Scene&) = delete;
    ~Scene();
};

// Loads `path` (with the runtime's LoadFlags `flags`) and creates its Lod; false with a one-line
// message naming the file otherwise. With `base_only`, only the asset's prefix up to its base
// section is loaded (kLoadPrefix, with `flags`): the rest streams in later (streamScene).
bool loadScene(const std::string& path, Scene& scene, std::string* error, uint32_t flags = 0,
               bool base_only = false);

// Streams `more` bytes of the file into the asset (up to its end); false with a message when the
// runtime refuses them.
bool streamScene(Scene& scene, size_t more, std::string* error);

struct View
{
    glm::vec3 eye, target, up{0.0f, 1.0f, 0.0f};
    float fov_degrees = 45.0f;
};

// Vulkan clip space (depth 0..1), column-major, for a viewport of the given aspect.
glm::mat4 viewProjection(const Scene& scene, const View& view, float aspect);
Camera lodCamera(const glm::mat4& view_projection, uint32_t width, uint32_t height, float tolerance,
                 float hysteresis = 0.8f);

// Frame i of n around the model at `distance` bounding radii, 20 degrees above the horizon.
View orbitView(const Scene& scene, int i, int n, float distance = 2.6f);
// Frame i of n from 12 radii away down to 0.5, swinging around the model: detail follows.
View flythroughView(const Scene& scene, int i, int n);

} // namespace wavelod::sample
