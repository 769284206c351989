// The regular mesh and its coefficients (floating point, before quantization): how close each
// level comes to the initial mesh, how many coefficients are scalars, and creases kept.
#include "fixtures.h"

#include "bvh.h"
#include "decimate.h"
#include "distance.h"
#include "error.h"
#include "io/mesh_io.h"
#include "mesh_report.h"
#include "regular_mesh.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cmath>

using namespace wavelod;

namespace
{

// The base mesh every case here starts from: the input decimated to 1% of its triangles.
BaseMesh baseAtOnePercent(const Mesh& input)
{
    DecimateOptions options;
    options.target_ratio = 0.01;
    return decimate(input, options);
}

} // namespace

TEST_CASE("regular mesh: the bunny's levels converge, with over 90% scalar coefficients")
{
    const Mesh bunny = readMesh(test::bunnyPath());
    BaseMesh base = baseAtOnePercent(bunny);
    RegularMeshReport report;
    RegularMesh regular = buildRegularMesh(bunny, base, {}, &report);
    REQUIRE(report.levels == 4); // 696 * 4^4 = 178,176 >= 69,666
    CHECK(report.triangles == base.mesh.triangleCount() * 256);
    MESSAGE("bunny: " << report.scalarFraction() * 100 << "% scalar coefficients, " << report.seconds
                      << " s");
    CHECK(report.scalarFraction() > 0.9);

    double previous = INFINITY;
    for (size_t level = 0; level <= report.levels; ++level)
    {
        DistanceReport r = compareMeshes(bunny, regular.mesh(level), {200000});
        CAPTURE(level);
        CHECK(r.rms < previous);
        previous = r.rms;
        if (level == report.levels)
        {
            MESSAGE("finest level: RMS " << r.relative(r.rms) << " of the diagonal, PSNR " << r.psnr()
                                         << " dB");
            CHECK(r.relative(r.rms) < 1.0 / 2048.0);
        }
    }
    MeshReport finest = analyzeMesh(regular.mesh(report.levels));
    CHECK(finest.isClosed());
    CHECK(finest.isManifold());
    REQUIRE(finest.genus);
    CHECK(*finest.genus == 0);

    // Scalar coefficients move along the edge's normal; every displaced vertex is on the input.
    TriangleBvh bvh(bunny);
    const float diagonal = float(computeBounds(bunny).diagonal());
    size_t index = base.mesh.vertexCount(), off_surface = 0;
    for (const RegularLevel& level : regular.levels)
        for (size_t i = 0; i < level.edges.size(); ++i, ++index)
            off_surface +=
                std::sqrt(bvh.closestPoint(regular.positions[index]).distance_sq) > 1e-5f * diagonal;
    CHECK(off_surface == 0);
}

TEST_CASE("regular mesh: fandisk keeps its creases at every level")
{
    const Mesh fandisk = readMesh(test::fandiskPath());
    BaseMesh base = baseAtOnePercent(fandisk);
    RegularMeshReport report;
    RegularMesh regular = buildRegularMesh(fandisk, base, {}, &report);
    REQUIRE(report.levels >= 4);
    DistanceReport finest = compareMeshes(fandisk, regular.mesh(report.levels), {300000});
    MESSAGE("fandisk finest level: Hausdorff " << finest.relative(finest.hausdorff) << " of the diagonal, "
                                               << report.scalarFraction() * 100 << "% scalar");
    CHECK(finest.relative(finest.hausdorff) < 0.005);
    // The surface-crease problem would show as a Hausdorff distance that does not shrink with the
    // levels; here every level is at least as close as the one before.
    double previous = INFINITY;
    for (size_t level = 0; level <= report.levels; ++level)
    {
        DistanceReport r = compareMeshes(fandisk, regular.mesh(level), {100000});
        CAPTURE(level);
        CHECK(r.hausdorff <= previous * 1.05);
        previous = r.hausdorff;
    }
    // And the creases themselves: every new vertex on a crease edge lies on the input's crease
    // curves (unquantized here: up to float rounding), at every level.
    Mesh creases; // the input's crease segments, as degenerate triangles for closest-point queries
    creases.positions = fandisk.positions;
    for (size_t i = 0; i + 1 < base.input_feature_edges.size(); i += 2)
        creases.indices.insert(creases.indices.end(), {base.input_feature_edges[i], base.input_feature_edges[i + 1],
                                                       base.input_feature_edges[i + 1]});
    REQUIRE(!creases.indices.empty());
    const TriangleBvh crease_bvh(creases);
    const float diagonal = float(computeBounds(fandisk).diagonal());
    float farthest = 0.0f;
    for (size_t level = 1; level <= report.levels; ++level)
    {
        CAPTURE(level);
        const detail::Level& coarse = regular.topology[level - 1];
        const size_t first = regular.vertexCount(level - 1);
        size_t on_crease = 0;
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            if (!coarse.edges[e].crease)
                continue;
            ++on_crease;
            const glm::vec3 p = regular.positions[first + e];
            farthest = std::max(farthest, glm::length(crease_bvh.closestPoint(p, INFINITY).point - p));
        }
        CHECK(on_crease > 0);
    }
    MESSAGE("fandisk: crease vertices within " << farthest / diagonal << " of the diagonal of the input's creases");
    CHECK(farthest <= 1e-5f * diagonal);
}

