// wavelod-view: renders a .wlod asset headless (offscreen, PNGs out), every frame through the
// runtime's view-dependent update, on any Vulkan 1.3 device: lavapipe when there is no GPU.
#include "config.h"
#include "renderer.h"
#include "scene.h"
#ifdef WAVELOD_HAS_WINDOW
#include "window.h"
#endif

#include <glm/geometric.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

using namespace wavelod;
using namespace wavelod::sample;

namespace
{

const char* kUsage =
    "usage: wavelod-view ASSET --out DIR [--camera \"eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG\" | --orbit N "
    "|\n"
    "                    --flythrough N [--strip] | --figure7] [--size WxH] [--tolerance PX] [--wireframe]\n"
    "                    [--hysteresis H] [--exact-bounds] [--stream BYTES] [--validation] [--json]\n"
    "       wavelod-view ASSET --window [--size WxH] [--tolerance PX] [--wireframe] [--morph N] [--frames N] "
    "[--exact-bounds]\n"
    "                    [--json]\n"
    "\n"
    "Renders ASSET offscreen and writes DIR/frame_NNNN.png. Each frame runs the runtime's view-dependent\n"
    "update (a vertex is refined while its error projects above the tolerance, default 1 pixel), writes\n"
    "only the patches that changed, and draws with depth test and lighting. Per frame it reports the\n"
    "triangles, the LOD update time, the bytes written for upload and the draw time.\n"
    "  --camera      one frame from that camera (target defaults to the model's centre, fov to 45)\n"
    "  --orbit N     N frames around the model (the default: one frame)\n"
    "  --flythrough N  N frames from far away to close by; --strip also writes DIR/strip.png\n"
    "  --figure7     the paper's Fig. 7: the mesh at 0, 20, 40, 60 and 100% of its triangles, side by\n"
    "                side with wireframe, into DIR/figure7.png\n"
    "  --size WxH    image size (default 800x600; per panel with --figure7)\n"
    "  --hysteresis H  an active vertex stays until its error falls below H times the tolerance\n"
    "                (default 0.8; 1: none, each frame as if it were the first)\n"
    "  --morph N     geomorphs: a new vertex glides from its edge's midpoint to its place over N\n"
    "                frames (default: 1, it appears in place; 8 in a window)\n"
    "  --exact-bounds  error bounds measured instead of summed (the runtime's kLoadExactBounds):\n"
    "                1.6-2.9 times fewer triangles for the same tolerance, slower to load\n"
    "  --stream BYTES  start from the asset's base (its coarse first chunk) and receive BYTES more\n"
    "                before each frame\n"
    "                (kLoadPartialLevels: each chunk drawn as it arrives, the rest of its level at\n"
    "                its predictions); with --camera, frames until the whole asset has arrived\n"
    "  --validation  enable the Khronos validation layer (on by default in debug builds)\n"
    "  --window      interactive, where a display exists: drag to orbit, scroll to zoom, + and - change\n"
    "                the tolerance, W toggles the wireframe, Esc quits; --frames N stops after N frames\n"
    "The device is the first GPU, else lavapipe; WAVELOD_DEVICE=NAME picks another by name.\n";

[[noreturn]] void usage(const std::string& message)
{
    std::fprintf(stderr, "wavelod-view: %s\n\n%s", message.c_str(), kUsage);
    std::exit(2);
}

bool parseVector(const std::string& text, glm::vec3& v)
{
    char extra;
    return std::sscanf(text.c_str(), "%f,%f,%f%c", &v.x, &v.y, &v.z, &extra) == 3 && std::isfinite(v.x) &&
           std::isfinite(v.y) && std::isfinite(v.z);
}

int parseCount(const std::string& option, const std::string& text, int low, int high)
{
    char* end = nullptr;
    const long n = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || *end != 0 || n < low || n > high)
        usage(option + " must be a whole number in " + std::to_string(low) + ".." + std::to_string(high) +
              ", not '" + text + "'");
    return int(n);
}

