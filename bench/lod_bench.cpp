// The runtime's LOD on a 1-million-triangle cook (the subdivided bunny of bench_meshes.h):
// - rebuilding the full finest level (selection + emission) against memcpy of the same output
//   bytes, in the same run;
// - a flythrough from close to far: per frame the view-dependent update (selection and the
//   rewrite of the dirty patches), its median time and triangles; the same path at five times the
//   frame rate, and from far to close at both rates; all four at 2560x1440 too;
// - a still camera's frame against a full rebuild;
// - along the same path, the triangles of the coarsest meshoptimizer LOD (meshopt_simplify at
//   halving ratios) whose measured error (two-sided Hausdorff to the input) passes the same pixel
//   tolerance, beside the view-dependent mesh's;
// - the same flythrough with the asset loaded with kLoadExactBounds (measured error bounds), and
//   its timed paths at 3840x2160, where its frames pass through 200,000 triangles;
// - on request, wavelod's decimator as discrete LODs along the same path, beside the chain.
//
//   build/bin/lod_bench [google benchmark flags]
//   WAVELOD_BENCH_BASE_RATIO=0.001 build/bin/lod_bench   (the base at 0.1 % instead of the default: 1 %, at
//   most 2,000)
//   WAVELOD_BENCH_DECIMATOR_CHAIN=1 build/bin/lod_bench  (also wavelod's decimator as discrete LODs along
//   the flythrough: a few minutes more)
#include "bench_meshes.h"
#include "bench_report.h"
#include "cook.h"
#include "decimate.h"
#include "distance.h"
#include "lod_internal.h"

#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include <benchmark/benchmark.h>
#include <malloc.h>
#include <meshoptimizer.h>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <tuple>

using namespace wavelod;