TEST_CASE("regular mesh: automatic levels stop before a level that moves away from the input")
{
    const Mesh fandisk = readMesh(test::fandiskPath());
    // At 1% every level comes closer, and the check says so.
    {
        RegularMeshReport report;
        buildRegularMesh(fandisk, baseAtOnePercent(fandisk), {}, &report);
        CHECK(report.dropped_level == 0);
        REQUIRE(report.level_rms.size() == report.levels + 1);
        for (size_t level = 1; level <= report.levels; ++level)
            CHECK(report.level_rms[level] < report.level_rms[level - 1]);
    }
    // A flat plane's levels all lie on it; rounding (1e-8 of the diagonal) is not moving away.
    {
        const Mesh plane = test::gridPlane(64);
        RegularMeshReport report;
        DecimateOptions options;
        options.target_ratio = 0.01;
        buildRegularMesh(plane, decimate(plane, options), {}, &report);
        CHECK(report.levels == 4); // 82 * 4^4 >= 8,192
        CHECK(report.dropped_level == 0);
    }
    // At 64 base triangles the cover-set search lets level 4's new vertices land apart, and its
    // triangles cut through space: asked for, it is farther from the input than level 3 (measured
    // here the way every distance in the project is); left to itself, the remesh stops at 3.
    DecimateOptions options;
    options.target_triangles = 64;
    const BaseMesh base = decimate(fandisk, options);
    REQUIRE(base.mesh.triangleCount() == 64);
    RegularMeshOptions four;
    four.levels = 4;
    RegularMeshReport asked, automatic;
    const RegularMesh all = buildRegularMesh(fandisk, base, four, &asked);
    const RegularMesh kept = buildRegularMesh(fandisk, base, {}, &automatic);
    REQUIRE(asked.levels == 4);
    CHECK(asked.dropped_level == 0);
    CHECK(asked.level_rms[4] > asked.level_rms[3]);
    const double level3 = compareMeshes(fandisk, all.mesh(3), {200000}).rms;
    const double level4 = compareMeshes(fandisk, all.mesh(4), {200000}).rms;
    MESSAGE("fandisk at 64 base triangles: RMS " << level3 << " at level 3, " << level4 << " at level 4");
    CHECK(level4 > level3);

    REQUIRE(automatic.levels == 3);
    CHECK(automatic.dropped_level == 4);
    CHECK(automatic.dropped_rms == asked.level_rms[4]);
    CHECK(automatic.level_rms == std::vector<double>(asked.level_rms.begin(), asked.level_rms.end() - 1));
    // The automatic mesh is the asked one without its last level, bit for bit, and closes up as a
    // finest level (no edges left to split).
    CHECK(kept.positions ==
          std::vector<glm::vec3>(all.positions.begin(), all.positions.begin() + long(all.vertexCount(3))));
    CHECK(kept.mesh(3).indices == all.mesh(3).indices);
    REQUIRE(kept.topology.size() == 4);
    CHECK(kept.topology.back().edges.empty());
    CHECK(kept.topology.back().face_edges.empty());
    CHECK(automatic.triangles == 64 * 64);
}

TEST_CASE("regular mesh: refuses a base mesh without its cover sets")
{
    const Mesh cube = test::cube();
    BaseMesh base;
    base.mesh = cube;
    CHECK_THROWS_AS(buildRegularMesh(cube, base, {}), Error);
    CHECK_THROWS_AS(buildRegularMesh(cube, BaseMesh{}, {}), Error);
}

