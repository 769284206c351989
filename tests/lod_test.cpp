// Runtime level of detail: crack-free output for any budget and any camera, error falling with the
// budget, stable selections under a still camera, and patch output equal to the compact output.
#include "fixtures.h"
#include "heap_count.h"

#include "bvh.h"
#include "cook.h"
#include "distance.h"
#include "io/mesh_io.h"
#include "lod_internal.h"
#include "mesh_report.h"
#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include <doctest/doctest.h>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <new>
#include <random>
#include <string>

using namespace wavelod;

namespace
{

struct Loaded
{
    std::vector<uint8_t> bytes;
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    explicit Loaded(std::vector<uint8_t> cooked, uint32_t flags = 0) : bytes(std::move(cooked))
    {
        REQUIRE(loadAsset(bytes.data(), bytes.size(), flags, &asset, nullptr) == Status::ok);
        REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
    }
    Loaded(const Loaded&) = delete;
    Loaded& operator=(const Loaded&) = delete;
    ~Loaded()
    {
        destroyLod(lod);
        destroyAsset(asset);
    }
};

// The bunny, cooked with the defaults (696 base triangles, 4 levels), loaded, one Lod on it.
Loaded& bunny()
{
    static Loaded loaded(cookAsset(readMesh(test::bunnyPath()), CookOptions()));
    return loaded;
}

// The same asset loaded with kLoadExactBounds.
Loaded& bunnyExact()
{
    static Loaded loaded(bunny().bytes, kLoadExactBounds);
    return loaded;
}

// Both, for the properties that must hold whichever bounds the selection goes by.
std::array<Loaded*, 2> bothBounds()
{
    return {&bunny(), &bunnyExact()};
}

bool exactBounds(const Loaded& b)
{
    return &b == &bunnyExact();
}

Mesh output(const Asset* asset, const Lod* lod)
{
    std::vector<uint32_t> indices(lodTriangleBound(asset) * 3);
    indices.resize(emitTriangles(lod, indices.data()) * 3);
    Mesh m;
    const float* p = assetPositions(asset);
    const size_t vertices = levelVertexCount(asset, getAssetInfo(asset).levels_loaded);
    m.positions.resize(vertices);
    for (size_t v = 0; v < vertices; ++v)
        m.positions[v] = glm::vec3(p[v * 3], p[v * 3 + 1], p[v * 3 + 2]);
    m.indices = std::move(indices);
    return m;
}

std::vector<uint32_t> triangles(const Asset* asset, const Lod* lod)
{
    std::vector<uint32_t> indices(lodTriangleBound(asset) * 3);
    indices.resize(emitTriangles(lod, indices.data()) * 3);
    return indices;
}

// Closed, edge-manifold, consistently oriented, no triangle repeating a vertex: no crack, no
// T-junction (a T-junction leaves an edge with one triangle).
void checkWatertight(const Mesh& m)
{
    const MeshReport r = analyzeMesh(m);
    CHECK(r.isClosed());
    CHECK(r.isManifold());
    CHECK(r.isConsistentlyOriented());
    CHECK(r.degenerate_triangles == 0);
    CHECK(r.components == 1);
}

Camera cameraAt(const glm::vec3& eye, const glm::vec3& target, float tolerance, float width = 1280.0f,
                float height = 720.0f, float fov = 60.0f)
{
    const glm::mat4 view = glm::lookAt(eye, target, glm::vec3(0, 1, 0));
    const glm::mat4 projection = glm::perspective(glm::radians(fov), width / height, 0.01f, 100.0f);
    const glm::mat4 vp = projection * view;
    return makeCamera(&vp[0][0], width, height, tolerance);
}

glm::vec3 center(const Asset* asset)
{
    const AssetInfo info = getAssetInfo(asset);
    return (glm::vec3(info.bounds_min[0], info.bounds_min[1], info.bounds_min[2]) +
            glm::vec3(info.bounds_max[0], info.bounds_max[1], info.bounds_max[2])) *
           0.5f;
}

float diagonalOf(const Asset* asset)
{
    const AssetInfo info = getAssetInfo(asset);
    return glm::length(glm::vec3(info.bounds_max[0], info.bounds_max[1], info.bounds_max[2]) -
                       glm::vec3(info.bounds_min[0], info.bounds_min[1], info.bounds_min[2]));
}

// The saddled flat torus's decimation: a base whose crack fix draws faces through one raised
// vertex (a fuzz's case; the bounds test below).
CookOptions flatTorusOptions()
{
    CookOptions options;
    options.decimate.target_ratio = 0.0;
    options.decimate.max_error = 0.00013683395577653818;
    options.decimate.feature_angle = 179.0;
    return options;
}

} // namespace

TEST_CASE("lod: every triangle budget gives a closed, consistent mesh, nested in the larger ones")
{
    Loaded& b = bunny();
    const size_t finest = levelTriangleCount(b.asset, getAssetInfo(b.asset).level_count);
    const size_t base = levelTriangleCount(b.asset, 0);
    selectLevel(b.lod, 0);
    for (double ratio : {0.0, 0.01, 0.05, 0.2, 0.4, 0.6, 0.8, 1.0})
    {
        CAPTURE(ratio);
        const size_t budget = std::max(base, size_t(ratio * double(finest)));
        const LodStats stats = selectByTriangles(b.lod, budget);
        const Mesh m = output(b.asset, b.lod);
        CHECK(m.triangleCount() == stats.triangles);
        CHECK(stats.triangles <= budget);
        CHECK(stats.deactivated == 0); // nested: a larger budget only adds vertices
        CHECK(stats.triangles + 8 >= std::min(budget, finest) * 99 / 100); // the budget is used
        checkWatertight(m);
        if (ratio == 1.0)
            CHECK(m.triangleCount() == finest);
    }
}

TEST_CASE("lod: random budgets, in any order, give closed meshes on the bunny, fandisk and a saddled torus")
{
    // The budgets above grow; these jump up and down, with both kinds of bounds, on a shape with
    // creases (fandisk, cooked with the defaults) and on the saddled flat torus of the test below
    // (its base, at the default precision and two levels). (At that test's precision, 4 % of the
    // diagonal, 30 of the torus's 358 base triangles round to zero area: closed still, but
    // degenerate.)
    CookOptions torus_options = flatTorusOptions();
    torus_options.regular.levels = 2;
    const std::vector<uint8_t> fandisk = cookAsset(readMesh(test::fandiskPath()), CookOptions());
    const std::vector<uint8_t> torus =
        cookAsset(readMesh(test::testDataPath("flat_torus_saddles.obj")), torus_options);
    std::mt19937 random(20261225);
    const std::vector<uint8_t>* assets[] = {&bunny().bytes, &fandisk, &torus};
    for (const std::vector<uint8_t>* bytes : assets)
        for (const uint32_t flags : {0u, uint32_t(kLoadExactBounds)})
        {
            Loaded l(*bytes, flags);
            const size_t base = levelTriangleCount(l.asset, 0);
            const size_t finest = levelTriangleCount(l.asset, getAssetInfo(l.asset).level_count);
            std::uniform_int_distribution<size_t> budget_of(base, finest);
            for (int i = 0; i < 10; ++i)
            {
                const size_t budget = budget_of(random);
                CAPTURE(bytes->size());
                CAPTURE(flags);
                CAPTURE(budget);
                const LodStats stats = selectByTriangles(l.lod, budget);
                const Mesh m = output(l.asset, l.lod);
                CHECK(m.triangleCount() == stats.triangles);
                CHECK(stats.triangles <= budget);
                checkWatertight(m);
            }
        }
}