namespace
{

constexpr float kTolerance = 1.0f; // pixels
constexpr float kWidth = 1920.0f, kHeight = 1080.0f, kFov = 60.0f;

struct Scene
{
    Mesh input;
    std::vector<uint8_t> bytes;
    Asset* asset = nullptr;
    Asset* exact = nullptr; // the same bytes loaded with kLoadExactBounds
    double load_ms = 0.0, exact_load_ms = 0.0;
    glm::vec3 center{0.0f};
    float diagonal = 0.0f;
};

Scene& scene()
{
    static Scene s = []
    {
        Scene x;
        x.input = bench::subdividedBunny();
        CookOptions options;
        if (const char* ratio = std::getenv("WAVELOD_BENCH_BASE_RATIO")) // to try other bases
        {
            options.decimate.target_ratio = std::atof(ratio);
            options.decimate.max_ratio_triangles = 0;
        }
        x.bytes = cookAsset(x.input, options);
        for (int round = 0; round < 2; ++round) // the first round warms the heap: the second counts
            for (Asset** a : {&x.asset, &x.exact})
            {
                if (*a)
                    destroyAsset(*a);
                const auto start = std::chrono::steady_clock::now();
                if (loadAsset(x.bytes.data(), x.bytes.size(), a == &x.exact ? kLoadExactBounds : 0u, a,
                              nullptr) != Status::ok)
                    std::abort();
                (a == &x.exact ? x.exact_load_ms : x.load_ms) =
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                        .count();
            }
        const Bounds b = computeBounds(x.input);
        x.center = (b.min + b.max) * 0.5f;
        x.diagonal = float(b.diagonal());
        return x;
    }();
    return s;
}

// A viewport of `height` lines (16:9).
Camera cameraAt(const glm::vec3& eye, const glm::vec3& target, float height = kHeight,
                float hysteresis = 0.8f)
{
    const Scene& s = scene();
    const float width = height * (kWidth / kHeight);
    const glm::mat4 vp =
        glm::perspective(glm::radians(kFov), width / height, s.diagonal * 1e-4f, s.diagonal * 1e3f) *
        glm::lookAt(eye, target, glm::vec3(0, 1, 0));
    return makeCamera(&vp[0][0], width, height, kTolerance, hysteresis);
}

// Frame f of n: from 0.35 diagonals in front of the model (close, off-centre) out to 12 diagonals,
// circling a little, always looking near the centre; with `approach`, the same path from far to
// close.
std::pair<glm::vec3, glm::vec3> flythrough(int f, int n, bool approach = false)
{
    const Scene& s = scene();
    const float t = approach ? 1.0f - float(f) / float(n - 1) : float(f) / float(n - 1);
    const float distance = s.diagonal * (0.35f * std::pow(12.0f / 0.35f, t));
    const float angle = 0.6f * t + 0.3f;
    const glm::vec3 eye = s.center + distance * glm::vec3(std::sin(angle), 0.15f, std::cos(angle));
    const glm::vec3 target = s.center + glm::vec3(0.08f, 0.05f, 0.0f) * s.diagonal * (1.0f - t);
    return {eye, target};
}

void baselineMemcpyOfOutput(benchmark::State& state)
{
    const size_t bytes = lodTriangleBound(scene().asset) * 3 * sizeof(uint32_t);
    std::vector<uint8_t> from(bytes, 1), to(bytes);
    for (auto _ : state)
    {
        std::memcpy(to.data(), from.data(), bytes);
        benchmark::DoNotOptimize(to.data());
        benchmark::ClobberMemory();
    }
    state.SetBytesProcessed(int64_t(state.iterations() * bytes));
}

void rebuildFinestLevel(benchmark::State& state)
{
    Lod* lod = nullptr;
    createLod(scene().asset, &lod, nullptr);
    std::vector<uint32_t> indices(lodTriangleBound(scene().asset) * 3);
    size_t triangles = 0;
    for (auto _ : state)
    {
        // From the base mesh every time: the whole level is new.
        state.PauseTiming();
        selectLevel(lod, 0);
        state.ResumeTiming();
        selectByTriangles(lod, lodTriangleBound(scene().asset));
        triangles = emitTriangles(lod, indices.data());
        benchmark::DoNotOptimize(indices.data());
    }
    state.counters["triangles"] = double(triangles);
    state.SetBytesProcessed(int64_t(state.iterations() * triangles * 12));
    destroyLod(lod);
}

void emitFinestLevel(benchmark::State& state)
{
    Lod* lod = nullptr;
    createLod(scene().asset, &lod, nullptr);
    selectByTriangles(lod, lodTriangleBound(scene().asset));
    std::vector<uint32_t> indices(lodTriangleBound(scene().asset) * 3);
    size_t triangles = 0;
    for (auto _ : state)
    {
        triangles = emitTriangles(lod, indices.data());
        benchmark::DoNotOptimize(indices.data());
    }
    state.SetBytesProcessed(int64_t(state.iterations() * triangles * 12));
    destroyLod(lod);
}

// The view-dependent frame, still camera: selection and the patch rewrite (nothing is dirty).
void stillCameraFrame(benchmark::State& state)
{
    Lod* lod = nullptr;
    createLod(scene().asset, &lod, nullptr);
    const auto [eye, target] = flythrough(10, 60);
    const Camera camera = cameraAt(eye, target);
    const size_t patches = lodPatchCount(scene().asset);
    std::vector<uint32_t> indices(lodPatchCapacity(scene().asset) * patches * 3), counts(patches);
    selectByView(lod, camera);
    emitPatches(lod, indices.data(), counts.data(), nullptr);
    LodStats stats{};
    for (auto _ : state)
    {
        stats = selectByView(lod, camera);
        benchmark::DoNotOptimize(emitPatches(lod, indices.data(), counts.data(), nullptr));
    }
    state.counters["triangles"] = double(stats.triangles);
    destroyLod(lod);
}

struct DiscreteLod
{
    size_t triangles;
    float estimate;  // absolute: meshoptimizer's own estimate of the level's error
    float hausdorff; // absolute: the level's two-sided Hausdorff distance to the input, measured
};

// A meshoptimizer LOD chain: the input, then each level simplified to half of the one before,
// each measured against the input as every distance in the project is (`compareMeshes`): its
// estimate is printed beside, but is not what a level is judged by (it comes out 1.8-5.3 times
// below the measured distance on this input).
std::vector<DiscreteLod> lodChain(const Mesh& m)
{
    std::vector<DiscreteLod> chain{{m.triangleCount(), 0.0f, 0.0f}};
    const float scale = meshopt_simplifyScale(&m.positions[0].x, m.positions.size(), sizeof(glm::vec3));
    std::vector<uint32_t> indices = m.indices, out(m.indices.size());
    Mesh level;
    level.positions = m.positions;
    std::printf("\nmeshoptimizer LOD chain (two-sided Hausdorff to the input, %d samples a side):\n", 200000);
    std::printf("%10s %14s %14s\n", "triangles", "estimate", "measured");
    for (int j = 1; j <= 12 && indices.size() > 300; ++j)
    {
        float error = 0.0f;
        out.resize(meshopt_simplify(out.data(), m.indices.data(), m.indices.size(), &m.positions[0].x,
                                    m.positions.size(), sizeof(glm::vec3), indices.size() / 2 / 3 * 3, 1.0f,
                                    0, &error));
        indices = out;
        out.resize(m.indices.size());
        level.indices = indices;
        const double hausdorff = compareMeshes(m, level, {200000}).hausdorff;
        chain.push_back({indices.size() / 3, error * scale, float(hausdorff)});
        std::printf("%10zu %14.6g %14.6g\n", indices.size() / 3, double(error * scale), hausdorff);
    }
    return chain;
}

// What a better simplifier would do as discrete LODs: wavelod's own decimator (the base mesh's, run
// to the chain's counts and to 1/sqrt(2) of each, from the input every time), each level measured
// like the chain's. Only for the levels of at most 300,000 triangles: the close frames are the
// view-dependent mesh's already. It takes a few minutes, so only with WAVELOD_BENCH_DECIMATOR_CHAIN
// set.
std::vector<DiscreteLod> decimatorChain(const Mesh& m, const std::vector<DiscreteLod>& chain)
{
    std::vector<DiscreteLod> levels{{m.triangleCount(), 0.0f, 0.0f}};
    std::printf("\nwavelod's decimator as discrete LODs (two-sided Hausdorff to the input, %d samples a side):\n",
                200000);
    std::printf("%10s %14s\n", "triangles", "measured");
    for (const DiscreteLod& l : chain)
        for (const double fraction : {1.0, 0.5 * std::sqrt(2.0)})
        {
            if (l.triangles > 300000 || l.triangles == m.triangleCount())
                continue;
            DecimateOptions options;
            options.target_triangles = size_t(double(l.triangles) * fraction);
            const BaseMesh base = decimate(m, options);
            const double hausdorff = compareMeshes(m, base.mesh, {200000}).hausdorff;
            levels.push_back({base.mesh.triangleCount(), 0.0f, float(hausdorff)});
            std::printf("%10zu %14.6g\n", base.mesh.triangleCount(), hausdorff);
        }
    return levels;
}

struct Frame
{
    glm::vec3 eye;
    LodStats stats;
    double ms;
};

// The flythrough in `count` frames, each timed: the view-dependent update and the rewrite of the
// dirty patches. With `decide_all`, every frame decides every vertex again (as after a camera
// cut): the baseline the incremental update is measured against, with the same selections.
std::vector<Frame> timeFlythrough(const Asset* asset, int count, bool decide_all, bool approach = false,
                                  float height = kHeight, float hysteresis = 0.8f)
{
    Lod* lod = nullptr;
    createLod(asset, &lod, nullptr);
    detail::setDecideEverything(lod, decide_all);
    const size_t patches = lodPatchCount(asset);
    std::vector<uint32_t> indices(lodPatchCapacity(asset) * patches * 3), counts(patches);
    std::vector<Frame> frames;
    for (int f = 0; f < count; ++f)
    {
        const auto [eye, target] = flythrough(f, count, approach);
        const Camera camera = cameraAt(eye, target, height, hysteresis);
        const auto start = std::chrono::steady_clock::now();
        const LodStats stats = selectByView(lod, camera);
        emitPatches(lod, indices.data(), counts.data(), nullptr);
        frames.push_back(
            {eye, stats,
             std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count()});
    }
    destroyLod(lod);
    return frames;
}

// The figure: the median update of the frames with about 200,000 triangles.
double medianNear200k(const std::vector<Frame>& frames, size_t* count = nullptr)
{
    std::vector<double> ms;
    for (const Frame& f : frames)
        if (f.stats.triangles >= 150000 && f.stats.triangles <= 250000)
            ms.push_back(f.ms);
    if (count)
        *count = ms.size();
    if (ms.empty())
        return 0.0;
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

void flythroughTable()
{
    Scene& s = scene();
    // The frames first, timed; the meshoptimizer chain after (its measurements would leave the
    // caches to the frames' disadvantage). The same path at five times the frame rate too (the
    // incremental update's cost follows the camera's motion per frame), and from far to close
    // (activations instead of removals, frustum planes closing in instead of moving out).
    constexpr int kFrames = 120;
    // At 1080 lines the paths from far to close never reach 150,000 triangles at 1 px: the same
    // four paths at 1440 lines too, whose frames pass through 200,000 triangles both ways.
    // With measured bounds (kLoadExactBounds) the frames at 1080 and 1440 lines stay under
    // 150,000 triangles: its paths at 2160 lines.
    struct TimedPath
    {
        const char* label;
        int count;
        bool approach;
        float height;
        bool exact;
        std::vector<Frame> incremental, all;
    };
    std::vector<TimedPath> timed = {
        {"120 frames (2 s at 60 Hz)", kFrames, false, kHeight, false, {}, {}},
        {"600 frames (10 s at 60 Hz)", 5 * kFrames, false, kHeight, false, {}, {}},
        {"120 frames, far to close", kFrames, true, kHeight, false, {}, {}},
        {"600 frames, far to close", 5 * kFrames, true, kHeight, false, {}, {}},
        {"2560x1440, 120 frames", kFrames, false, 1440.0f, false, {}, {}},
        {"2560x1440, 600 frames", 5 * kFrames, false, 1440.0f, false, {}, {}},
        {"2560x1440, 120 frames, far to close", kFrames, true, 1440.0f, false, {}, {}},
        {"2560x1440, 600 frames, far to close", 5 * kFrames, true, 1440.0f, false, {}, {}},
        {"measured bounds, 3840x2160, 120 frames", kFrames, false, 2160.0f, true, {}, {}},
        {"measured bounds, 3840x2160, 600 frames", 5 * kFrames, false, 2160.0f, true, {}, {}},
        {"measured bounds, 3840x2160, 120 frames, far to close", kFrames, true, 2160.0f, true, {}, {}},
        {"measured bounds, 3840x2160, 600 frames, far to close", 5 * kFrames, true, 2160.0f, true, {}, {}},
    };
    for (TimedPath& t : timed)
    {
        const Asset* asset = t.exact ? s.exact : s.asset;
        t.incremental = timeFlythrough(asset, t.count, false, t.approach, t.height);
        t.all = timeFlythrough(asset, t.count, true, t.approach, t.height);
    }
    const std::vector<Frame>& frames = timed[0].incremental; // the table's path
    // The same path without hysteresis (1: a vertex goes as soon as its error projects under the
    // tolerance), as the chain is judged: the default's 0.8 keeps detail longer while receding.
    const std::vector<Frame> frames_no_hysteresis =
        timeFlythrough(s.asset, kFrames, false, false, kHeight, 1.0f);
    // Both with measured bounds.
    const std::vector<Frame> exact = timeFlythrough(s.exact, kFrames, false);
    const std::vector<Frame> exact_no_hysteresis =
        timeFlythrough(s.exact, kFrames, false, false, kHeight, 1.0f);

    const std::vector<DiscreteLod> chain = lodChain(s.input);
    const std::vector<DiscreteLod> decimated =
        std::getenv("WAVELOD_BENCH_DECIMATOR_CHAIN") ? decimatorChain(s.input, chain) : std::vector<DiscreteLod>();
    {
        // The view-dependent mesh's error bound is relative to the finest level; how far that is
        // from the input, measured the same way as the chain.
        const uint32_t finest = getAssetInfo(s.asset).levels_loaded;
        const DistanceReport r = compareMeshes(s.input, levelMesh(s.asset, finest), {200000});
        std::printf("wavelod's finest level (%zu triangles): two-sided Hausdorff %.6g to the input\n",
                    levelTriangleCount(s.asset, finest), r.hausdorff);
    }
    const glm::mat4 projection = glm::perspective(glm::radians(kFov), kWidth / kHeight, 0.01f, 100.0f);
    const float pixels_per_unit = projection[1][1] * kHeight * 0.5f; // at distance 1
    const Bounds b = computeBounds(s.input);

    std::printf("\nflythrough, %d frames, %gx%g, tolerance %g px (every 10th frame shown):\n", kFrames,
                kWidth, kHeight, kTolerance);
    std::printf("%6s %10s %12s %12s %10s %14s %10s %14s %8s %14s %10s %8s %14s\n", "frame", "distance",
                "wavelod", "meshopt LOD", "ratio", "(by estimate)", "update ms", "dirty patches", "changed",
                "no hysteresis", "measured", "m. ratio", "no hysteresis");
    if (!decimated.empty())
        std::printf("(last two columns: wavelod's decimator as discrete LODs, and the fewer of it and the measured "
                    "bounds' mesh)\n");
    size_t worse = 0, worse_by_estimate = 0, worse_no_hysteresis = 0, worse_exact = 0, worse_exact_plain = 0;
    size_t worse_decimated = 0, worse_hybrid = 0;
    std::vector<double> frame_ms;
    std::vector<size_t> frame_triangles;
    for (int f = 0; f < kFrames; ++f)
    {
        const Frame& frame = frames[size_t(f)];
        const LodStats& stats = frame.stats;
        frame_ms.push_back(frame.ms);
        frame_triangles.push_back(stats.triangles);
        // The discrete LOD a game would pick: the coarsest whose error, seen at the nearest point of
        // the bounding box, stays under the tolerance.
        const glm::vec3 nearest = glm::clamp(frame.eye, b.min, b.max);
        const float d = std::max(glm::length(frame.eye - nearest), s.diagonal * 1e-4f);
        size_t discrete = chain.front().triangles, by_estimate = chain.front().triangles;
        for (const DiscreteLod& l : chain)
        {
            if (l.hausdorff * pixels_per_unit / d <= kTolerance)
                discrete = l.triangles;
            if (l.estimate * pixels_per_unit / d <= kTolerance)
                by_estimate = l.triangles;
        }
        size_t ours = decimated.empty() ? 0 : decimated.front().triangles;
        for (const DiscreteLod& l : decimated)
            if (l.hausdorff * pixels_per_unit / d <= kTolerance)
                ours = std::min(ours, l.triangles);
        const uint32_t plain = frames_no_hysteresis[size_t(f)].stats.triangles;
        const uint32_t measured = exact[size_t(f)].stats.triangles,
                       measured_plain = exact_no_hysteresis[size_t(f)].stats.triangles;
        worse += stats.triangles * 2 > discrete;
        worse_by_estimate += stats.triangles * 2 > by_estimate;
        worse_no_hysteresis += plain * 2 > discrete;
        worse_exact += measured * 2 > discrete;
        worse_exact_plain += measured_plain * 2 > discrete;
        worse_decimated += ours * 2 > discrete;
        worse_hybrid += std::min<size_t>(ours, measured) * 2 > discrete;
        if (f % 10 == 0 || f == kFrames - 1)
        {
            std::printf("%6d %10.2f %12u %12zu %10.2f %14zu %10.3f %14u %8u %14u %10u %8.2f %14u", f,
                        glm::length(frame.eye - s.center) / s.diagonal, stats.triangles, discrete,
                        double(stats.triangles) / double(discrete), by_estimate, frame.ms,
                        stats.dirty_patches, stats.activated + stats.deactivated, plain, measured,
                        double(measured) / double(discrete), measured_plain);
            if (!decimated.empty())
                std::printf(" %10zu %10zu", ours, std::min<size_t>(ours, measured));
            std::printf("\n");
        }
    }
    // The figure: frames with about 200,000 triangles, against deciding everything again.
    for (const TimedPath& t : timed)
    {
        size_t count = 0;
        const double incremental = medianNear200k(t.incremental, &count), full = medianNear200k(t.all);
        if (count == 0)
        {
            std::printf("%s: no frame with 150,000-250,000 triangles\n", t.label);
            continue;
        }
        std::printf("%s: %zu frames with 150,000-250,000 triangles, median update %.3f ms; deciding every "
                    "vertex again %.3f ms (ratio %.2f)\n",
                    t.label, count, incremental, full, incremental / full);
    }
    std::vector<double> sorted = frame_ms;
    std::sort(sorted.begin(), sorted.end());
    std::vector<size_t> tris = frame_triangles;
    std::sort(tris.begin(), tris.end());
    std::printf(
        "median frame update %.3f ms (max %.3f), median %zu triangles; frames where wavelod uses more than "
        "half the discrete LOD's triangles: %zu of %d (%zu by meshoptimizer's estimate; %zu without "
        "hysteresis)\n",
        sorted[sorted.size() / 2], sorted.back(), tris[tris.size() / 2], worse, kFrames, worse_by_estimate,
        worse_no_hysteresis);
    std::printf(
        "with measured bounds (kLoadExactBounds): more than half the discrete LOD's triangles in %zu of %d "
        "frames (%zu without hysteresis); load %.0f ms against %.0f ms\n",
        worse_exact, kFrames, worse_exact_plain, s.exact_load_ms, s.load_ms);
    if (!decimated.empty())
        std::printf("wavelod's decimator as discrete LODs: more than half the meshoptimizer chain's triangles in "
                    "%zu of %d frames; the fewer of it and the measured bounds' mesh, in %zu\n",
                    worse_decimated, kFrames, worse_hybrid);
}

// Streaming the asset from its base section on: every level as it completes (kLoadPrefix), or
// every prefix point (kLoadPartialLevels: each chunk, and each level's predicted successor), with
// either kind of bound. Each call that adds something recomputes the derived data (bounds,
// normals, regions) over every loaded level, so finer prefix points cost more decoding time.
void streamingTable()
{
    const std::vector<uint8_t>& bytes = scene().bytes;
    std::printf("\nstreaming from the base section, ms per stream call (sum over the level's calls):\n");
    // The smooth level too, with summed bounds: one level past the partial one, four times its
    // vertices, placed again at every call.
    const std::pair<uint32_t, uint32_t> modes[] = {
        {0u, 0u},
        {0u, uint32_t(kLoadPartialLevels)},
        {0u, uint32_t(kLoadPartialLevels | kLoadSmoothLevel)},
        {uint32_t(kLoadExactBounds), 0u},
        {uint32_t(kLoadExactBounds), uint32_t(kLoadPartialLevels)}};
    for (const auto& [bounds, partial] : modes)
    {
        Asset* asset = nullptr;
        auto start = std::chrono::steady_clock::now();
        loadAsset(bytes.data(), size_t(levelPrefixBytes(bytes.data(), bytes.size(), 0)),
                  kLoadPrefix | partial | bounds, &asset, nullptr);
        double total =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        std::printf("  %-8s %-22s base %6.1f", bounds ? "measured" : "summed",
                    (partial & kLoadSmoothLevel) ? "partial + smooth level"
                    : partial                    ? "kLoadPartialLevels"
                                                 : "whole levels",
                    total);
        size_t calls = 1;
        for (uint32_t j = 1; j <= getAssetInfo(asset).level_count; ++j)
        {
            uint64_t ends[format::kMaxChunks];
            const uint32_t n =
                partial ? levelChunkPrefixBytes(bytes.data(), bytes.size(), j, ends, format::kMaxChunks) : 1;
            if (!partial)
                ends[0] = levelPrefixBytes(bytes.data(), bytes.size(), j);
            double level_ms = 0.0;
            for (uint32_t k = 0; k < n; ++k, ++calls)
            {
                start = std::chrono::steady_clock::now();
                streamAsset(asset, bytes.data(), size_t(ends[k]), nullptr);
                level_ms +=
                    std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
                        .count();
            }
            total += level_ms;
            std::printf("  L%u %6.0f (%u)", j, level_ms, n);
        }
        std::printf("  total %6.0f ms in %zu calls\n", total, calls);
        destroyAsset(asset);
    }
}

} // namespace

BENCHMARK(baselineMemcpyOfOutput)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly();
BENCHMARK(rebuildFinestLevel)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly();
BENCHMARK(emitFinestLevel)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly();
BENCHMARK(stillCameraFrame)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly();

int main(int argc, char** argv)
{
#ifdef __GLIBC__
    // glibc raises its mmap threshold each time a large mapped block is freed, and the cook this
    // process runs first frees many: the runtime's arrays then land on the heap, not in fresh
    // mappings, and the frames ran 10-15 % slower after a change to the cooker alone (the same
    // runtime and asset file in a fresh process: no difference). Its default, fixed, keeps the
    // figures about the runtime.
    mallopt(M_MMAP_THRESHOLD, 128 * 1024);
#endif
    benchmark::Initialize(&argc, argv);
    std::printf("asset: %zu bytes, finest level %zu triangles\n", scene().bytes.size(),
                lodTriangleBound(scene().asset));
    bench::MedianReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    reporter.printRatios("baselineMemcpyOfOutput");
    flythroughTable();
    streamingTable();
    benchmark::Shutdown();
    destroyAsset(scene().asset);
    destroyAsset(scene().exact);
    return 0;
}