TEST_CASE("regular mesh: the butterfly stencil lowers the coefficient energy")
{
    for (const std::string& path : {test::bunnyPath(), test::fandiskPath()})
    {
        CAPTURE(path);
        const Mesh input = readMesh(path);
        BaseMesh base = baseAtOnePercent(input);
        RegularMeshOptions midpoint, butterfly;
        midpoint.prediction = Prediction::Midpoint;
        butterfly.prediction = Prediction::Butterfly;
        RegularMeshReport m, b;
        RegularMesh rm = buildRegularMesh(input, base, midpoint, &m);
        RegularMesh rb = buildRegularMesh(input, base, butterfly, &b);
        MESSAGE(path << ": coefficient energy, butterfly / midpoint = "
                     << b.coefficient_energy / m.coefficient_energy);
        CHECK(b.coefficient_energy < 0.95 * m.coefficient_energy);
        DistanceReport dm = compareMeshes(input, rm.mesh(m.levels), {200000});
        DistanceReport db = compareMeshes(input, rb.mesh(b.levels), {200000});
        CHECK(db.rms <= dm.rms);
    }
}

namespace
{

// A flat disc: vertex 0 at the centre, 1..n on the unit circle, faces (0, i, i + 1). Its rim is a
// boundary curve; `crease_spoke` also makes the spoke (0, 1) a crease (vertex 1 a corner).
detail::Level disc(int n, std::vector<detail::Vec3>& positions, bool crease_spoke)
{
    positions.assign(1, detail::Vec3{0.0f, 0.0f, 0.0f});
    detail::Level level;
    for (int i = 0; i < n; ++i)
    {
        const double angle = 2.0 * M_PI * i / n;
        positions.push_back({float(std::cos(angle)), float(std::sin(angle)), 0.0f});
        const uint32_t face[3] = {0u, uint32_t(1 + i), uint32_t(1 + (i + 1) % n)};
        level.faces.insert(level.faces.end(), face, face + 3);
    }
    REQUIRE(detail::buildBaseLevel(level, uint32_t(n + 1)));
    for (detail::Edge& e : level.edges)
        e.crease = crease_spoke && std::min(e.a, e.b) == 0 && std::max(e.a, e.b) == 1 ? 1 : 0;
    return level;
}

float radiusOf(const detail::Vec3& p)
{
    return std::sqrt(p.x * p.x + p.y * p.y + p.z * p.z);
}

} // namespace

TEST_CASE("regular mesh: crease and boundary curves are predicted along the curve")
{
    // A circle in 12 edges: the midpoints are 3.4 % inside it, the four-point rule 0.17 %.
    std::vector<detail::Vec3> p;
    detail::Level level = disc(12, p, false);
    detail::Vector<uint32_t> neighbours;
    detail::findCurveNeighbours(level, neighbours);
    CHECK(neighbours[0] == detail::kNone); // the centre: no curve edge
    int rim = 0;
    for (uint32_t e = 0; e < level.edges.size(); ++e)
    {
        if (level.edges[e].face[1] != detail::kNone)
            continue; // a spoke
        ++rim;
        const float mid = radiusOf(detail::predictVertex(level, p.data(), e, true));
        const float curve = radiusOf(detail::predictVertex(level, p.data(), e, true, neighbours.data()));
        CHECK(std::fabs(1.0f - mid) == doctest::Approx(0.0341).epsilon(0.01));
        CHECK(std::fabs(1.0f - curve) == doctest::Approx(0.00173).epsilon(0.02));
    }
    CHECK(rim == 12);

    // The spoke (0, 1) made a crease: vertex 1 has three curve edges (a corner), vertex 0 one (an
    // end). The rim edges at vertex 1 take the quadratic through the corner and the next two
    // vertices (0.17 % inside the circle); the spoke, with neither end continuing, its midpoint.
    level = disc(12, p, true);
    detail::findCurveNeighbours(level, neighbours);
    CHECK(neighbours[2] == detail::kNone);
    CHECK(neighbours[3] == detail::kNone);
    CHECK(neighbours[0] == detail::kNone);
    for (uint32_t e = 0; e < level.edges.size(); ++e)
    {
        const detail::Edge& edge = level.edges[e];
        const detail::Vec3 curve = detail::predictVertex(level, p.data(), e, true, neighbours.data());
        if (edge.crease)
        {
            CHECK(curve.x == 0.5f);
            CHECK(curve.y == 0.0f);
        }
        else if (edge.face[1] == detail::kNone && (edge.a == 1 || edge.b == 1))
            CHECK(std::fabs(1.0f - radiusOf(curve)) == doctest::Approx(0.00168).epsilon(0.02));
    }
}

