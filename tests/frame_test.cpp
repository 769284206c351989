// Frame tests on a real Vulkan device (lavapipe in CI): the runtime's view-dependent mesh rendered
// by the sample renderer shows no crack from any camera, its silhouette matches the finest
// level's, golden images catch rendering changes, and the validation layer reports nothing.
#include "fixtures.h"

#include "config.h"
#include "cook.h"
#include "io/mesh_io.h"
#include "renderer.h"
#include "scene.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <unistd.h>

using namespace wavelod;
using namespace wavelod::sample;

namespace
{

constexpr uint32_t kSize = 384;

struct Fixture
{
    Scene scene;
    Renderer renderer;
    GpuMesh mesh;
    std::string error;

    // `flags`: the runtime's LoadFlags.
    explicit Fixture(bool validation = false, uint32_t flags = 0)
    {
        // The bunny cooked with the defaults, through the file path an application would use.
        const std::vector<uint8_t> bytes = cookAsset(readMesh(test::bunnyPath()), CookOptions());
        // One file per process: ctest runs the cases of this file in parallel processes.
        const std::string path =
            std::string(WAVELOD_TEST_OUTPUT_DIR) + "/frame_test_bunny_" + std::to_string(getpid()) + ".wlod";
        std::ofstream(path, std::ios::binary)
            .write(reinterpret_cast<const char*>(bytes.data()), long(bytes.size()));
        REQUIRE_MESSAGE(loadScene(path, scene, &error, flags), error);
        std::remove(path.c_str());
        REQUIRE_MESSAGE(createRenderer(renderer, kSize, kSize, validation, &error), error);
        uploadAsset(renderer, scene.asset, mesh);
    }
    ~Fixture()
    {
        destroyMesh(renderer, mesh);
        destroyRenderer(renderer);
    }

    std::vector<uint8_t> draw(const glm::mat4& vp, const Pass& pass, const float clear[4])
    {
        updateMesh(mesh, scene.lod);
        std::vector<uint8_t> image;
        drawFrame(renderer, mesh, &vp[0][0], &pass, 1, clear, &image);
        return image;
    }
};

const float kBlack[4] = {0.0f, 0.0f, 0.0f, 1.0f};

size_t countPixels(const std::vector<uint8_t>& rgba, uint8_t r, uint8_t g, uint8_t b)
{
    size_t n = 0;
    for (size_t i = 0; i < rgba.size(); i += 4)
        n += rgba[i] == r && rgba[i + 1] == g && rgba[i + 2] == b;
    return n;
}

std::vector<View> testViews(const Scene& scene)
{
    std::vector<View> views;
    for (int i = 0; i < 8; ++i)
        views.push_back(orbitView(scene, i, 8, 2.6f));
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    for (int i = 0; i < 16; ++i)
    {
        View v;
        glm::vec3 d(unit(rng), unit(rng), unit(rng));
        if (glm::length(d) < 0.2f)
            d = glm::vec3(0.0f, 0.0f, 1.0f);
        v.eye = scene.center + glm::normalize(d) * scene.radius * (1.3f + 2.5f * (unit(rng) + 1.0f));
        v.target = scene.center + glm::vec3(unit(rng), unit(rng), unit(rng)) * scene.radius * 0.3f;
        views.push_back(v);
    }
    return views;
}

// The crack test: from 24 cameras at each tolerance, no back-face pixel (a hole or a crack).
void checkNoBackFace(Fixture& f, std::initializer_list<float> tolerances, const char* name)
{
    const Pass facing{WAVELOD_MODE_FACING, {1, 1, 1, 1}, false};
    int index = 0;
    for (float tolerance : tolerances)
        for (const View& v : testViews(f.scene))
        {
            ++index;
            const glm::mat4 vp = viewProjection(f.scene, v, 1.0f);
            const LodStats stats = selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, tolerance));
            const std::vector<uint8_t> image = f.draw(vp, facing, kBlack);
            CAPTURE(tolerance);
            CAPTURE(stats.triangles);
            REQUIRE(countPixels(image, 255, 255, 255) > 1000); // the model is in view
            const size_t back = countPixels(image, 255, 0, 0);
            if (back > 0) // kept for a look: red pixels are where the surface is open
                writePng(std::string(WAVELOD_TEST_OUTPUT_DIR) + "/" + name + "_" + std::to_string(index) +
                             ".png",
                         kSize, kSize, image);
            CAPTURE(index);
            CHECK(back == 0); // and shows no back face
        }
}

} // namespace

TEST_CASE("frame: no back face shows through the view-dependent bunny, from 24 cameras and two tolerances")
{
    Fixture f;
    MESSAGE("device: " << f.renderer.device.name);
    checkNoBackFace(f, {1.0f, 4.0f}, "crack");
}

TEST_CASE("frame: no back face shows through the bunny with measured error bounds (kLoadExactBounds) either")
{
    Fixture f(false, kLoadExactBounds);
    checkNoBackFace(f, {1.0f}, "crack_exact");
}