TEST_CASE(
    "lod: a budget's mesh is within the largest bound of the vertices it leaves out, crack fix included")
{
    // A flattened torus whose saddles push an edge's midpoint up and the other two of a face down:
    // drawn through the one that is up (the crack fix), the face strayed from the finest level by
    // up to 1.43 times the largest bound left out (a fuzz of cook and runtime), when the bound
    // counted only the displacements.
    CookOptions options = flatTorusOptions();
    options.decimate.max_normal_angle = 34.712423967402017;
    options.decimate.min_triangle_quality = 0.05;
    options.regular.levels = 1;
    options.precision = 0.042476536804242841;
    const std::vector<uint8_t> bytes =
        cookAsset(readMesh(test::testDataPath("flat_torus_saddles.obj")), options);
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    REQUIRE(loadAsset(bytes.data(), bytes.size(), 0, &asset, nullptr) == Status::ok);
    REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
    const uint32_t levels = getAssetInfo(asset).level_count;
    REQUIRE(levels == 1);
    selectLevel(lod, levels);
    const Mesh finest = output(asset, lod);
    const float* bound = vertexErrorBounds(asset);
    const size_t vertices = levelVertexCount(asset, levels);
    double worst_ratio = 0.0;
    for (size_t budget = levelTriangleCount(asset, 0); budget <= finest.triangleCount(); budget += 3)
    {
        selectByTriangles(lod, budget);
        const Mesh m = output(asset, lod);
        std::vector<uint8_t> used(vertices, 0);
        for (uint32_t v : m.indices)
            used[v] = 1;
        float left_out = 0.0f;
        for (size_t v = 0; v < vertices; ++v)
            if (!used[v])
                left_out = std::max(left_out, bound[v]);
        DistanceOptions d;
        d.samples = 20000;
        const DistanceReport r = compareMeshes(finest, m, d);
        CAPTURE(budget);
        CHECK(r.hausdorff <= double(left_out) * 1.0001 + 1e-6 * r.diagonal);
        if (left_out > 0.0f)
            worst_ratio = std::max(worst_ratio, r.hausdorff / double(left_out));
    }
    MESSAGE("flat torus: worst distance to the finest level " << worst_ratio
                                                              << " of the largest bound left out");
    destroyLod(lod);
    destroyAsset(asset);
}

TEST_CASE("lod: the RMS error falls monotonically with the triangle ratio (Fig. 7: 0, 20, 40, 60, 100%)")
{
    const Mesh input = readMesh(test::bunnyPath());
    // The uniform levels' distances: a budget chosen by the size of the errors must be at least as
    // close as the finest uniform level it has the triangles for (a selection that took the
    // vertices in any other order, smallest errors first, is several times farther at 20 %).
    std::vector<double> level_rms;
    {
        Loaded& b = bunny();
        for (uint32_t j = 0; j <= getAssetInfo(b.asset).level_count; ++j)
        {
            selectLevel(b.lod, j);
            level_rms.push_back(compareMeshes(input, output(b.asset, b.lod), {100000}).rms);
        }
    }
    for (Loaded* loaded : bothBounds())
    {
        Loaded& b = *loaded;
        CAPTURE(exactBounds(b));
        const uint32_t levels = getAssetInfo(b.asset).level_count;
        const size_t finest = levelTriangleCount(b.asset, levels);
        double previous = INFINITY;
        for (double ratio : {0.0, 0.2, 0.4, 0.6, 1.0})
        {
            selectByTriangles(b.lod,
                              std::max(levelTriangleCount(b.asset, 0), size_t(ratio * double(finest))));
            const Mesh m = output(b.asset, b.lod);
            const DistanceReport r = compareMeshes(input, m, {100000});
            uint32_t uniform = 0;
            while (uniform < levels && levelTriangleCount(b.asset, uniform + 1) <= m.triangleCount())
                ++uniform;
            MESSAGE(std::string(exactBounds(b) ? "exact bounds, " : "")
                    << "ratio " << ratio << ": " << m.triangleCount() << " triangles, RMS "
                    << r.relative(r.rms) << " of the diagonal, " << r.psnr() << " dB (level " << uniform
                    << ": " << r.relative(level_rms[uniform]) << ")");
            CHECK(r.rms < previous);
            CAPTURE(uniform);
            CHECK(r.rms <= level_rms[uniform] * (1.0 + 1e-9));
            previous = r.rms;
        }
    }
}

TEST_CASE("lod: measured error bounds are never above the summed ones, and mostly below")
{
    // Each way of drawing a face goes to the same vertex in both, and its measured distance is at
    // most the summed rule's term for it.
    const AssetInfo info = getAssetInfo(bunny().asset);
    const float diagonal = diagonalOf(bunny().asset);
    const size_t vertices = levelVertexCount(bunny().asset, info.level_count);
    const float* summed = vertexErrorBounds(bunny().asset);
    const float* measured = vertexErrorBounds(bunnyExact().asset);
    double sum_ratio = 0.0;
    size_t counted = 0, larger = 0;
    for (size_t v = levelVertexCount(bunny().asset, 0); v < vertices; ++v)
    {
        larger += measured[v] > summed[v] * (1.0f + 1e-5f) + diagonal * 1e-6f; // rounding of flat faces
        if (summed[v] > 0.0f)
        {
            sum_ratio += double(measured[v] / summed[v]);
            ++counted;
        }
    }
    MESSAGE("measured bounds are " << sum_ratio / double(counted) << " of the summed ones on average");
    CHECK(larger == 0);
    CHECK(counted > 0);
    CHECK(sum_ratio / double(counted) < 0.9);
}

TEST_CASE("lod: a budget selection stays within the largest error bound it leaves out")
{
    // Against the finest level, in world space: each face drawn short of its split is covered by
    // an edge vertex it leaves out, so no point of the finest surface is farther from the
    // selection than the largest bound of an inactive vertex.
    const AssetInfo info = getAssetInfo(bunny().asset);
    const float diagonal = diagonalOf(bunny().asset);
    const size_t vertices = levelVertexCount(bunny().asset, info.level_count);
    for (Loaded* loaded : bothBounds())
    {
        Loaded& b = *loaded;
        CAPTURE(exactBounds(b));
        selectLevel(b.lod, info.level_count);
        const Mesh finest = output(b.asset, b.lod);
        const float* bounds = vertexErrorBounds(b.asset);
        for (double ratio : {0.02, 0.05, 0.1, 0.2, 0.4, 0.7})
        {
            CAPTURE(ratio);
            selectByTriangles(b.lod, size_t(ratio * double(finest.triangleCount())));
            const std::vector<uint32_t> selected = triangles(b.asset, b.lod);
            std::vector<uint8_t> used(vertices, 0);
            for (uint32_t v : selected)
                used[v] = 1;
            // The active vertices are those the output uses (every active vertex is a corner of
            // some triangle of it); the largest bound of the others.
            float left_out = 0.0f;
            for (size_t v = 0; v < vertices; ++v)
                if (!used[v])
                    left_out = std::max(left_out, bounds[v]);
            const Mesh m = output(b.asset, b.lod);
            const TriangleBvh bvh(m);
            // Samples: every vertex of the finest level and every triangle's centroid.
            float worst = 0.0f;
            auto sample = [&](const glm::vec3& s)
            {
                worst = std::max(worst, glm::length(bvh.closestPoint(s, INFINITY).point - s));
            };
            for (const glm::vec3& x : finest.positions)
                sample(x);
            for (size_t t = 0; t < finest.triangleCount(); ++t)
                sample((finest.positions[finest.indices[t * 3]] +
                        finest.positions[finest.indices[t * 3 + 1]] +
                        finest.positions[finest.indices[t * 3 + 2]]) /
                       3.0f);
            MESSAGE(std::string(exactBounds(b) ? "exact bounds, " : "")
                    << m.triangleCount() << " triangles: farthest " << worst / diagonal
                    << " of the diagonal, bound " << left_out / diagonal);
            CHECK(worst <= left_out * 1.0001f + diagonal * 1e-6f);
            // Measured bounds are also attained: the bound left out is the distance of some way
            // a face is drawn, largest at a point the samples come close to (the summed ones are
            // 30-50 % above the farthest point on the two coarsest budgets).
            if (exactBounds(b))
                CHECK(worst >= left_out * 0.95f);
        }
    }
}