View parseView(const std::string& text, const Scene& scene)
{
    View v;
    v.target = scene.center;
    bool has_eye = false;
    size_t at = 0;
    while (at < text.size())
    {
        size_t end = text.find(' ', at);
        if (end == std::string::npos)
            end = text.size();
        const std::string token = text.substr(at, end - at);
        at = end + 1;
        if (token.empty())
            continue;
        const size_t eq = token.find('=');
        const std::string key = token.substr(0, eq),
                          value = eq == std::string::npos ? "" : token.substr(eq + 1);
        char extra;
        if (key == "eye" && parseVector(value, v.eye))
            has_eye = true;
        else if ((key == "target" && parseVector(value, v.target)) ||
                 (key == "up" && parseVector(value, v.up)))
            continue;
        else if (key == "fov" && std::sscanf(value.c_str(), "%f%c", &v.fov_degrees, &extra) == 1 &&
                 v.fov_degrees > 0.0f && v.fov_degrees < 180.0f)
            continue;
        else
            usage("--camera: cannot read '" + token + "'");
    }
    if (!has_eye)
        usage("--camera needs eye=X,Y,Z");
    if (glm::length(v.target - v.eye) <= 0.0f || glm::length(glm::cross(v.target - v.eye, v.up)) <= 0.0f)
        usage("--camera: eye, target and up must not be aligned");
    return v;
}

struct FrameReport
{
    uint32_t triangles;
    double lod_ms, draw_ms;
    size_t upload_bytes;
    uint32_t dirty_patches;
    size_t received; // bytes of the asset given to the runtime by this frame
};

} // namespace

