#include "scene.h"

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/trigonometric.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace wavelod::sample
{

Scene::~Scene()
{
    destroyLod(lod);
    destroyAsset(asset);
}

bool loadScene(const std::string& path, Scene& scene, std::string* error, uint32_t flags, bool base_only)
{
    std::ifstream file(path, std::ios::binary);
    if (!file)
    {
        *error = path + ": cannot open the file";
        return false;
    }
    scene.bytes.assign(std::istreambuf_iterator<char>(file), std::istreambuf_iterator<char>());
    scene.path = path;
    scene.received = scene.bytes.size();
    if (base_only)
    {
        // The first prefix point: the base's first chunk when its positions come coarse first.
        uint64_t base_ends[2];
        scene.received = levelChunkPrefixBytes(scene.bytes.data(), scene.bytes.size(), 0, base_ends, 2) > 0
                             ? size_t(base_ends[0])
                             : 0;
        if (scene.received == 0)
            scene.received = scene.bytes.size(); // not an asset: the load below says why
        flags |= kLoadPrefix;
    }
    ErrorInfo info;
    if (loadAsset(scene.bytes.data(), scene.received, flags, &scene.asset, &info) != Status::ok ||
        createLod(scene.asset, &scene.lod, &info) != Status::ok)
    {
        *error = path + ": " + info.message;
        return false;
    }
    const AssetInfo a = getAssetInfo(scene.asset);
    const glm::vec3 lo(a.bounds_min[0], a.bounds_min[1], a.bounds_min[2]);
    const glm::vec3 hi(a.bounds_max[0], a.bounds_max[1], a.bounds_max[2]);
    scene.center = (lo + hi) * 0.5f;
    scene.radius = std::max(glm::length(hi - lo) * 0.5f, 1e-6f);
    return true;
}

bool streamScene(Scene& scene, size_t more, std::string* error)
{
    scene.received = scene.bytes.size() - scene.received > more ? scene.received + more : scene.bytes.size();
    ErrorInfo info;
    if (streamAsset(scene.asset, scene.bytes.data(), scene.received, &info) != Status::ok)
    {
        *error = scene.path + ": " + info.message;
        return false;
    }
    return true;
}

glm::mat4 viewProjection(const Scene& scene, const View& view, float aspect)
{
    const float distance = glm::length(view.eye - scene.center);
    const float near_plane = std::max(distance - scene.radius, scene.radius * 1e-3f);
    const float far_plane = distance + scene.radius * 2.0f;
    return glm::perspectiveRH_ZO(glm::radians(view.fov_degrees), aspect, near_plane, far_plane) *
           glm::lookAt(view.eye, view.target, view.up);
}

Camera lodCamera(const glm::mat4& vp, uint32_t width, uint32_t height, float tolerance, float hysteresis)
{
    return makeCamera(&vp[0][0], float(width), float(height), tolerance, hysteresis);
}

View orbitView(const Scene& scene, int i, int n, float distance)
{
    const float angle = 2.0f * 3.14159265f * float(i) / float(std::max(n, 1));
    const float elevation = glm::radians(20.0f);
    View v;
    v.target = scene.center;
    v.eye = scene.center + scene.radius * distance *
                               glm::vec3(std::sin(angle) * std::cos(elevation), std::sin(elevation),
                                         std::cos(angle) * std::cos(elevation));
    return v;
}

View flythroughView(const Scene& scene, int i, int n)
{
    const float t = n > 1 ? float(i) / float(n - 1) : 0.0f;
    const float distance = 12.0f * std::pow(0.5f / 12.0f, t);
    const float angle = 1.2f * t - 0.4f;
    View v;
    v.target = scene.center + glm::vec3(0.25f, 0.1f, 0.0f) * scene.radius * t;
    v.eye = scene.center + scene.radius * distance * glm::vec3(std::sin(angle), 0.25f, std::cos(angle));
    return v;
}

} // namespace wavelod::sample