TEST_CASE("lod: a non-manifold edge never opens, for any level, budget or camera")
{
    // The fin's triangle and two of the octahedron's share one edge. Its three sheets must meet
    // along it in every selection: the only edges with one triangle are the fin's two free sides
    // (and their pieces), and nothing is left out of the octahedron.
    CookOptions options;
    options.decimate.target_ratio = 0.0;
    options.decimate.target_triangles = 9;
    options.regular.levels = 3;
    const Mesh input = readMesh(test::testDataPath("fin_octahedron.obj"));
    const std::vector<uint8_t> bytes = cookAsset(input, options);
    // With either kind of error bound (the shared edge's vertices have none in both).
    for (uint32_t flags : {0u, uint32_t(kLoadExactBounds)})
    {
        CAPTURE(flags);
        Asset* asset = nullptr;
        Lod* lod = nullptr;
        REQUIRE(loadAsset(bytes.data(), bytes.size(), flags, &asset, nullptr) == Status::ok);
        REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
        REQUIRE(getAssetInfo(asset).level_count == 3);
        // The fin's corners as the asset has them (on its position grid).
        const float* grid = assetPositions(asset);
        auto inAsset = [&](const glm::vec3& p)
        {
            glm::vec3 best(INFINITY);
            for (size_t v = 0; v < levelVertexCount(asset, 0); ++v)
            {
                const glm::vec3 q(grid[v * 3], grid[v * 3 + 1], grid[v * 3 + 2]);
                if (glm::length(q - p) < glm::length(best - p))
                    best = q;
            }
            return best;
        };
        REQUIRE(input.triangleCount() == 9); // the fin is the last triangle: (shared, shared, tip)
        const glm::vec3 fin_a = inAsset(input.positions[input.indices[24]]),
                        fin_b = inAsset(input.positions[input.indices[25]]),
                        fin_tip = inAsset(input.positions[input.indices[26]]);
        // A vertex on a fin side sits on it up to its coefficient's rounding: half a step per axis,
        // of level 1's step, the largest (0.00022 here; 0.00009 with one step for every level).
        LevelInfo level1;
        REQUIRE(getLevelInfo(asset, 1, &level1));
        REQUIRE(level1.coefficient_step >= getAssetInfo(asset).coefficient_step);
        const float on_side = level1.coefficient_step * 0.87f;
        auto onSegment = [&](const glm::vec3& p, const glm::vec3& a, const glm::vec3& b)
        {
            const glm::vec3 d = b - a;
            const float t = std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0f, 1.0f);
            return glm::length(p - (a + d * t)) < on_side;
        };
        size_t checked = 0;
        auto check = [&](const std::string& what, int which)
        {
            CAPTURE(what);
            CAPTURE(which);
            const Mesh m = output(asset, lod);
            std::map<std::pair<uint32_t, uint32_t>, int> uses;
            for (size_t t = 0; t < m.triangleCount(); ++t)
                for (int k = 0; k < 3; ++k)
                {
                    const uint32_t a = m.indices[t * 3 + size_t(k)], b = m.indices[t * 3 + size_t(k + 1) % 3];
                    ++uses[{std::min(a, b), std::max(a, b)}];
                }
            size_t open = 0;
            for (const auto& [edge, count] : uses)
            {
                const glm::vec3 mid = (m.positions[edge.first] + m.positions[edge.second]) * 0.5f;
                const bool fin_side = onSegment(mid, fin_tip, fin_a) || onSegment(mid, fin_tip, fin_b);
                open += (count == 1) != fin_side;
            }
            CHECK(open == 0);
            ++checked;
        };
        for (uint32_t level = 0; level <= 3; ++level)
        {
            selectLevel(lod, level);
            check("level", int(level));
        }
        for (size_t budget = 9; budget <= levelTriangleCount(asset, 3) + 1; budget += 2)
        {
            selectByTriangles(lod, budget);
            check("budget", int(budget));
        }
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
        for (int trial = 0; trial < 60; ++trial)
        {
            const glm::vec3 eye = glm::normalize(glm::vec3(unit(rng), unit(rng), unit(rng)) + 0.01f) *
                                  (1.5f + 4.0f * (unit(rng) + 1.0f));
            selectByView(lod, cameraAt(eye, glm::vec3(0.0f), 0.1f + unit(rng) + 1.0f));
            check("camera", trial);
        }
        MESSAGE(checked << " selections checked");
        destroyLod(lod);
        destroyAsset(asset);
    }
}

TEST_CASE("lod: random cameras give closed, consistent meshes; a still camera changes nothing")
{
    for (Loaded* loaded : bothBounds())
    {
        Loaded& b = *loaded;
        CAPTURE(exactBounds(b));
        const glm::vec3 c = center(b.asset);
        const float diagonal = diagonalOf(b.asset);
        std::mt19937 rng(3);
        std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
        for (int trial = 0; trial < 40; ++trial)
        {
            CAPTURE(trial);
            glm::vec3 direction(unit(rng), unit(rng), unit(rng));
            if (glm::length(direction) < 0.1f)
                direction = glm::vec3(0, 0, 1);
            const float distance = diagonal * (0.3f + 3.0f * (unit(rng) + 1.0f));
            const glm::vec3 eye = c + glm::normalize(direction) * distance;
            const glm::vec3 target = c + glm::vec3(unit(rng), unit(rng), unit(rng)) * diagonal * 0.3f;
            const float tolerance = 0.25f + 4.0f * (unit(rng) + 1.0f);
            const Camera camera = cameraAt(eye, target, tolerance);
            const LodStats first = selectByView(b.lod, camera);
            const Mesh m = output(b.asset, b.lod);
            CHECK(m.triangleCount() == first.triangles);
            checkWatertight(m);
            // The same camera returns at once; a camera that differs only in a bit of the hysteresis
            // is evaluated in full, and must change nothing either.
            Camera same = camera, evaluated = camera;
            evaluated.hysteresis = std::nextafter(camera.hysteresis, 1.0f);
            for (const Camera& repeat : {same, evaluated})
            {
                const LodStats again = selectByView(b.lod, repeat);
                CHECK(again.activated == 0);
                CHECK(again.deactivated == 0);
                CHECK(again.dirty_patches == 0);
                CHECK(again.triangles == first.triangles);
            }
        }
    }
}

TEST_CASE("lod: a hysteresis that is not a number means none, as 1 does")
{
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    Lod *none = nullptr, *nan = nullptr;
    REQUIRE(createLod(b.asset, &none, nullptr) == Status::ok);
    REQUIRE(createLod(b.asset, &nan, nullptr) == Status::ok);
    for (float distance : {6.0f, 3.0f, 1.5f, 3.0f, 6.0f})
    {
        Camera camera = cameraAt(c + glm::vec3(0.3f, 0.2f, distance), c, 1.0f);
        camera.hysteresis = 1.0f;
        const LodStats a = selectByView(none, camera);
        camera.hysteresis = NAN;
        const LodStats n = selectByView(nan, camera);
        CAPTURE(distance);
        CHECK(n.triangles == a.triangles);
        CHECK(n.activated == a.activated);
        CHECK(n.deactivated == a.deactivated);
        CHECK(output(b.asset, nan).indices == output(b.asset, none).indices);
    }
    destroyLod(none);
    destroyLod(nan);
}

// A camera path that comes close, turns away and back, and leaves: slow steps (the update keeps
// most decisions), one jump, and frames that look past the model (patches leave and enter the view).
// With `zoom`, the field of view and the tolerance change along it too.
std::vector<Camera> flightPath(const Asset* asset, float tolerance, float hysteresis, bool zoom = false)
{
    const glm::vec3 c = center(asset);
    std::vector<Camera> path;
    for (int f = 0; f < 90; ++f)
    {
        const float t = float(f) / 89.0f;
        const float distance = f == 45 ? 0.4f : 0.25f + 2.5f * std::fabs(t - 0.35f);
        const float angle = 2.0f * t;
        const glm::vec3 eye = c + distance * glm::vec3(std::sin(angle), 0.2f + 0.3f * t, std::cos(angle));
        // Looks past the model between frames 20 and 35.
        const float away = (f >= 20 && f < 35) ? 0.9f * std::sin(float(f - 20) / 15.0f * 3.14159f) : 0.0f;
        const glm::vec3 target =
            c + glm::vec3(0.05f, 0.02f, 0.0f) + away * glm::vec3(std::cos(angle), 0.0f, -std::sin(angle));
        const float fov = zoom ? 60.0f - 40.0f * std::sin(t * 3.14159f) : 60.0f;
        Camera camera =
            cameraAt(eye, target, zoom ? tolerance * (1.0f + 2.0f * t * t) : tolerance, 1280.0f, 720.0f, fov);
        camera.hysteresis = hysteresis;
        path.push_back(camera);
    }
    // Then a pan from a standing eye, the view sweeping across the model and past it, and a slide
    // sideways back across it: planes move inwards on one side and outwards on the other. In the
    // slide every point's distance to a plane changes by the same amount, which the motion bound
    // then equals: a bound on either direction that is too small shows.
    for (int f = 0; f < 50; ++f)
    {
        const float s = f < 20 ? -0.5f + float(f) / 19.0f : 0.4f - 0.8f * float(f - 20) / 29.0f;
        const glm::vec3 eye = c + glm::vec3(f < 20 ? 0.1f : s, 0.05f, 0.45f);
        const glm::vec3 target =
            f < 20 ? c + glm::vec3(s, 0.1f * s, 0.0f) : eye - glm::vec3(0.0f, 0.05f, 0.45f);
        Camera camera = cameraAt(eye, target, tolerance, 1280.0f, 720.0f, zoom ? 35.0f : 60.0f);
        camera.hysteresis = hysteresis;
        path.push_back(camera);
    }
    return path;
}