int main(int argc, char** argv)
{
    std::string asset_path, out, camera_text;
    int orbit = 0, flythrough = 0, window_frames = 0, morph_frames = 0; // 0: the mode's default
    int stream_bytes = 0;                                               // 0: the whole asset at once
    bool window = false;
    bool figure7 = false, wireframe = false, json = false, strip = false, exact_bounds = false;
#ifdef NDEBUG
    bool validation = false;
#else
    bool validation = true;
#endif
    uint32_t width = 800, height = 600;
    float tolerance = 1.0f, hysteresis = 0.8f;
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        auto value = [&]() -> std::string
        {
            if (i + 1 >= argc)
                usage(a + " needs a value");
            return argv[++i];
        };
        if (a == "--help" || a == "-h")
        {
            std::printf("%s", kUsage);
            return 0;
        }
        else if (a == "--out")
            out = value();
        else if (a == "--camera")
            camera_text = value();
        else if (a == "--orbit")
            orbit = parseCount(a, value(), 1, 100000);
        else if (a == "--flythrough")
            flythrough = parseCount(a, value(), 1, 100000);
        else if (a == "--figure7")
            figure7 = true;
        else if (a == "--window")
            window = true;
        else if (a == "--morph")
        {
            morph_frames = parseCount(a, value(), 1, 1000);
        }
        else if (a == "--frames")
        {
            window_frames = parseCount(a, value(), 1, 1000000);
        }
        else if (a == "--strip")
            strip = true;
        else if (a == "--stream")
            stream_bytes = parseCount(a, value(), 1, 1 << 30);
        else if (a == "--wireframe")
            wireframe = true;
        else if (a == "--validation")
            validation = true;
        else if (a == "--exact-bounds")
            exact_bounds = true;
        else if (a == "--json")
            json = true;
        else if (a == "--tolerance")
        {
            const std::string v = value();
            char* end = nullptr;
            tolerance = std::strtof(v.c_str(), &end);
            if (v.empty() || *end != 0 || !(tolerance > 0.0f) || !std::isfinite(tolerance) ||
                tolerance > 1e6f)
                usage("--tolerance must be a positive number of pixels, not '" + v + "'");
        }
        else if (a == "--hysteresis")
        {
            const std::string v = value();
            char* end = nullptr;
            hysteresis = std::strtof(v.c_str(), &end);
            if (v.empty() || *end != 0 || !(hysteresis > 0.0f) || !(hysteresis <= 1.0f))
                usage("--hysteresis must be a number in (0, 1], not '" + v + "'");
        }
        else if (a == "--size")
        {
            char extra;
            const std::string v = value();
            if (std::sscanf(v.c_str(), "%ux%u%c", &width, &height, &extra) != 2 || width < 8 || height < 8 ||
                width > 8192 || height > 8192)
                usage("--size must be WxH between 8 and 8192, not '" + v + "'");
        }
        else if (!a.empty() && a[0] == '-')
            usage("unknown option " + a);
        else if (asset_path.empty())
            asset_path = a;
        else
            usage("one asset only");
    }
    if (window)
    {
        if (asset_path.empty())
            usage("an ASSET is required");
        if (!out.empty() || !camera_text.empty() || orbit || flythrough || figure7 || strip || stream_bytes)
            usage("--window takes no --out, --camera, --orbit, --flythrough, --figure7, --strip or --stream");
#ifdef WAVELOD_HAS_WINDOW
        Scene scene;
        std::string error;
        WindowOptions options;
        options.width = width;
        options.height = height;
        options.tolerance = tolerance;
        options.wireframe = wireframe;
        options.validation = validation;
        options.frames = window_frames;
        options.morph_frames = morph_frames > 0 ? morph_frames : 8;
        WindowReport report;
        if (!loadScene(asset_path, scene, &error, exact_bounds ? kLoadExactBounds : 0u) ||
            !runWindow(scene, options, report, &error))
        {
            std::fprintf(stderr, "wavelod-view: %s\n", error.c_str());
            return 1;
        }
        if (json)
            std::printf(
                "{\"asset\":\"%s\",\"device\":\"%s\",\"window\":true,\"frames\":%d,\"median_lod_ms\":%.4f,"
                "\"median_frame_ms\":%.3f,\"last_triangles\":%u,\"validation_messages\":%u}\n",
                asset_path.c_str(), report.device.c_str(), report.frames, report.median_lod_ms,
                report.median_frame_ms, report.last_triangles, report.validation_messages);
        else
            std::printf("%s on %s: %d frames, median LOD update %.3f ms, median frame %.2f ms\n",
                        asset_path.c_str(), report.device.c_str(), report.frames, report.median_lod_ms,
                        report.median_frame_ms);
        return report.validation_messages == 0 ? 0 : 4;
#else
        std::fprintf(stderr, "wavelod-view: built without GLFW (libglfw3-dev): no --window\n");
        return 1;
#endif
    }
    if (window_frames)
        usage("--frames goes with --window");
    if (asset_path.empty() || out.empty())
        usage("an ASSET and --out DIR are required");
    if (int(!camera_text.empty()) + int(orbit > 0) + int(flythrough > 0) + int(figure7) > 1)
        usage("choose one of --camera, --orbit, --flythrough and --figure7");
    if (strip && flythrough == 0)
        usage("--strip goes with --flythrough");
    if (stream_bytes && figure7)
        usage("--stream does not go with --figure7");
    if (strip && uint64_t(width) * uint64_t(flythrough) > 32768)
        usage("--strip: the strip would be wider than 32768 pixels (fewer frames or a smaller --size)");

    Scene scene;
    std::string error;
    const uint32_t load_flags =
        (exact_bounds ? kLoadExactBounds : 0u) | (stream_bytes ? kLoadPartialLevels : 0u);
    if (!loadScene(asset_path, scene, &error, load_flags, stream_bytes > 0))
    {
        std::fprintf(stderr, "wavelod-view: %s\n", error.c_str());
        return 1;
    }
    std::error_code made;
    std::filesystem::create_directories(out, made);
    if (made || !std::filesystem::is_directory(out))
    {
        std::fprintf(stderr, "wavelod-view: %s: cannot make the output directory\n", out.c_str());
        return 1;
    }
    Renderer renderer;
    if (!createRenderer(renderer, width, height, validation, &error))
    {
        std::fprintf(stderr, "wavelod-view: %s\n", error.c_str());
        return 1;
    }
    GpuMesh mesh;
    uploadAsset(renderer, scene.asset, mesh);
    const float aspect = float(width) / float(height);
    const float background[4] = {1.0f, 1.0f, 1.0f, 1.0f};
    std::vector<Pass> passes = {{WAVELOD_MODE_SHADED, {0.72f, 0.74f, 0.78f, 1.0f}, false}};
    if (wireframe || figure7)
        passes.push_back({WAVELOD_MODE_FLAT, {0.3f, 0.33f, 0.42f, 1.0f}, true});

    std::vector<FrameReport> reports;
    std::vector<uint8_t> image, composite;
    const size_t finest = levelTriangleCount(scene.asset, getAssetInfo(scene.asset).level_count);
    // Streaming from one camera: a frame for every BYTES until the asset is whole, and one for it.
    const size_t streamed = scene.bytes.size() - scene.received;
    const int frames =
        figure7          ? 5
        : flythrough > 0 ? flythrough
        : orbit > 0      ? orbit
        : stream_bytes > 0
            ? int(std::min<size_t>((streamed + size_t(stream_bytes) - 1) / size_t(stream_bytes) + 1, 100000))
            : 1;
    const uint32_t panels = figure7 || strip ? uint32_t(frames) : 1;
    if (panels > 1)
        composite.assign(size_t(width) * panels * height * 4, 255);
    for (int f = 0; f < frames; ++f)
    {
        const View view = !camera_text.empty() ? parseView(camera_text, scene)
                          : flythrough > 0     ? flythroughView(scene, f, frames)
                                           : orbitView(scene, f, std::max(frames, 1), figure7 ? 2.2f : 2.6f);
        const glm::mat4 vp = viewProjection(scene, view, aspect);
        size_t vertex_bytes = 0;
        if (stream_bytes > 0 && f > 0)
        {
            if (!streamScene(scene, size_t(stream_bytes), &error))
            {
                std::fprintf(stderr, "wavelod-view: %s\n", error.c_str());
                return 1;
            }
            if (getAssetInfo(scene.asset).revision != mesh.revision)
                vertex_bytes = refreshAsset(scene.asset, mesh);
        }
        const auto start = std::chrono::steady_clock::now();
        LodStats stats;
        if (figure7)
        {
            const double ratios[5] = {0.0, 0.2, 0.4, 0.6, 1.0};
            stats = selectByTriangles(scene.lod, size_t(ratios[f] * double(finest)));
        }
        else
            stats = selectByView(scene.lod, lodCamera(vp, width, height, tolerance, hysteresis));
        const float morph_step = figure7 || f == 0 || morph_frames <= 1 ? 1.0f : 1.0f / float(morph_frames);
        const Upload upload = updateMesh(mesh, scene.lod, morph_step);
        const double lod_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        const View lit = figure7 ? orbitView(scene, 0, 1, 2.2f) : view;
        const double draw_ms = drawFrame(renderer, mesh, &viewProjection(scene, lit, aspect)[0][0],
                                         passes.data(), passes.size(), background, &image);
        reports.push_back(
            {stats.triangles, lod_ms, draw_ms, upload.bytes + vertex_bytes, upload.patches, scene.received});
        char name[64];
        std::snprintf(name, sizeof(name), "frame_%04d.png", f);
        if (!figure7 && !writePng((std::filesystem::path(out) / name).string(), width, height, image))
        {
            std::fprintf(stderr, "wavelod-view: %s: cannot write the image\n",
                         (std::filesystem::path(out) / name).c_str());
            return 1;
        }
        if (panels > 1)
            for (uint32_t y = 0; y < height; ++y)
                std::memcpy(&composite[(size_t(y) * width * panels + size_t(f) * width) * 4],
                            &image[size_t(y) * width * 4], size_t(width) * 4);
        if (!json)
            std::printf(
                "frame %4d: %8u triangles, LOD update %7.3f ms (%u patches, %zu bytes to upload), draw %7.2f "
                "ms%s\n",
                f, stats.triangles, lod_ms, upload.patches, upload.bytes + vertex_bytes, draw_ms,
                stream_bytes ? (", " + std::to_string(scene.received) + " bytes received").c_str() : "");
    }
    if (panels > 1)
    {
        const std::string path =
            (std::filesystem::path(out) / (figure7 ? "figure7.png" : "strip.png")).string();
        if (!writePng(path, width * panels, height, composite))
        {
            std::fprintf(stderr, "wavelod-view: %s: cannot write the image\n", path.c_str());
            return 1;
        }
        if (!json)
            std::printf("wrote %s\n", path.c_str());
    }
    if (json)
    {
        std::printf("{\"asset\":\"%s\",\"device\":\"%s\",\"cpu_device\":%s,\"width\":%u,\"height\":%u,"
                    "\"tolerance\":%g,"
                    "\"validation\":%s,\"validation_messages\":%u,\"frames\":[",
                    asset_path.c_str(), renderer.device.name.c_str(),
                    renderer.device.is_cpu ? "true" : "false", width, height, double(tolerance),
                    renderer.device.validation ? "true" : "false", renderer.device.validation_errors);
        for (size_t i = 0; i < reports.size(); ++i)
            std::printf("%s{\"triangles\":%u,\"lod_ms\":%.4f,\"upload_bytes\":%zu,\"dirty_patches\":%u,"
                        "\"draw_ms\":%.3f,\"received_bytes\":%zu}",
                        i ? "," : "", reports[i].triangles, reports[i].lod_ms, reports[i].upload_bytes,
                        reports[i].dirty_patches, reports[i].draw_ms, reports[i].received);
        std::printf("]}\n");
    }
    else
        std::printf("%s on %s%s\n", asset_path.c_str(), renderer.device.name.c_str(),
                    renderer.device.validation ? ", validation on" : "");
    const uint32_t messages = renderer.device.validation_errors;
    destroyMesh(renderer, mesh);
    destroyRenderer(renderer);
    return messages == 0 ? 0 : 4;
}