TEST_CASE("regular mesh: the lifted variant lowers the L2 error of every truncated reconstruction")
{
    // Section 3.1's filters measured against the interpolating default: the lifted coarse levels
    // sit off the surface but closer to it on average; the finest level is the same.
    for (const std::string& path : {test::bunnyPath(), test::fandiskPath()})
    {
        CAPTURE(path);
        const Mesh input = readMesh(path);
        BaseMesh base = baseAtOnePercent(input);
        RegularMeshOptions ro;
        ro.prediction = Prediction::Midpoint; // the polyhedral subdivision the lifting assumes
        RegularMeshReport report;
        RegularMesh regular = buildRegularMesh(input, base, ro, &report);
        const auto lifted = liftedLevels(regular);
        REQUIRE(lifted.size() == report.levels + 1);
        for (size_t level = 0; level < report.levels; ++level)
        {
            Mesh interpolating = regular.mesh(level), lifted_mesh = interpolating;
            lifted_mesh.positions = lifted[level];
            DistanceReport i = compareMeshes(input, interpolating, {200000});
            DistanceReport l = compareMeshes(input, lifted_mesh, {200000});
            MESSAGE("level " << level << ": RMS/diagonal interpolating " << i.relative(i.rms) << ", lifted "
                             << l.relative(l.rms));
            CAPTURE(level);
            CHECK(l.rms < 0.9 * i.rms);
        }
        CHECK(lifted[report.levels] == regular.positions);
    }
}

TEST_CASE("regular mesh: each part is remeshed onto itself, however close another part comes")
{
    // Two wavy sheets, the second the first raised by far less than the base mesh's error: a
    // search over both would find the other sheet about as often as its own.
    constexpr int kGrid = 40;
    constexpr float kGap = 0.002f;
    Mesh input, sheets[2];
    for (int s = 0; s < 2; ++s)
    {
        const uint32_t first = uint32_t(input.positions.size());
        for (int i = 0; i <= kGrid; ++i)
            for (int j = 0; j <= kGrid; ++j)
            {
                const float x = float(i) / kGrid, y = float(j) / kGrid;
                input.positions.push_back(
                    {x, y, 0.05f * std::sin(9.0f * x) * std::cos(7.0f * y) + kGap * float(s)});
            }
        for (int i = 0; i < kGrid; ++i)
            for (int j = 0; j < kGrid; ++j)
            {
                const uint32_t a = first + uint32_t(i * (kGrid + 1) + j), b = a + kGrid + 1;
                input.indices.insert(input.indices.end(), {a, b, b + 1, a, b + 1, a + 1});
            }
        sheets[s].positions = input.positions;
        sheets[s].indices.assign(input.indices.end() - kGrid * kGrid * 6, input.indices.end());
    }
    const uint32_t sheet_vertices = (kGrid + 1) * (kGrid + 1);
    DecimateOptions options;
    options.target_triangles = 120;
    const BaseMesh base = decimate(input, options);
    REQUIRE(base.mesh.triangleCount() <= 130);
    RegularMeshOptions ro;
    ro.levels = 3;
    const RegularMesh regular = buildRegularMesh(input, base, ro);
    const TriangleBvh on[2] = {TriangleBvh(sheets[0]), TriangleBvh(sheets[1])};

    const Mesh finest = regular.mesh(3);
    size_t off_own = 0, checked = 0;
    for (size_t f = 0; f < finest.triangleCount(); ++f)
    {
        const size_t owner = f >> 6; // the base triangle it lies in (three 1->4 splits)
        const int sheet = base.source_vertex[base.mesh.indices[owner * 3]] < sheet_vertices ? 0 : 1;
        for (int k = 0; k < 3; ++k)
        {
            const glm::vec3 p = finest.positions[finest.indices[f * 3 + size_t(k)]];
            ++checked;
            off_own += on[sheet].closestPoint(p).distance_sq > 1e-5f * 1e-5f;
        }
    }
    INFO(off_own << " of " << checked << " corners off their own sheet");
    CHECK(off_own == 0);
}