TEST_CASE("lod: the incremental view update selects what deciding every vertex again selects")
{
    for (Loaded* loaded : bothBounds())
    {
        Loaded& b = *loaded;
        CAPTURE(exactBounds(b));
        SUBCASE("no hysteresis: each frame equals a fresh Lod's first frame")
        {
            Lod* path = nullptr;
            REQUIRE(createLod(b.asset, &path, nullptr) == Status::ok);
            size_t changed = 0;
            for (const Camera& camera : flightPath(b.asset, 1.0f, 1.0f))
            {
                Lod* fresh = nullptr;
                REQUIRE(createLod(b.asset, &fresh, nullptr) == Status::ok);
                const LodStats s = selectByView(path, camera);
                const LodStats f = selectByView(fresh, camera);
                changed += s.activated + s.deactivated;
                CHECK(s.triangles == f.triangles);
                CHECK(s.active_vertices == f.active_vertices);
                CHECK(triangles(b.asset, path) == triangles(b.asset, fresh));
                destroyLod(fresh);
            }
            CHECK(changed > 1000); // the path does change the selection
            destroyLod(path);
        }
        SUBCASE("hysteresis 0.8: equals a Lod told to decide everything again every frame")
        {
            for (bool zoom : {false, true}) // a zoom and a new tolerance are motion too
            {
                CAPTURE(zoom);
                Lod *path = nullptr, *full = nullptr;
                REQUIRE(createLod(b.asset, &path, nullptr) == Status::ok);
                REQUIRE(createLod(b.asset, &full, nullptr) == Status::ok);
                detail::setDecideEverything(full, true);
                int frame = 0;
                for (const Camera& camera : flightPath(b.asset, 1.0f, 0.8f, zoom))
                {
                    CAPTURE(frame++);
                    const LodStats s = selectByView(path, camera);
                    const LodStats f = selectByView(full, camera);
                    CHECK(s.triangles == f.triangles);
                    CHECK(s.activated == f.activated);
                    CHECK(s.deactivated == f.deactivated);
                    CHECK(s.dirty_patches == f.dirty_patches);
                    CHECK(triangles(b.asset, path) == triangles(b.asset, full));
                    checkWatertight(output(b.asset, path));
                }
                destroyLod(path);
                destroyLod(full);
            }
        }
    }
}

TEST_CASE("lod: a NaN anywhere in the camera's matrix selects what deciding everything selects, and so does "
          "the next camera")
{
    // The motion bounds take maxima, which drop a NaN: a camera with one must not be taken for a
    // still one, nor the frame after it be measured from it.
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    Camera first = cameraAt(c + glm::vec3(0.2f, 0.1f, 1.2f), c, 1.0f);
    Camera next = cameraAt(c + glm::vec3(0.25f, 0.12f, 1.0f), c + glm::vec3(0.02f, 0.0f, 0.0f), 1.0f);
    for (Camera* camera : {&first, &next})
        camera->hysteresis = 1.0f;
    for (int i = 0; i < 16; ++i)
    {
        CAPTURE(i);
        Lod *lod = nullptr, *full = nullptr;
        REQUIRE(createLod(b.asset, &lod, nullptr) == Status::ok);
        REQUIRE(createLod(b.asset, &full, nullptr) == Status::ok);
        detail::setDecideEverything(full, true);
        Camera broken = first;
        broken.view_projection[i] = NAN;
        for (const Camera& camera : {first, broken, next, first})
        {
            const LodStats s = selectByView(lod, camera);
            const LodStats f = selectByView(full, camera);
            CHECK(s.triangles == f.triangles);
            CHECK(s.active_vertices == f.active_vertices);
            CHECK(triangles(b.asset, lod) == triangles(b.asset, full));
        }
        destroyLod(lod);
        destroyLod(full);
    }
}

TEST_CASE("lod: a camera with an infinity or a NaN selects the same whatever came before")
{
    // Infinities in the clip w row turn the depth of some regions to NaN and of others to +-inf:
    // a face bound's test and its vertices' then disagree, and a Lod with a history kept vertices
    // a fresh one did not take (13 of 288 cameras here differed). Such a camera gives the base
    // (unless the entry is in the clip z row, which the selection does not read).
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    size_t cameras = 0;
    for (float special : {NAN, INFINITY, -INFINITY})
        for (int i = 0; i < 16; ++i)
        {
            CAPTURE(special);
            CAPTURE(i);
            Lod *fresh = nullptr, *used = nullptr;
            REQUIRE(createLod(b.asset, &fresh, nullptr) == Status::ok);
            REQUIRE(createLod(b.asset, &used, nullptr) == Status::ok);
            Camera before = cameraAt(c + glm::vec3(0.3f, 0.2f, 1.5f), c, 1.0f),
                   broken = cameraAt(c + glm::vec3(0.2f, 0.1f, 1.2f), c, 1.0f);
            before.hysteresis = broken.hysteresis = 1.0f;
            selectByView(used, before);
            broken.view_projection[i] = special;
            const LodStats f = selectByView(fresh, broken), u = selectByView(used, broken);
            CHECK(f.triangles == u.triangles);
            CHECK(triangles(b.asset, fresh) == triangles(b.asset, used));
            if (i % 4 == 2) // the clip z row: the selection does not read it
                CHECK(f.triangles > levelTriangleCount(b.asset, 0));
            else
                CHECK(f.triangles == levelTriangleCount(b.asset, 0));
            destroyLod(fresh);
            destroyLod(used);
            ++cameras;
        }
    // A tolerance of 0 is a number: everything in view is refined.
    Lod* lod = nullptr;
    REQUIRE(createLod(b.asset, &lod, nullptr) == Status::ok);
    const LodStats all = selectByView(lod, cameraAt(c + glm::vec3(0.0f, 0.0f, 3.0f), c, 0.0f));
    CHECK(all.triangles > 4 * levelTriangleCount(b.asset, 0));
    destroyLod(lod);
    MESSAGE(cameras << " broken cameras");
}

TEST_CASE("lod: a camera that is not a number leaves a consistent mesh, and the next camera recovers")
{
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    Lod* lod = nullptr;
    REQUIRE(createLod(b.asset, &lod, nullptr) == Status::ok);
    const Camera good = [&]
    {
        Camera camera = cameraAt(c + glm::vec3(0.2f, 0.1f, 1.2f), c, 1.0f);
        camera.hysteresis = 1.0f;
        return camera;
    }();
    for (float bad : {NAN, INFINITY, -INFINITY, 1e38f})
    {
        CAPTURE(bad);
        selectByView(lod, good);
        Camera broken = good;
        broken.view_projection[5] = bad;
        broken.view_projection[14] = bad;
        selectByView(lod, broken);
        checkWatertight(output(b.asset, lod));
        Camera zero = good;
        zero.viewport_width = bad;
        selectByView(lod, zero);
        checkWatertight(output(b.asset, lod));
        Camera depth = good; // the clip w row, which the depth tests read
        depth.view_projection[11] = bad;
        selectByView(lod, depth);
        checkWatertight(output(b.asset, lod));
        // Back to a real camera: the selection is the one a fresh Lod makes.
        Lod* fresh = nullptr;
        REQUIRE(createLod(b.asset, &fresh, nullptr) == Status::ok);
        const LodStats s = selectByView(lod, good);
        const LodStats f = selectByView(fresh, good);
        CHECK(s.triangles == f.triangles);
        CHECK(triangles(b.asset, lod) == triangles(b.asset, fresh));
        destroyLod(fresh);
    }
    destroyLod(lod);
}

TEST_CASE("lod: detail follows the camera: nearer means more triangles, out of view means the base")
{
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    size_t previous = 0;
    for (float distance : {40.0f, 20.0f, 10.0f, 5.0f, 2.5f})
    {
        const LodStats s = selectByView(b.lod, cameraAt(c + glm::vec3(0, 0, distance), c, 1.0f));
        MESSAGE("distance " << distance << ": " << s.triangles << " triangles");
        CHECK(s.triangles > previous);
        previous = s.triangles;
    }
    // Looking away: everything stays coarse.
    const LodStats away =
        selectByView(b.lod, cameraAt(c + glm::vec3(0, 0, 5), c + glm::vec3(0, 0, 10), 1.0f));
    CHECK(away.triangles == levelTriangleCount(b.asset, 0));
}