TEST_CASE("frame: geomorphing vertices leave no crack either")
{
    Fixture f;
    const Pass facing{WAVELOD_MODE_FACING, {1, 1, 1, 1}, false};
    size_t midway = 0; // vertices drawn partway between their origin and their place, over the frames
    for (int i = 0; i < 6; ++i)
    {
        // Each step brings the camera closer: new vertices appear and start at their origins.
        const glm::mat4 vp = viewProjection(f.scene, flythroughView(f.scene, 3 + i, 10), 1.0f);
        const LodStats stats = selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, 1.0f));
        updateMesh(f.mesh, f.scene.lod, 0.25f);
        std::vector<uint8_t> image;
        drawFrame(f.renderer, f.mesh, &vp[0][0], &facing, 1, kBlack, &image);
        CAPTURE(i);
        CAPTURE(stats.activated);
        const float* t = lodMorphWeights(f.scene.lod);
        for (size_t v = 0; v < lodVertexBound(f.scene.asset); ++v)
            midway += t[v] > 0.0f && t[v] < 1.0f;
        REQUIRE(countPixels(image, 255, 255, 255) > 1000); // the model is in view
        CHECK(countPixels(image, 255, 0, 0) == 0);
    }
    CHECK(midway > 0); // the frames did draw geomorphing vertices
}

TEST_CASE("frame: the crack test sees a hole: patches left out show their back faces")
{
    // The property the test above relies on, shown failing on purpose: drop every other patch.
    Fixture f;
    const glm::mat4 vp = viewProjection(f.scene, orbitView(f.scene, 0, 1, 2.6f), 1.0f);
    selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, 1.0f));
    updateMesh(f.mesh, f.scene.lod);
    auto* commands = static_cast<VkDrawIndexedIndirectCommand*>(f.mesh.indirect.mapped);
    for (uint32_t p = 0; p < f.mesh.patches; p += 2)
        commands[p].indexCount = 0;
    std::vector<uint8_t> image;
    const Pass facing{WAVELOD_MODE_FACING, {1, 1, 1, 1}, false};
    drawFrame(f.renderer, f.mesh, &vp[0][0], &facing, 1, kBlack, &image);
    CHECK(countPixels(image, 255, 0, 0) > 1000);
}

TEST_CASE("frame: the silhouette at 1 px tolerance matches the finest level's (IoU >= 0.99)")
{
    Fixture f;
    const Pass mask{WAVELOD_MODE_FLAT, {1, 1, 1, 1}, false};
    for (const View& v : testViews(f.scene))
    {
        const glm::mat4 vp = viewProjection(f.scene, v, 1.0f);
        selectLevel(f.scene.lod, getAssetInfo(f.scene.asset).level_count);
        const std::vector<uint8_t> finest = f.draw(vp, mask, kBlack);
        const LodStats stats = selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, 1.0f));
        const std::vector<uint8_t> lod = f.draw(vp, mask, kBlack);
        size_t both = 0, either = 0;
        for (size_t i = 0; i < finest.size(); i += 4)
        {
            both += finest[i] && lod[i];
            either += finest[i] || lod[i];
        }
        const double iou = either ? double(both) / double(either) : 1.0;
        CAPTURE(stats.triangles);
        CHECK(iou >= 0.99);
    }
}

TEST_CASE("frame: golden images of the shaded bunny")
{
    // Regenerate after an intended rendering change: WAVELOD_UPDATE_GOLDEN=1 ctest -R frame
    Fixture f;
    const Pass shaded{WAVELOD_MODE_SHADED, {0.72f, 0.74f, 0.78f, 1.0f}, false};
    const float white[4] = {1, 1, 1, 1};
    const bool update = std::getenv("WAVELOD_UPDATE_GOLDEN") != nullptr;
    for (int i = 0; i < 3; ++i)
    {
        const View v = orbitView(f.scene, i, 3, 2.4f);
        const glm::mat4 vp = viewProjection(f.scene, v, 1.0f);
        selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, 1.0f));
        const std::vector<uint8_t> image = f.draw(vp, shaded, white);
        const std::string path =
            std::string(WAVELOD_GOLDEN_DIR) + "/bunny_orbit" + std::to_string(i) + ".png";
        CAPTURE(path);
        if (update)
        {
            REQUIRE(writePng(path, kSize, kSize, image));
            continue;
        }
        uint32_t w = 0, h = 0;
        std::vector<uint8_t> golden;
        REQUIRE(readPng(path, w, h, golden));
        REQUIRE(w == kSize);
        REQUIRE(h == kSize);
        // Per pixel, a channel may differ by a few levels (rasterizer and float differences between
        // devices); a pixel beyond that counts, and at most 0.5 % may.
        size_t differing = 0;
        for (size_t p = 0; p < image.size(); p += 4)
            for (int c = 0; c < 3; ++c)
                if (std::abs(int(image[p + size_t(c)]) - int(golden[p + size_t(c)])) > 12)
                {
                    ++differing;
                    break;
                }
        const double fraction = double(differing) / double(kSize * kSize);
        MESSAGE(path << ": " << fraction * 100.0 << "% of the pixels differ");
        CHECK(fraction <= 0.005);
    }
}

TEST_CASE("frame: the Khronos validation layer reports nothing over a flythrough")
{
    Fixture f(true);
    REQUIRE_MESSAGE(f.renderer.device.validation, "VK_LAYER_KHRONOS_validation is not installed");
    const Pass passes[2] = {{WAVELOD_MODE_SHADED, {0.7f, 0.7f, 0.7f, 1}, false},
                            {WAVELOD_MODE_FLAT, {0, 0, 0, 1}, true}};
    for (int i = 0; i < 6; ++i)
    {
        const glm::mat4 vp = viewProjection(f.scene, flythroughView(f.scene, i, 6), 1.0f);
        selectByView(f.scene.lod, lodCamera(vp, kSize, kSize, 1.0f));
        updateMesh(f.mesh, f.scene.lod);
        drawFrame(f.renderer, f.mesh, &vp[0][0], passes, 2, kBlack, nullptr);
    }
    CHECK(f.renderer.device.validation_errors == 0);
}