namespace
{

// The triangles of every patch's slot, sorted: what a renderer that uploaded only the dirty
// patches would draw.
std::vector<std::array<uint32_t, 3>> patchTriangles(const Asset* asset, const std::vector<uint32_t>& indices,
                                                    const std::vector<uint32_t>& counts)
{
    std::vector<std::array<uint32_t, 3>> out;
    for (size_t p = 0; p < counts.size(); ++p)
        for (size_t t = 0; t < counts[p]; ++t)
        {
            const uint32_t* x = &indices[(p * lodPatchCapacity(asset) + t) * 3];
            out.push_back({x[0], x[1], x[2]});
        }
    std::sort(out.begin(), out.end());
    return out;
}

// Sample points of the finest loaded level: its vertices and its triangles' centroids (leaves
// `lod` at that level).
std::vector<glm::vec3> finestSamples(const Asset* asset, Lod* lod)
{
    selectLevel(lod, getAssetInfo(asset).levels_loaded);
    const Mesh finest = output(asset, lod);
    std::vector<glm::vec3> samples = finest.positions;
    for (size_t t = 0; t < finest.triangleCount(); ++t)
        samples.push_back((finest.positions[finest.indices[t * 3]] +
                           finest.positions[finest.indices[t * 3 + 1]] +
                           finest.positions[finest.indices[t * 3 + 2]]) /
                          3.0f);
    return samples;
}

// The largest screen-space distance (pixels) from a sample in view to `mesh`.
float worstPixelsTo(const Mesh& mesh, const std::vector<glm::vec3>& samples, const Camera& camera, size_t* seen)
{
    const TriangleBvh bvh(mesh);
    glm::mat4 vp;
    std::memcpy(&vp[0][0], camera.view_projection, sizeof(camera.view_projection));
    const float scale =
        std::max(glm::length(glm::vec3(vp[0][0], vp[1][0], vp[2][0])) * camera.viewport_width,
                 glm::length(glm::vec3(vp[0][1], vp[1][1], vp[2][1])) * camera.viewport_height) *
        0.5f;
    float worst = 0.0f;
    *seen = 0;
    for (const glm::vec3& s : samples)
    {
        const glm::vec4 clip = vp * glm::vec4(s, 1.0f);
        if (clip.w <= 0.0f || std::abs(clip.x) > clip.w || std::abs(clip.y) > clip.w)
            continue; // outside the view
        ++*seen;
        const TriangleBvh::Closest closest = bvh.closestPoint(s, INFINITY);
        const float d = glm::length(closest.point - s);
        worst = std::max(worst, d * scale / std::max(clip.w - d, 1e-6f));
    }
    return worst;
}

// The same to the Lod's mesh.
float worstPixels(const Asset* asset, const Lod* lod, const std::vector<glm::vec3>& samples,
                  const Camera& camera, size_t* seen)
{
    return worstPixelsTo(output(asset, lod), samples, camera, seen);
}

// The bunny's asset loaded from its prefix up to `level` (kLoadPrefix, and `flags`), and a Lod on it.
void loadBunnyPrefix(uint32_t level, Asset** asset, Lod** lod, uint32_t flags = 0)
{
    const std::vector<uint8_t>& bytes = bunny().bytes;
    REQUIRE(loadAsset(bytes.data(), levelPrefixBytes(bytes.data(), bytes.size(), level), kLoadPrefix | flags,
                      asset, nullptr) == Status::ok);
    REQUIRE(createLod(*asset, lod, nullptr) == Status::ok);
}

std::vector<std::array<uint32_t, 3>> compactTriangles(const Asset* asset, const Lod* lod)
{
    const Mesh m = output(asset, lod);
    std::vector<std::array<uint32_t, 3>> out;
    for (size_t t = 0; t < m.triangleCount(); ++t)
        out.push_back({m.indices[t * 3], m.indices[t * 3 + 1], m.indices[t * 3 + 2]});
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace

TEST_CASE("lod: patch output matches the compact output and rewrites only dirty patches")
{
    // The bunny's 696 base triangles are few: its patches are the 11,136 faces of level 2.
    Lod* lod = nullptr;
    const Asset* asset = bunny().asset;
    REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
    const size_t patches = lodPatchCount(asset);
    CHECK(patches == 696 * 16);
    CHECK(lodPatchCapacity(asset) == 16);
    const glm::vec3 c = center(asset);
    std::vector<uint32_t> indices(lodPatchCapacity(asset) * patches * 3), counts(patches);
    std::vector<uint8_t> dirty(patches);
    selectByView(lod, cameraAt(c + glm::vec3(0, 0, 4), c, 1.0f));
    emitPatches(lod, indices.data(), counts.data(), dirty.data());
    const LodStats moved = selectByView(lod, cameraAt(c + glm::vec3(0.3f, 0, 3.8f), c, 1.0f));
    const size_t written = emitPatches(lod, indices.data(), counts.data(), dirty.data());
    const size_t rewritten = size_t(std::count(dirty.begin(), dirty.end(), uint8_t(1)));
    MESSAGE("camera moved: " << moved.activated << " activated, " << moved.deactivated << " deactivated, "
                             << rewritten << " of " << patches << " patches rewritten (" << written
                             << " triangles)");
    CHECK(rewritten == moved.dirty_patches);
    CHECK(rewritten < patches / 4);
    CHECK(patchTriangles(asset, indices, counts) == compactTriangles(asset, lod));

    // Through every kind of selection, coarse and fine, the slots rewritten only when dirty still
    // hold exactly the selection: no patch missed its change.
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    const uint32_t levels = getAssetInfo(asset).level_count;
    for (int step = 0; step < 40; ++step)
    {
        CAPTURE(step);
        if (step % 10 == 3)
            selectLevel(lod, uint32_t(step / 10) % (levels + 1));
        else if (step % 10 == 7)
            selectByTriangles(lod, size_t((unit(rng) + 1.0f) * 0.5f * float(lodTriangleBound(asset))));
        else
        {
            const glm::vec3 eye =
                c + glm::vec3(unit(rng), 0.5f * unit(rng), unit(rng)) * (0.3f + 2.0f * (unit(rng) + 1.0f));
            selectByView(lod, cameraAt(eye, c, step % 2 ? 1.0f : 4.0f));
        }
        emitPatches(lod, indices.data(), counts.data(), nullptr);
        REQUIRE(patchTriangles(asset, indices, counts) == compactTriangles(asset, lod));
    }
    destroyLod(lod);
}

TEST_CASE("lod: patches of a level not streamed yet hold the faces drawn over them")
{
    // Base and level 1 of the bunny: its patches are faces of level 2, not loaded yet.
    const std::vector<uint8_t>& bytes = bunny().bytes;
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    loadBunnyPrefix(1, &asset, &lod);
    const size_t patches = lodPatchCount(asset);
    std::vector<uint32_t> indices(lodPatchCapacity(asset) * patches * 3), counts(patches);
    const glm::vec3 c = center(asset);
    for (float distance : {3.0f, 0.8f, 20.0f})
    {
        const LodStats stats = selectByView(lod, cameraAt(c + glm::vec3(0, 0, distance), c, 0.5f));
        emitPatches(lod, indices.data(), counts.data(), nullptr);
        const auto from_patches = patchTriangles(asset, indices, counts);
        CHECK(from_patches.size() == stats.triangles);
        CHECK(from_patches == compactTriangles(asset, lod));
    }
    REQUIRE(streamAsset(asset, bytes.data(), bytes.size(), nullptr) == Status::ok);
    const LodStats fine = selectByView(lod, cameraAt(c + glm::vec3(0, 0, 0.8f), c, 0.5f));
    emitPatches(lod, indices.data(), counts.data(), nullptr);
    CHECK(patchTriangles(asset, indices, counts).size() == fine.triangles);
    CHECK(patchTriangles(asset, indices, counts) == compactTriangles(asset, lod));
    destroyLod(lod);
    destroyAsset(asset);
}

TEST_CASE("lod: a streamed asset refines as its levels arrive, with the same Lod")
{
    const std::vector<uint8_t>& bytes = bunny().bytes;
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    loadBunnyPrefix(1, &asset, &lod);
    const glm::vec3 c = center(asset);
    const Camera camera = cameraAt(c + glm::vec3(0, 0, 3), c, 0.5f);
    const LodStats coarse = selectByView(lod, camera);
    checkWatertight(output(asset, lod));
    REQUIRE(streamAsset(asset, bytes.data(), bytes.size(), nullptr) == Status::ok);
    const LodStats fine = selectByView(lod, camera);
    checkWatertight(output(asset, lod));
    CHECK(fine.triangles > coarse.triangles);
    destroyLod(lod);
    destroyAsset(asset);
}

TEST_CASE("lod: measured bounds of a streamed asset are those of the asset loaded whole")
{
    // Each level that arrives measures every coarser vertex again, against the new finest level.
    const std::vector<uint8_t>& bytes = bunny().bytes;
    const Asset* whole = bunnyExact().asset;
    const uint32_t levels = getAssetInfo(whole).level_count;
    const size_t vertices = levelVertexCount(whole, levels);
    Asset* asset = nullptr;
    REQUIRE(loadAsset(bytes.data(), levelPrefixBytes(bytes.data(), bytes.size(), 1),
                      kLoadPrefix | kLoadExactBounds, &asset, nullptr) == Status::ok);
    const std::vector<float> coarse(vertexErrorBounds(asset),
                                    vertexErrorBounds(asset) + levelVertexCount(asset, 1));
    for (uint32_t j = 2; j <= levels; ++j)
        REQUIRE(streamAsset(asset, bytes.data(), levelPrefixBytes(bytes.data(), bytes.size(), j), nullptr) ==
                Status::ok);
    const float* streamed = vertexErrorBounds(asset);
    CHECK(std::memcmp(streamed, vertexErrorBounds(whole), vertices * sizeof(float)) == 0);
    // Against a finer surface the level-1 vertices' bounds change.
    size_t changed = 0;
    for (size_t v = levelVertexCount(asset, 0); v < coarse.size(); ++v)
        changed += coarse[v] != streamed[v];
    CHECK(changed > coarse.size() / 2);
    destroyAsset(asset);
}

TEST_CASE("lod: a partly decoded level is drawn watertight within the tolerance, and refines in place as it "
          "arrives")
{
    // The bunny's prefix of level 2 with kLoadPartialLevels (level 3 at its predictions), that
    // prefix with half of level 3's chunks, and the base's coarse chunk alone (level 1 predicted
    // from the base vertices at their coarse cells' centres).
    const std::vector<uint8_t>& bytes = bunny().bytes;
    uint64_t chunk_ends[format::kMaxChunks], base_ends[2];
    const uint32_t chunks =
        levelChunkPrefixBytes(bytes.data(), bytes.size(), 3, chunk_ends, format::kMaxChunks);
    REQUIRE(chunks >= 4);
    REQUIRE(levelChunkPrefixBytes(bytes.data(), bytes.size(), 0, base_ends, 2) == 2);
    const std::pair<uint64_t, uint32_t> prefixes[] = {{levelPrefixBytes(bytes.data(), bytes.size(), 2), 3},
                                                      {chunk_ends[chunks / 2 - 1], 3},
                                                      {base_ends[0], 1}};
    for (const auto& [size, levels] : prefixes)
        for (Loaded* whole : bothBounds())
        {
            const uint32_t bounds = exactBounds(*whole) ? uint32_t(kLoadExactBounds) : 0u;
            CAPTURE(bounds);
            CAPTURE(size);
            Asset* asset = nullptr;
            Lod* lod = nullptr;
            REQUIRE(loadAsset(bytes.data(), size_t(size), kLoadPrefix | kLoadPartialLevels | bounds, &asset,
                              nullptr) == Status::ok);
            REQUIRE(getAssetInfo(asset).levels_loaded == levels);
            REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
            const std::vector<glm::vec3> samples = finestSamples(asset, lod);
            const glm::vec3 c = center(asset);
            std::mt19937 rng(3);
            std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
            Camera camera{};
            for (int trial = 0; trial < 8; ++trial)
            {
                CAPTURE(trial);
                const glm::vec3 eye = c + glm::normalize(glm::vec3(unit(rng), 0.5f * unit(rng), unit(rng))) *
                                              (0.4f + 1.5f * (unit(rng) + 1.0f));
                camera = cameraAt(eye, c, trial % 2 ? 1.0f : 0.5f);
                camera.hysteresis = 1.0f;
                const LodStats stats = selectByView(lod, camera);
                CHECK(stats.active_vertices > 0);
                checkWatertight(output(asset, lod));
                size_t seen = 0;
                const float worst = worstPixels(asset, lod, samples, camera, &seen);
                CHECK(seen > 0);
                CHECK(worst <= camera.tolerance * 1.001f + 1e-4f);
            }
            // The rest arrives: the same Lod selects what a Lod on the whole asset does.
            REQUIRE(streamAsset(asset, bytes.data(), bytes.size(), nullptr) == Status::ok);
            REQUIRE(getAssetInfo(asset).levels_complete == getAssetInfo(asset).level_count);
            selectByView(lod, camera);
            Lod* fresh = nullptr;
            REQUIRE(createLod(whole->asset, &fresh, nullptr) == Status::ok);
            selectByView(fresh, camera);
            CHECK(triangles(asset, lod) == triangles(whole->asset, fresh));
            destroyLod(fresh);
            destroyLod(lod);
            destroyAsset(asset);
        }
}

TEST_CASE("lod: the smooth level (kLoadSmoothLevel) is one more level, closer to the input, drawn watertight "
          "within the tolerance")
{
    const Loaded& plain = bunny();
    const std::vector<uint8_t>& bytes = plain.bytes;
    const uint32_t levels = getAssetInfo(plain.asset).level_count;
    const Mesh input = readMesh(test::bunnyPath());
    for (uint32_t bounds : {0u, uint32_t(kLoadExactBounds)})
    {
        CAPTURE(bounds);
        Asset* asset = nullptr;
        Lod* lod = nullptr;
        REQUIRE(loadAsset(bytes.data(), bytes.size(), kLoadSmoothLevel | bounds, &asset, nullptr) ==
                Status::ok);
        const AssetInfo info = getAssetInfo(asset);
        REQUIRE(info.levels_loaded == levels + 1);
        CHECK(info.levels_complete == levels);
        CHECK(lodTriangleBound(asset) == 4 * lodTriangleBound(plain.asset));
        // The asset's levels are where they were; the smooth one is closer to the input.
        const size_t finest = levelVertexCount(plain.asset, levels);
        CHECK(std::memcmp(assetPositions(asset), assetPositions(plain.asset), finest * 12) == 0);
        LevelInfo l;
        REQUIRE(getLevelInfo(asset, levels + 1, &l));
        CHECK(l.decoded_vertices == 0);
        CHECK(l.new_vertices == levelVertexCount(asset, levels + 1) - finest);
        CHECK(l.prefix_bytes == bytes.size());
        if (bounds == 0)
        {
            const double smooth = compareMeshes(input, levelMesh(asset, levels + 1), {100000}).psnr();
            const double coded = compareMeshes(input, levelMesh(plain.asset, levels), {100000}).psnr();
            MESSAGE("bunny: finest level " << coded << " dB, smooth level " << smooth << " dB");
            CHECK(smooth > coded + 1.0);
        }
        REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
        const std::vector<glm::vec3> samples = finestSamples(asset, lod);
        const glm::vec3 c = center(asset);
        std::mt19937 rng(5);
        std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
        for (int trial = 0; trial < 6; ++trial)
        {
            CAPTURE(trial);
            const glm::vec3 eye = c + glm::normalize(glm::vec3(unit(rng), 0.5f * unit(rng), unit(rng))) *
                                          (0.3f + 1.0f * (unit(rng) + 1.0f));
            Camera camera = cameraAt(eye, c, trial % 2 ? 1.0f : 0.5f);
            camera.hysteresis = 1.0f;
            selectByView(lod, camera);
            checkWatertight(output(asset, lod));
            size_t seen = 0;
            CHECK(worstPixels(asset, lod, samples, camera, &seen) <= camera.tolerance * 1.001f + 1e-4f);
            CHECK(seen > 0);
        }
        selectLevel(lod, levels + 1);
        checkWatertight(output(asset, lod));
        destroyLod(lod);

        // Streamed from the last level's start: the smooth level is drawn at once, predicted from
        // the partial level, and placed again as each chunk moves it; a Lod kept across the
        // stream calls draws it watertight at every step.
        Asset* streamed = nullptr;
        REQUIRE(loadAsset(bytes.data(), levelPrefixBytes(bytes.data(), bytes.size(), levels - 1),
                          kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel | bounds, &streamed,
                          nullptr) == Status::ok);
        CHECK(getAssetInfo(streamed).levels_loaded == levels + 1);
        CHECK(getAssetInfo(streamed).levels_complete == levels - 1);
        REQUIRE(createLod(streamed, &lod, nullptr) == Status::ok);
        uint64_t ends[format::kMaxChunks];
        const uint32_t chunks =
            levelChunkPrefixBytes(bytes.data(), bytes.size(), levels, ends, format::kMaxChunks);
        REQUIRE(chunks >= 2);
        for (uint32_t k = 0; k < chunks; ++k)
        {
            CAPTURE(k);
            REQUIRE(streamAsset(streamed, bytes.data(), size_t(ends[k]), nullptr) == Status::ok);
            REQUIRE(getAssetInfo(streamed).levels_loaded == levels + 1);
            Camera camera = cameraAt(c + glm::vec3(0.0f, 0.2f, 0.6f + 0.1f * float(k)), c, 1.0f);
            selectByView(lod, camera);
            checkWatertight(output(streamed, lod));
        }
        destroyLod(lod);
        REQUIRE(getAssetInfo(streamed).levels_complete == levels);
        const size_t all = levelVertexCount(asset, levels + 1);
        CHECK(std::memcmp(assetPositions(streamed), assetPositions(asset), all * 12) == 0);
        CHECK(std::memcmp(vertexErrorBounds(streamed), vertexErrorBounds(asset), all * 4) == 0);
        destroyAsset(streamed);
        destroyAsset(asset);
    }
}

TEST_CASE("lod: patches rewritten only when dirty hold the selection while chunks move vertices")
{
    // A renderer's buffer kept across stream calls: a chunk that moves vertices can turn a quad's
    // diagonal in a patch whose vertices stay as they were, so after a stream call every patch is
    // rewritten (found by a reviewing helper's fuzz: 8 of 200 cameras kept a stale diagonal).
    const std::vector<uint8_t>& bytes = bunny().bytes;
    Asset* asset = nullptr;
    Lod* lod = nullptr;
    loadBunnyPrefix(1, &asset, &lod, kLoadPartialLevels);
    const size_t patches = lodPatchCount(asset);
    std::vector<uint32_t> indices(lodPatchCapacity(asset) * patches * 3), counts(patches);
    std::vector<uint8_t> dirty(patches);
    const glm::vec3 c = center(asset);
    std::mt19937 rng(19);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    std::vector<uint64_t> points;
    for (uint32_t j = 2; j <= getAssetInfo(asset).level_count; ++j)
    {
        uint64_t ends[format::kMaxChunks];
        const uint32_t n = levelChunkPrefixBytes(bytes.data(), bytes.size(), j, ends, format::kMaxChunks);
        points.insert(points.end(), ends, ends + n);
    }
    size_t full_rewrites = 0;
    for (size_t step = 0; step < points.size(); ++step)
    {
        CAPTURE(step);
        const uint32_t before = getAssetInfo(asset).revision;
        REQUIRE(streamAsset(asset, bytes.data(), size_t(points[step]), nullptr) == Status::ok);
        const bool changed = getAssetInfo(asset).revision != before;
        for (int frame = 0; frame < 2; ++frame)
        {
            const glm::vec3 eye = c + glm::normalize(glm::vec3(unit(rng), 0.4f * unit(rng), unit(rng))) *
                                          (0.4f + 1.2f * (unit(rng) + 1.0f));
            Camera camera = cameraAt(eye, c, frame == 0 ? 1.0f : 3.0f);
            camera.hysteresis = 1.0f;
            const LodStats stats = selectByView(lod, camera);
            emitPatches(lod, indices.data(), counts.data(), dirty.data());
            const size_t rewritten = size_t(std::count(dirty.begin(), dirty.end(), uint8_t(1)));
            CHECK(rewritten == stats.dirty_patches);
            if (changed && frame == 0)
            {
                CHECK(rewritten == patches);
                ++full_rewrites;
            }
            CHECK(patchTriangles(asset, indices, counts) == compactTriangles(asset, lod));
        }
    }
    CHECK(full_rewrites > 10);
    destroyLod(lod);
    destroyAsset(asset);

    // An emission straight after a stream call, with no selection between, rewrites everything too.
    loadBunnyPrefix(2, &asset, &lod, kLoadPartialLevels);
    selectByView(lod, cameraAt(c + glm::vec3(0, 0, 2), c, 1.0f));
    emitPatches(lod, indices.data(), counts.data(), dirty.data());
    emitPatches(lod, indices.data(), counts.data(), dirty.data());
    CHECK(std::count(dirty.begin(), dirty.end(), uint8_t(1)) == 0);
    REQUIRE(streamAsset(asset, bytes.data(), size_t(points[points.size() / 2]), nullptr) == Status::ok);
    emitPatches(lod, indices.data(), counts.data(), dirty.data());
    CHECK(size_t(std::count(dirty.begin(), dirty.end(), uint8_t(1))) == patches);
    destroyLod(lod);
    destroyAsset(asset);
}

TEST_CASE("lod: the view-dependent mesh stays within the pixel tolerance of the finest level")
{
    for (Loaded* loaded : bothBounds())
    {
        Loaded& b = *loaded;
        CAPTURE(exactBounds(b));
        const glm::vec3 c = center(b.asset);
        const float diagonal = diagonalOf(b.asset);
        const std::vector<glm::vec3> samples = finestSamples(b.asset, b.lod);
        std::mt19937 rng(11);
        std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
        for (int trial = 0; trial < 16; ++trial)
        {
            CAPTURE(trial);
            glm::vec3 direction(unit(rng), 0.5f * unit(rng), unit(rng));
            const float distance = diagonal * (0.6f + (trial < 10 ? 2.0f : 5.0f) * (unit(rng) + 1.0f));
            const glm::vec3 eye = c + glm::normalize(direction) * distance;
            const float tolerance = trial % 2 ? 1.0f : 3.0f;
            const Camera camera =
                cameraAt(eye, c + glm::vec3(unit(rng), unit(rng), 0.0f) * diagonal * 0.2f, tolerance);
            const LodStats stats = selectByView(b.lod, camera);
            size_t seen = 0;
            const float worst = worstPixels(b.asset, b.lod, samples, camera, &seen);
            MESSAGE(std::string(exactBounds(b) ? "exact bounds, " : "")
                    << "camera " << trial << ": " << stats.triangles << " triangles, " << seen
                    << " samples in view, worst " << worst << " px (tolerance " << tolerance << ")");
            CHECK(seen > 0);
            CHECK(worst <= tolerance * 1.001f + 1e-4f);
        }
    }
}

TEST_CASE("lod: along a path in and out again, with the default hysteresis, every frame is within the tolerance")
{
    // The hysteresis keeps vertices past the point where they would be chosen; the frames on the
    // way out must still be within the tolerance (they keep more, not less), and so the frames in.
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    const float diagonal = diagonalOf(b.asset);
    const std::vector<glm::vec3> samples = finestSamples(b.asset, b.lod);
    Lod* lod = nullptr;
    REQUIRE(createLod(b.asset, &lod, nullptr) == Status::ok);
    float worst_out = 0.0f;
    for (int f = 0; f < 12; ++f)
    {
        const float t = f < 6 ? float(f) / 5.0f : float(11 - f) / 5.0f; // 0 -> 1 -> 0
        const float distance = diagonal * (3.0f - 2.4f * t);
        const glm::vec3 eye = c + distance * glm::normalize(glm::vec3(0.5f + 0.1f * float(f), 0.3f, 1.0f));
        Camera camera = cameraAt(eye, c, 1.0f);
        REQUIRE(camera.hysteresis < 1.0f); // the default's
        const LodStats stats = selectByView(lod, camera);
        size_t seen = 0;
        const float worst = worstPixels(b.asset, lod, samples, camera, &seen);
        CAPTURE(f);
        CAPTURE(stats.triangles);
        CHECK(seen > 0);
        CHECK(worst <= camera.tolerance * 1.001f + 1e-4f);
        if (f >= 6)
            worst_out = std::max(worst_out, worst);
    }
    MESSAGE("on the way out, worst " << worst_out << " px at 1 px");
    destroyLod(lod);
}

TEST_CASE("lod: close cameras that see part of the bunny or of fandisk stay within the tolerance, both ways")
{
    // Each camera stands 0.2-0.6 diagonals from a point of the surface and looks at it: much of the
    // object lies outside the view or behind the camera. Both ways: the finest level's points to
    // the LOD mesh, and the LOD mesh's points (vertices and centroids) to the finest level.
    const std::vector<uint8_t> fandisk = cookAsset(readMesh(test::fandiskPath()), CookOptions());
    const std::vector<uint8_t>* assets[] = {&bunny().bytes, &fandisk};
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    for (const std::vector<uint8_t>* bytes : assets)
        for (const uint32_t flags : {0u, uint32_t(kLoadExactBounds)})
        {
            Loaded l(*bytes, flags);
            CAPTURE(bytes->size());
            CAPTURE(flags);
            const float diagonal = diagonalOf(l.asset);
            const std::vector<glm::vec3> samples = finestSamples(l.asset, l.lod);
            const Mesh finest = output(l.asset, l.lod);
            size_t partial = 0;
            for (int trial = 0; trial < 8; ++trial)
            {
                CAPTURE(trial);
                const glm::vec3 at = samples[std::uniform_int_distribution<size_t>(0, samples.size() - 1)(rng)];
                const glm::vec3 direction = glm::normalize(glm::vec3(unit(rng), unit(rng), unit(rng)) + 0.01f);
                const glm::vec3 eye = at + direction * diagonal * (0.4f + 0.2f * unit(rng));
                const float tolerance = trial % 2 ? 1.0f : 2.0f;
                const Camera camera = cameraAt(eye, at, tolerance);
                const LodStats stats = selectByView(l.lod, camera);
                size_t seen = 0;
                const float worst = worstPixels(l.asset, l.lod, samples, camera, &seen);
                // The other way: the LOD mesh's points against the finest level.
                const Mesh coarse = output(l.asset, l.lod);
                std::vector<glm::vec3> coarse_samples;
                for (size_t t = 0; t < coarse.triangleCount(); ++t)
                    for (int k = 0; k < 4; ++k)
                        coarse_samples.push_back(
                            k < 3 ? coarse.positions[coarse.indices[t * 3 + size_t(k)]]
                                  : (coarse.positions[coarse.indices[t * 3]] +
                                     coarse.positions[coarse.indices[t * 3 + 1]] +
                                     coarse.positions[coarse.indices[t * 3 + 2]]) /
                                        3.0f);
                size_t coarse_seen = 0;
                const float back = worstPixelsTo(finest, coarse_samples, camera, &coarse_seen);
                MESSAGE((std::string(flags ? "exact bounds, " : "") + (bytes == &fandisk ? "fandisk" : "bunny"))
                        << " camera " << trial << ": "
                        << stats.triangles << " triangles, " << seen << " of " << samples.size()
                        << " finest points in view, worst " << worst << " px, the other way " << back
                        << " px (tolerance " << tolerance << ")");
                CHECK(seen > 0);
                CHECK(coarse_seen > 0);
                CHECK(worst <= tolerance * 1.001f + 1e-4f);
                CHECK(back <= tolerance * 1.001f + 1e-4f);
                partial += seen < samples.size();
            }
            CHECK(partial >= 4); // most of the cameras see the object in part
        }
}

TEST_CASE("lod: the finest level's normals measure better than the LOD mesh's own, clearly so when coarse")
{
    // The two ways to get normals at equal runtime cost (none is stored in the asset): the
    // area-weighted normals of the finest level (assetNormals, computed once at load) or those of
    // the mesh being drawn (recomputed whenever it changes). Measured against the input: the angle
    // between a vertex's normal and the area-weighted normal of the input around its closest point.
    Loaded& b = bunny();
    const Mesh input = readMesh(test::bunnyPath());
    std::vector<glm::vec3> input_normals(input.positions.size(), glm::vec3(0.0f));
    for (size_t t = 0; t < input.triangleCount(); ++t)
    {
        const uint32_t* v = &input.indices[t * 3];
        const glm::vec3 n = glm::cross(input.positions[v[1]] - input.positions[v[0]],
                                       input.positions[v[2]] - input.positions[v[0]]);
        for (int k = 0; k < 3; ++k)
            input_normals[v[k]] += n;
    }
    const TriangleBvh bvh(input);
    auto reference = [&](const glm::vec3& p)
    {
        const TriangleBvh::Closest c = bvh.closestPoint(p, INFINITY);
        const uint32_t* v = &input.indices[size_t(c.triangle) * 3];
        return glm::normalize(input_normals[v[0]] + input_normals[v[1]] + input_normals[v[2]]);
    };
    const size_t finest = levelTriangleCount(b.asset, getAssetInfo(b.asset).level_count);
    const float* asset_normals = assetNormals(b.asset);
    double finest_sum = 0.0, own_sum = 0.0;
    for (double ratio : {0.02, 0.2, 0.6})
    {
        selectByTriangles(b.lod, size_t(ratio * double(finest)));
        const Mesh m = output(b.asset, b.lod);
        std::vector<glm::vec3> own(m.positions.size(), glm::vec3(0.0f));
        std::vector<uint8_t> used(m.positions.size(), 0);
        for (size_t t = 0; t < m.triangleCount(); ++t)
        {
            const uint32_t* v = &m.indices[t * 3];
            const glm::vec3 n =
                glm::cross(m.positions[v[1]] - m.positions[v[0]], m.positions[v[2]] - m.positions[v[0]]);
            for (int k = 0; k < 3; ++k)
            {
                own[v[k]] += n;
                used[v[k]] = 1;
            }
        }
        double finest_error = 0.0, own_error = 0.0;
        size_t count = 0;
        for (size_t v = 0; v < m.positions.size(); ++v)
        {
            if (!used[v])
                continue;
            const glm::vec3 r = reference(m.positions[v]);
            const glm::vec3 a(asset_normals[v * 3], asset_normals[v * 3 + 1], asset_normals[v * 3 + 2]);
            finest_error += std::acos(std::clamp(double(glm::dot(a, r)), -1.0, 1.0));
            own_error += std::acos(std::clamp(double(glm::dot(glm::normalize(own[v]), r)), -1.0, 1.0));
            ++count;
        }
        finest_error = finest_error / double(count) * 180.0 / 3.14159265358979;
        own_error = own_error / double(count) * 180.0 / 3.14159265358979;
        MESSAGE("ratio " << ratio << ": mean normal error " << finest_error << " degrees (finest level's), "
                         << own_error << " degrees (the LOD mesh's own)");
        // Measured: at 2 % the finest level's normals are far better (6.6 against 11.2 degrees); from
        // 20 % on the two agree within 0.1 degree, the LOD's own slightly ahead at 20 %.
        if (ratio < 0.05)
            CHECK(finest_error < 0.8 * own_error);
        finest_sum += finest_error;
        own_sum += own_error;
    }
    CHECK(finest_sum < own_sum);
}

TEST_CASE("lod: geomorphs start on the surface as it was and end in place")
{
    Loaded& b = bunny();
    const Asset* a = b.asset;
    selectLevel(b.lod, 1);
    advanceMorph(b.lod, 1.0f, nullptr); // level 1 in place
    const Mesh coarse = output(a, b.lod);
    const TriangleBvh bvh(coarse);
    selectLevel(b.lod, 2);
    std::vector<uint32_t> changed(lodVertexBound(a));
    // At t = 0 every new vertex of level 2 sits at its edge's midpoint: on level 1's triangles.
    const float* origin = assetMorphOrigins(a);
    const float* t = lodMorphWeights(b.lod);
    float worst = 0.0f;
    for (size_t v = levelVertexCount(a, 1); v < levelVertexCount(a, 2); ++v)
    {
        CHECK(t[v] == 0.0f);
        const glm::vec3 o(origin[v * 3], origin[v * 3 + 1], origin[v * 3 + 2]);
        worst = std::max(worst, std::sqrt(bvh.closestPoint(o, INFINITY).distance_sq));
    }
    CHECK(worst < 1e-5f);
    // Four steps of 1/4: every weight reaches 1 and nothing is left morphing.
    size_t steps = 0;
    while (advanceMorph(b.lod, 0.25f, changed.data()) > 0)
        ++steps;
    CHECK(steps == 4);
    for (size_t v = 0; v < levelVertexCount(a, 2); ++v)
        CHECK(t[v] == 1.0f);
}

namespace
{
size_t g_allocations = 0;
void* countedAllocate(size_t n) // on malloc, so that the global operator new counts only what bypasses it
{
    ++g_allocations;
    return std::malloc(n);
}
void countedFree(void* p)
{
    std::free(p);
}
} // namespace

TEST_CASE("lod: selecting and emitting never allocate, even when everything is wanted")
{
    Loaded& b = bunny();
    const glm::vec3 c = center(b.asset);
    std::vector<uint32_t> indices(lodTriangleBound(b.asset) * 3);
    const size_t patches = lodPatchCount(b.asset);
    std::vector<uint32_t> patch_indices(lodPatchCapacity(b.asset) * patches * 3), counts(patches);
    std::vector<uint32_t> changed(lodVertexBound(b.asset));
    g_allocations = 0;
    setAllocator(countedAllocate, countedFree);
    // And nothing past the hook: a plain std::vector or new in the runtime would not call it.
    test::HeapCount heap;
    for (float tolerance : {0.0f, 0.01f, 1.0f, 100.0f})
    {
        selectByView(b.lod, cameraAt(c + glm::vec3(0.1f, 0.2f, 1.5f), c, tolerance));
        emitTriangles(b.lod, indices.data());
        emitPatches(b.lod, patch_indices.data(), counts.data(), nullptr);
        advanceMorph(b.lod, 0.5f, changed.data());
    }
    for (double ratio : {1.0, 0.3, 0.0})
        selectByTriangles(b.lod, size_t(ratio * double(lodTriangleBound(b.asset))));
    for (uint32_t level = 0; level <= getAssetInfo(b.asset).level_count; ++level)
        selectLevel(b.lod, level);
    const size_t heap_calls = heap.calls();
    setAllocator(nullptr, nullptr);
    CHECK(g_allocations == 0);
    CHECK(heap_calls == 0);
}
