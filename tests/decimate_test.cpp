// Base mesh decimation: topology and creases kept on real meshes, error bounds that hold, cover
// sets that are complete, and bad input survived.
#include "fixtures.h"

#include "bvh.h"
#include "decimate.h"
#include "distance.h"
#include "error.h"
#include "io/mesh_io.h"
#include "mesh_report.h"
#include "parallel.h"
#include "range_image.h"
#include "reconstruct.h"

#include <doctest/doctest.h>

#include <atomic>
#include <meshoptimizer.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <map>
#include <set>

using namespace wavelod;

namespace
{

// A torus with two holes cut into it: genus 1, two boundary loops.
Mesh holedTorus()
{
    Mesh t = test::torus(160, 48);
    Mesh out;
    out.positions = t.positions;
    for (size_t f = 0; f < t.triangleCount(); ++f)
    {
        glm::vec3 c = (t.positions[t.indices[f * 3]] + t.positions[t.indices[f * 3 + 1]] +
                       t.positions[t.indices[f * 3 + 2]]) /
                      3.0f;
        bool in_hole = glm::length(c - glm::vec3(1.3f, 0, 0)) < 0.15f ||
                       glm::length(c - glm::vec3(-1.0f, 0, 0.3f)) < 0.12f;
        if (!in_hole)
            out.indices.insert(out.indices.end(), t.indices.begin() + long(f * 3),
                               t.indices.begin() + long(f * 3 + 3));
    }
    weldByPosition(out);
    return out;
}

void requireSameTopology(const Mesh& input, const BaseMesh& base)
{
    MeshReport before = analyzeMesh(input), after = analyzeMesh(base.mesh);
    CHECK(after.euler_characteristic == before.euler_characteristic);
    CHECK(after.boundary_loops == before.boundary_loops);
    CHECK(after.components == before.components);
    CHECK(after.isManifold());
    CHECK(after.isConsistentlyOriented());
    CHECK(after.degenerate_triangles == 0);
}

float distanceToSegment(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b)
{
    glm::vec3 d = b - a;
    float t = glm::dot(d, d) > 0.0f ? std::clamp(glm::dot(p - a, d) / glm::dot(d, d), 0.0f, 1.0f) : 0.0f;
    return glm::length(p - (a + d * t));
}

// Feature edges of a mesh as the decimator marks them: two-face edges sharper than `angle` degrees.
std::vector<std::pair<uint32_t, uint32_t>> featureEdges(const Mesh& m, double angle)
{
    std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> faces;
    for (uint32_t f = 0; f < m.triangleCount(); ++f)
        for (int k = 0; k < 3; ++k)
        {
            uint32_t a = m.indices[f * 3 + k], b = m.indices[f * 3 + (k + 1) % 3];
            faces[{std::min(a, b), std::max(a, b)}].push_back(f);
        }
    auto normal = [&](uint32_t f)
    {
        glm::vec3 a = m.positions[m.indices[f * 3]], b = m.positions[m.indices[f * 3 + 1]],
                  c = m.positions[m.indices[f * 3 + 2]];
        return glm::normalize(glm::cross(b - a, c - a));
    };
    std::vector<std::pair<uint32_t, uint32_t>> edges;
    for (const auto& [edge, list] : faces)
        if (list.size() == 2 &&
            glm::dot(normal(list[0]), normal(list[1])) < float(std::cos(angle * M_PI / 180.0)))
            edges.push_back(edge);
    return edges;
}

size_t meshoptTriangles(const Mesh& m, size_t target, Mesh& out)
{
    out.positions = m.positions;
    out.indices.resize(m.indices.size());
    size_t n = meshopt_simplify(out.indices.data(), m.indices.data(), m.indices.size(), &m.positions[0].x,
                                m.positions.size(), sizeof(glm::vec3), target * 3, 1.0f);
    out.indices.resize(n);
    return n / 3;
}

} // namespace

TEST_CASE("decimate: classifies simple, boundary, interior-edge and corner vertices")
{
    std::vector<VertexClass> cube = classifyVertices(test::cube(), 30.0);
    CHECK(std::count(cube.begin(), cube.end(), VertexClass::Corner) == 8);

    Mesh plane = test::gridPlane(4);
    std::vector<VertexClass> p = classifyVertices(plane, 30.0);
    CHECK(p[6] == VertexClass::Simple);   // interior
    CHECK(p[1] == VertexClass::Boundary); // on the border

    // The plane folded by 90 degrees along x = 0.5: the fold's interior vertices are interior edges.
    for (glm::vec3& v : plane.positions)
        if (v.x > 0.5f)
            v = glm::vec3(0.5f, v.y, v.x - 0.5f);
    std::vector<VertexClass> folded = classifyVertices(plane, 30.0);
    CHECK(folded[5 * 2 + 2] == VertexClass::InteriorEdge); // x = 0.5, y = 0.5
    CHECK(folded[2] == VertexClass::Corner);               // a boundary vertex on the fold

    std::vector<VertexClass> bow = classifyVertices(test::bowTie(), 30.0);
    CHECK(bow[0] == VertexClass::Complex);
}

TEST_CASE("decimate: keeps the topology of the bunny, fandisk and a holed torus at 1%")
{
    Mesh torus = holedTorus();
    REQUIRE(analyzeMesh(torus).boundary_loops == 2);
    REQUIRE(*analyzeMesh(torus).genus == 1);
    for (const Mesh& input : {readMesh(test::bunnyPath()), readMesh(test::fandiskPath()), torus})
    {
        DecimateOptions options;
        options.target_ratio = 0.01;
        DecimateReport report;
        BaseMesh base = decimate(input, options, &report);
        CAPTURE(input.triangleCount());
        CHECK(report.stop == StopReason::TargetTriangles);
        CHECK(base.mesh.triangleCount() <= (input.triangleCount() + 99) / 100);
        requireSameTopology(input, base);
        CHECK(report.removed_vertices + report.base_vertices == input.vertexCount());
    }
}

TEST_CASE("decimate: one thread and two give the same base mesh and cover sets")
{
    // The second thread plans removals ahead and merges cover sets; what it does must not depend
    // on when it ran. Checked on a scan, a CAD mesh with creases and a non-manifold mix.
    const Mesh trouble = test::merged(test::merged(test::icosphere(3), test::torus(32, 16)),
                                      test::merged(test::bowTie(), test::fin()));
    for (const Mesh& input : {readMesh(test::bunnyPath()), readMesh(test::fandiskPath()), trouble})
        for (size_t regional : {size_t(0), SIZE_MAX}) // region by region first, or key order throughout
        {
            CAPTURE(input.triangleCount());
            CAPTURE(regional);
            DecimateOptions options;
            options.target_ratio = 0.01;
            options.regional_min_vertices = regional;
            options.threads = 1;
            DecimateReport serial_report, parallel_report;
            const BaseMesh serial = decimate(input, options, &serial_report);
            options.threads = 2;
            const BaseMesh parallel = decimate(input, options, &parallel_report);
            CHECK(serial.mesh.positions == parallel.mesh.positions);
            CHECK(serial.mesh.indices == parallel.mesh.indices);
            CHECK(serial.source_vertex == parallel.source_vertex);
            CHECK(serial.triangle_error == parallel.triangle_error);
            CHECK(serial.feature_edges == parallel.feature_edges);
            CHECK(serial.covers.order == parallel.covers.order);
            CHECK(serial.covers.position == parallel.covers.position);
            CHECK(serial.covers.range_offsets == parallel.covers.range_offsets);
            REQUIRE(serial.covers.ranges.size() == parallel.covers.ranges.size());
            bool same_ranges = true;
            for (size_t r = 0; r < serial.covers.ranges.size(); ++r)
                same_ranges = same_ranges &&
                              serial.covers.ranges[r].begin == parallel.covers.ranges[r].begin &&
                              serial.covers.ranges[r].end == parallel.covers.ranges[r].end;
            CHECK(same_ranges);
            REQUIRE(serial.covers.bounds.size() == parallel.covers.bounds.size());
            bool same_bounds = true;
            for (size_t t = 0; t < serial.covers.bounds.size(); ++t)
                same_bounds = same_bounds && serial.covers.bounds[t].min == parallel.covers.bounds[t].min &&
                              serial.covers.bounds[t].max == parallel.covers.bounds[t].max;
            CHECK(same_bounds);
            CHECK(serial_report.plans == parallel_report.plans);
            CHECK(serial_report.regional_rounds == parallel_report.regional_rounds);
            CHECK(serial_report.stop == parallel_report.stop);
            CHECK(serial_report.cover_closure_added == parallel_report.cover_closure_added);
            for (size_t r = 0; r < kRefusalCount; ++r)
                CHECK(serial_report.refused[r] == parallel_report.refused[r]);
        }
}

TEST_CASE("decimate: keeps the creases of fandisk and stays within its error bound")
{
    const Mesh input = readMesh(test::fandiskPath());
    DecimateOptions options;
    options.target_ratio = 0.01;
    DecimateReport report;
    BaseMesh base = decimate(input, options, &report);
    REQUIRE(base.mesh.triangleCount() > 0);

    // Base vertices are input vertices, exactly.
    TriangleBvh input_bvh(input);
    for (size_t v = 0; v < base.mesh.vertexCount(); ++v)
    {
        REQUIRE(base.source_vertex[v] < input.vertexCount());
        CHECK(base.mesh.positions[v] == input.positions[base.source_vertex[v]]);
        CHECK(input_bvh.closestPoint(base.mesh.positions[v]).distance_sq == 0.0f);
    }

    // Every corner of the crease network is kept.
    std::vector<VertexClass> classes = classifyVertices(input, options.feature_angle);
    std::set<uint32_t> kept(base.source_vertex.begin(), base.source_vertex.end());
    size_t corners = 0;
    for (uint32_t v = 0; v < classes.size(); ++v)
        if (classes[v] == VertexClass::Corner)
        {
            ++corners;
            CHECK(kept.count(v) == 1);
        }
    CHECK(corners > 10);

    // Crease chains that run between corners survive as chains of base edges: every point of
    // them is within the error bound of a base crease edge, and every base crease edge runs
    // along an input crease.
    const auto input_features = featureEdges(input, options.feature_angle);
    std::map<uint32_t, int> degree;
    for (const auto& [a, b] : input_features)
        ++degree[a], ++degree[b];
    std::vector<std::pair<glm::vec3, glm::vec3>> base_segments;
    for (size_t i = 0; i < base.feature_edges.size(); i += 2)
        base_segments.push_back(
            {base.mesh.positions[base.feature_edges[i]], base.mesh.positions[base.feature_edges[i + 1]]});
    REQUIRE(base_segments.size() > 20);
    const float bound = float(report.error_bound);

    // Walk the chains of the input crease graph; check those with corners at both ends.
    std::map<uint32_t, std::vector<uint32_t>> adjacency;
    for (const auto& [a, b] : input_features)
        adjacency[a].push_back(b), adjacency[b].push_back(a);
    std::set<std::pair<uint32_t, uint32_t>> walked;
    size_t checked_chains = 0;
    for (const auto& [start, neighbours] : adjacency)
    {
        if (degree[start] < 3)
            continue;
        for (uint32_t next : neighbours)
        {
            std::vector<uint32_t> chain{start};
            uint32_t prev = start, cur = next;
            while (true)
            {
                chain.push_back(cur);
                if (degree[cur] != 2)
                    break;
                uint32_t n0 = adjacency[cur][0], n1 = adjacency[cur][1];
                uint32_t step = n0 == prev ? n1 : n0;
                prev = cur;
                cur = step;
            }
            if (degree[cur] < 3 || !walked.insert({std::min(start, cur), std::max(start, cur)}).second)
                continue;
            ++checked_chains;
            for (size_t i = 0; i + 1 < chain.size(); ++i)
            {
                glm::vec3 mid = (input.positions[chain[i]] + input.positions[chain[i + 1]]) * 0.5f;
                float best = INFINITY;
                for (const auto& s : base_segments)
                    best = std::min(best, distanceToSegment(mid, s.first, s.second));
                CHECK(best <= bound);
            }
        }
    }
    CHECK(checked_chains > 10);
    for (const auto& s : base_segments)
    {
        glm::vec3 mid = (s.first + s.second) * 0.5f;
        float best = INFINITY;
        for (const auto& [a, b] : input_features)
            best = std::min(best, distanceToSegment(mid, input.positions[a], input.positions[b]));
        CHECK(best <= bound);
    }

    // The measured distance stays within the bound, and below 1.25x meshopt_simplify's.
    DistanceOptions d;
    d.samples = 300000;
    DistanceReport ours = compareMeshes(input, base.mesh, d);
    CHECK(ours.hausdorff <= report.error_bound);
    Mesh simplified;
    size_t meshopt_count = meshoptTriangles(input, base.mesh.triangleCount(), simplified);
    REQUIRE(meshopt_count == base.mesh.triangleCount());
    DistanceReport theirs = compareMeshes(input, simplified, d);
    MESSAGE("fandisk at " << meshopt_count << " triangles: Hausdorff/diagonal wavelod "
                          << ours.relative(ours.hausdorff) << " (bound " << ours.relative(report.error_bound)
                          << "), meshopt_simplify " << theirs.relative(theirs.hausdorff));
    CHECK(ours.hausdorff <= 1.25 * theirs.hausdorff);
}

TEST_CASE("decimate: the error bound holds on the bunny at several sizes")
{
    const Mesh input = readMesh(test::bunnyPath());
    for (size_t target : {7000, 2000, 700})
    {
        DecimateOptions options;
        options.target_triangles = target;
        DecimateReport report;
        BaseMesh base = decimate(input, options, &report);
        DistanceOptions d;
        d.samples = 200000;
        DistanceReport r = compareMeshes(input, base.mesh, d);
        CAPTURE(target);
        CHECK(base.mesh.triangleCount() == target);
        CHECK(r.hausdorff <= report.error_bound);
        // Per triangle: the bound of each base triangle covers the distance of its own samples.
        TriangleBvh input_bvh(input);
        for (size_t t = 0; t < base.mesh.triangleCount(); t += 7)
        {
            glm::vec3 a = base.mesh.positions[base.mesh.indices[t * 3]],
                      b = base.mesh.positions[base.mesh.indices[t * 3 + 1]],
                      c = base.mesh.positions[base.mesh.indices[t * 3 + 2]];
            float far = std::sqrt(input_bvh.closestPoint((a + b + c) / 3.0f).distance_sq);
            CHECK(far <=
                  base.triangle_error[t] + 1e-6f * float(report.diagonal)); // float rounding of the centroid
        }
    }
}

TEST_CASE("decimate: removing region by region keeps the topology, the bound and the quality")
{
    // Large meshes take their small errors region by region (for the caches); forced on here for
    // meshes of a size the tests can afford. The bunny at 2,000 triangles: within its bound, and
    // still closer to the input than meshopt_simplify at the same count (0.73 of its distance when
    // this was written, 0.64 in key order).
    const Mesh bunny = readMesh(test::bunnyPath());
    DecimateOptions options;
    options.regional_min_vertices = 0;
    options.target_triangles = 2000;
    DecimateReport report;
    BaseMesh base = decimate(bunny, options, &report);
    CHECK(report.regional_rounds > 1);
    CHECK(report.regional_removed > bunny.vertexCount() / 4);
    CHECK(report.regional_removed < report.removed_vertices);
    CHECK(base.mesh.triangleCount() == 2000);
    requireSameTopology(bunny, base);
    DistanceOptions d;
    d.samples = 200000;
    const DistanceReport ours = compareMeshes(bunny, base.mesh, d);
    CHECK(ours.hausdorff <= report.error_bound);
    Mesh simplified;
    REQUIRE(meshoptTriangles(bunny, 2000, simplified) == 2000);
    const DistanceReport theirs = compareMeshes(bunny, simplified, d);
    CHECK(ours.hausdorff < theirs.hausdorff);

    // A holed torus keeps its genus and boundaries; fandisk stops at its maximum error, which the
    // rising threshold never passes.
    const Mesh torus = holedTorus();
    options.target_triangles = 0;
    options.target_ratio = 0.01;
    base = decimate(torus, options, &report);
    CHECK(report.regional_rounds > 1);
    requireSameTopology(torus, base);
    options.target_ratio = 0.0;
    options.max_error = 0.002;
    const Mesh fandisk = readMesh(test::fandiskPath());
    base = decimate(fandisk, options, &report);
    CHECK(report.regional_rounds > 1);
    CHECK(report.stop == StopReason::MaxError);
    CHECK(report.error_bound <= 0.002 * report.diagonal);
    const DistanceReport r = compareMeshes(fandisk, base.mesh, d);
    CHECK(r.relative(r.hausdorff) <= 0.002);
}

TEST_CASE("decimate: an exception from the progress callback leaves both threads cleanly, in any phase")
{
    // The callback runs on the main thread, also while the worker removes the other half of a
    // regional round and the two plan and merge for each other: the exception must come out of
    // decimate() (no hang, no crash, no other error), at each of its calls on the bunny region by
    // region.
    struct Cancelled
    {
    };
    const Mesh bunny = readMesh(test::bunnyPath());
    DecimateOptions options;
    options.regional_min_vertices = 0;
    options.target_triangles = 700;
    int calls = 0, throw_at = 0;
    options.progress = [&](double)
    {
        if (++calls == throw_at)
            throw Cancelled();
    };
    decimate(bunny, options);
    const int total = calls;
    REQUIRE(total >= 3); // four when this was written
    for (unsigned threads : {1u, 2u})
        for (throw_at = 1; throw_at <= total; ++throw_at)
        {
            CAPTURE(threads);
            CAPTURE(throw_at);
            options.threads = threads;
            calls = 0;
            CHECK_THROWS_AS(decimate(bunny, options), Cancelled);
        }
}

TEST_CASE("decimate: stops at the maximum error and says why")
{
    const Mesh input = readMesh(test::fandiskPath());
    DecimateOptions options;
    options.max_error = 0.002;
    DecimateReport report;
    BaseMesh base = decimate(input, options, &report);
    CHECK(report.stop == StopReason::MaxError);
    CHECK(report.error_bound <= 0.002 * report.diagonal);
    CHECK(base.mesh.triangleCount() < input.triangleCount() / 2);
    DistanceReport r = compareMeshes(input, base.mesh, {200000});
    CHECK(r.relative(r.hausdorff) <= 0.002);

    options = {};
    options.target_triangles = 1000;
    base = decimate(input, options, &report);
    CHECK(report.stop == StopReason::TargetTriangles);
    CHECK(base.mesh.triangleCount() == 1000);
}

TEST_CASE("decimate: cover sets are complete and hold each base triangle's region")
{
    for (const std::string& path : {test::fandiskPath(), test::bunnyPath()})
    {
        CAPTURE(path);
        const Mesh input = readMesh(path);
        DecimateOptions options;
        options.target_ratio = 0.01;
        DecimateReport report;
        BaseMesh base = decimate(input, options, &report);
        const CoverSets& covers = base.covers;
        REQUIRE(covers.triangleCount() == base.mesh.triangleCount());

        std::vector<uint8_t> covered(input.triangleCount(), 0);
        size_t total = 0, outside_bounds = 0;
        for (size_t t = 0; t < covers.triangleCount(); ++t)
        {
            covers.forEach(t,
                           [&](uint32_t f)
                           {
                               covered[f] = 1;
                               ++total;
                               for (int k = 0; k < 3; ++k)
                               {
                                   glm::vec3 p = input.positions[input.indices[f * 3 + k]];
                                   outside_bounds +=
                                       !(glm::all(glm::greaterThanEqual(p, covers.bounds[t].min)) &&
                                         glm::all(glm::lessThanEqual(p, covers.bounds[t].max)));
                               }
                           });
        }
        CHECK(total == report.cover_total);
        CHECK(outside_bounds == 0);
        CHECK(std::count(covered.begin(), covered.end(), 0) == 0);

        // The input surface nearest to a base triangle's points lies in its cover set: exactly at
        // the vertices and at every point of the 1/4 barycentric grid (where the regular mesh will
        // be sampled); elsewhere the cover holds surface within the triangle's error bound of the
        // nearest.
        TriangleBvh input_bvh(input);
        size_t probes = 0, off_grid = 0, off_grid_exact = 0;
        auto distanceToCover = [&](size_t t, const glm::vec3& p)
        {
            float best = INFINITY;
            covers.forEach(t,
                           [&](uint32_t f)
                           {
                               glm::vec3 q =
                                   closestPointOnTriangle(p, input.positions[input.indices[f * 3]],
                                                          input.positions[input.indices[f * 3 + 1]],
                                                          input.positions[input.indices[f * 3 + 2]]);
                               best = std::min(best, glm::dot(q - p, q - p));
                           });
            return std::sqrt(best);
        };
        const float tolerance = 1e-6f * float(report.diagonal);
        for (size_t t = 0; t < base.mesh.triangleCount(); ++t)
        {
            glm::vec3 a = base.mesh.positions[base.mesh.indices[t * 3]],
                      b = base.mesh.positions[base.mesh.indices[t * 3 + 1]],
                      c = base.mesh.positions[base.mesh.indices[t * 3 + 2]];
            for (int i = 0; i <= 4; ++i)
                for (int j = 0; i + j <= 4; ++j)
                {
                    glm::vec3 p =
                        a * (1.0f - float(i + j) / 4.0f) + b * (float(i) / 4.0f) + c * (float(j) / 4.0f);
                    CHECK(distanceToCover(t, p) <=
                          std::sqrt(input_bvh.closestPoint(p).distance_sq) + tolerance);
                    ++probes;
                }
            for (glm::vec3 w :
                 {glm::vec3(0.6f, 0.2f, 0.2f), glm::vec3(0.2f, 0.7f, 0.1f), glm::vec3(0.1f, 0.3f, 0.6f)})
            {
                glm::vec3 p = a * w.x + b * w.y + c * w.z;
                float nearest = std::sqrt(input_bvh.closestPoint(p).distance_sq),
                      in_cover = distanceToCover(t, p);
                CHECK(in_cover <= nearest + base.triangle_error[t] + tolerance);
                ++off_grid;
                off_grid_exact += in_cover <= nearest + tolerance;
            }
            CHECK(covers.contains(t, covers.order[covers.ranges[covers.range_offsets[t]].begin]));
        }
        MESSAGE(off_grid_exact << " of " << off_grid
                               << " off-grid probes find their exact nearest point in the cover");
        CHECK(probes == base.mesh.triangleCount() * 15);
    }
}

TEST_CASE("decimate: a vertex of very high valence keeps the cover closure to what it needs")
{
    // A 2,000-gon as a fan from one corner (as an OBJ polygon line is read): every removal makes a
    // sliver and is refused, so the base triangles are the input's. Their grid points lie on
    // their own covers and need no search; a search from near the fan's corner visits every
    // triangle around it (a 20,000-gon took 40 s, a 200,000-gon over 100 s).
    Mesh fan;
    const uint32_t n = 2000;
    for (uint32_t i = 0; i < n; ++i)
    {
        const float angle = 2.0f * float(M_PI) * float(i) / float(n);
        fan.positions.push_back({std::cos(angle), std::sin(angle), 0.0f});
    }
    for (uint32_t i = 1; i + 1 < n; ++i)
        fan.indices.insert(fan.indices.end(), {0, i, i + 1});
    DecimateOptions options;
    options.target_ratio = 0.01;
    DecimateReport report;
    const BaseMesh base = decimate(fan, options, &report);
    CHECK(base.mesh.triangleCount() == fan.triangleCount());
    CHECK(report.cover_searches == 0);
    requireSameTopology(fan, base);
    for (size_t t = 0; t < base.mesh.triangleCount(); ++t)
        CHECK(base.covers.size(t) >= 1);

    // Where the base is not on the input the grid points are searched (the closure's outcome is
    // checked by "cover sets are complete" below): the bunny at 1 % searches 9,930 of its 10,440.
    const Mesh bunny = readMesh(test::bunnyPath());
    const BaseMesh bunny_base = decimate(bunny, options, &report);
    CHECK(report.cover_searches > 9 * 15 * bunny_base.mesh.triangleCount() / 10);
}

TEST_CASE("decimate: survives non-manifold, degenerate and duplicated input")
{
    // A bunch of trouble in one mesh: a bow tie, a fin, a duplicated and a degenerate triangle,
    // an isolated vertex, and two ordinary components (a sphere and a torus).
    Mesh m = test::merged(test::merged(test::icosphere(3), test::torus(32, 16)),
                          test::merged(test::bowTie(), test::fin()));
    m.indices.insert(m.indices.end(), {0, 1, 2}); // duplicate of... a new face if not present
    m.indices.insert(m.indices.end(), m.indices.begin(), m.indices.begin() + 3); // exact duplicate of face 0
    m.indices.insert(m.indices.end(), {5, 5, 6});                                // repeated corner
    m.positions.push_back({9, 9, 9});                                            // isolated
    DecimateOptions options;
    options.target_ratio = 0.05;
    DecimateReport report;
    BaseMesh base;
    REQUIRE_NOTHROW(base = decimate(m, options, &report));
    CHECK(report.dropped_degenerate == 1);
    CHECK(report.dropped_duplicate >= 1);
    CHECK(report.vertex_classes[size_t(VertexClass::Complex)] >= 2);
    MeshReport after = analyzeMesh(base.mesh);
    CHECK(after.components == analyzeMesh(m).components);
    CHECK(after.non_manifold_vertices >= 1);
    CHECK(after.non_manifold_edges == 1);

    CHECK_THROWS_WITH_AS(decimate(Mesh{}, options), doctest::Contains("no triangles"), Error);
    Mesh flat;
    flat.positions = {{0, 0, 0}, {1, 0, 0}};
    flat.indices = {0, 0, 1, 1, 1, 0};
    CHECK_THROWS_AS(decimate(flat, options), Error);
    // An index past the last vertex is refused: the readers check theirs, a caller's mesh may not be.
    Mesh dangling = test::icosphere(1);
    dangling.indices[7] = uint32_t(dangling.positions.size());
    CHECK_THROWS_WITH_AS(decimate(dangling, options),
                         doctest::Contains("triangle 2 refers to vertex 42 of 42"), Error);

    // Coordinates whose squares leave float are refused, not decimated into garbage or a crash.
    for (float bad : {NAN, INFINITY, -INFINITY, 1e20f})
    {
        CAPTURE(bad);
        Mesh sphere = test::icosphere(1);
        sphere.positions[3].z = bad;
        CHECK_THROWS_WITH_AS(decimate(sphere, options), doctest::Contains("vertex 3"), Error);
    }
    Mesh large = test::icosphere(1);
    for (glm::vec3& p : large.positions)
        p *= 1e17f;
    CHECK_NOTHROW(decimate(large, options));
}

TEST_CASE("decimate: a mesh of any size is decimated as if it were of unit size")
{
    // Far from a unit, the removal tests' tolerances and squared terms overflowed or underflowed:
    // at 1e10 or 1e-15 nothing was removed. Scaled by a power of two inside, a mesh 2^40 times
    // larger and one 2^40 times smaller give the same base mesh, exactly 2^80 apart.
    DecimateOptions options;
    options.target_triangles = 40;
    auto decimatedAt = [&](float scale)
    {
        Mesh m = test::icosphere(3);
        for (glm::vec3& p : m.positions)
            p *= scale;
        DecimateReport report;
        BaseMesh base = decimate(m, options, &report);
        CHECK(base.mesh.triangleCount() == 40);
        CHECK(std::isfinite(report.error_bound));
        CHECK(report.error_bound > 0.0);
        return base;
    };
    const BaseMesh large = decimatedAt(std::ldexp(1.0f, 40)), small = decimatedAt(std::ldexp(1.0f, -40));
    REQUIRE(large.mesh.positions.size() == small.mesh.positions.size());
    CHECK(large.mesh.indices == small.mesh.indices);
    for (size_t v = 0; v < large.mesh.positions.size(); ++v)
        CHECK(large.mesh.positions[v] == small.mesh.positions[v] * std::ldexp(1.0f, 80));
    for (size_t t = 0; t < large.triangle_error.size(); ++t)
        CHECK(large.triangle_error[t] == small.triangle_error[t] * std::ldexp(1.0f, 80));
    for (float scale : {1e10f, 1e-15f})
    {
        CAPTURE(scale);
        decimatedAt(scale);
    }
    // Scaled up, a tiny mesh far from the origin would leave float's range: refused instead.
    Mesh far = test::icosphere(1);
    for (glm::vec3& p : far.positions)
        p = p * 1e-6f + glm::vec3(1e17f, 0.0f, 0.0f);
    CHECK_THROWS_WITH_AS(decimate(far, options), doctest::Contains("too small for how far"), Error);
}

TEST_CASE("decimate: the bound covers the new edge that closes a boundary vertex's hole")
{
    // Four triangles of a flat strip whose middle bottom vertex is dented inwards: removing it
    // closes the hole with a straight edge across the dent, new surface 0.3 from the input (the
    // removed vertex itself lies on the new triangles, so its own distance is 0).
    for (float dent : {0.3f, -0.3f})
    {
        CAPTURE(dent);
        Mesh m;
        m.positions = {{0, 0, 0}, {1, dent, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}};
        m.indices = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
        DecimateOptions options;
        options.target_triangles = 2;
        DecimateReport report;
        const BaseMesh base = decimate(m, options, &report);
        REQUIRE(base.mesh.triangleCount() == 2);
        DistanceOptions d;
        d.samples = 100000;
        const DistanceReport r = compareMeshes(m, base.mesh, d);
        CHECK(r.hausdorff > 0.25);
        CHECK(r.hausdorff <= report.error_bound);
    }
}

TEST_CASE("decimate: takes a marching-cubes initial mesh of the bunny to 1%")
{
    // The paper's pipeline: range images, marching cubes, then the base mesh. Marching cubes
    // leaves many thin triangles, which the default quality limit must not stall on.
    const Mesh bunny = readMesh(test::bunnyPath());
    ScanOptions scan;
    scan.width = scan.height = 256;
    std::vector<ScanView> views = ringViews(8);
    for (const char* extra : {"top", "bottom", "up60", "down60"})
        views.push_back(parseViews(extra)[0]);
    ReconstructOptions ro;
    ro.voxel = float(computeBounds(bunny).diagonal()) / 160.0f;
    const Mesh initial = reconstructFromScans(scanMesh(bunny, views, scan), ro);
    REQUIRE(initial.triangleCount() > 30000);

    DecimateOptions options;
    options.target_ratio = 0.01;
    DecimateReport report;
    BaseMesh base = decimate(initial, options, &report);
    CHECK(report.stop == StopReason::TargetTriangles);
    requireSameTopology(initial, base);
    DistanceReport r = compareMeshes(initial, base.mesh, {200000});
    CHECK(r.hausdorff <= report.error_bound);
    Mesh simplified;
    meshoptTriangles(initial, base.mesh.triangleCount(), simplified);
    DistanceReport theirs = compareMeshes(initial, simplified, {200000});
    MESSAGE("marching-cubes bunny at " << base.mesh.triangleCount()
                                       << " triangles: Hausdorff/diagonal wavelod " << r.relative(r.hausdorff)
                                       << ", meshopt_simplify " << theirs.relative(theirs.hausdorff));
    CHECK(r.hausdorff <= 1.25 * theirs.hausdorff);
}

TEST_CASE("decimate: the triangles on an edge of three or more, and their neighbours, stay input triangles")
{
    // An icosphere with a fin on one of its edges. The runtime never refines the base triangles on
    // such an edge, nor the halves of their neighbours next to them, so the base keeps those at
    // the input's own resolution.
    Mesh m = test::icosphere(3);
    const uint32_t a = m.indices[0], b = m.indices[1];
    const glm::vec3 tip = (m.positions[a] + m.positions[b]) * 0.5f * 1.6f;
    m.positions.push_back(tip);
    m.indices.insert(m.indices.end(), {a, b, uint32_t(m.positions.size() - 1)});
    REQUIRE(analyzeMesh(m).non_manifold_edges == 1);
    std::set<std::array<uint32_t, 3>> input_triangles;
    for (size_t t = 0; t < m.triangleCount(); ++t)
    {
        std::array<uint32_t, 3> v = {m.indices[t * 3], m.indices[t * 3 + 1], m.indices[t * 3 + 2]};
        std::sort(v.begin(), v.end());
        input_triangles.insert(v);
    }
    DecimateOptions options;
    options.target_triangles = 40;
    options.target_ratio = 0.0;
    const BaseMesh base = decimate(m, options);
    CHECK(base.mesh.triangleCount() < m.triangleCount() / 4);
    // The input triangles around the shared edge: those on it and those sharing an edge with them.
    std::set<std::array<uint32_t, 3>> near;
    for (size_t t = 0; t < m.triangleCount(); ++t)
    {
        const uint32_t* v = &m.indices[t * 3];
        const bool on = (v[0] == a || v[1] == a || v[2] == a) && (v[0] == b || v[1] == b || v[2] == b);
        if (on)
            near.insert({v[0], v[1], v[2]});
    }
    REQUIRE(near.size() == 3);
    size_t kept = 0;
    for (size_t t = 0; t < base.mesh.triangleCount(); ++t)
    {
        std::array<uint32_t, 3> v;
        for (int k = 0; k < 3; ++k)
            v[size_t(k)] = base.source_vertex[base.mesh.indices[t * 3 + size_t(k)]];
        const bool touches_edge = std::count(v.begin(), v.end(), a) + std::count(v.begin(), v.end(), b) == 2;
        std::sort(v.begin(), v.end());
        if (touches_edge)
        {
            CHECK(input_triangles.count(v) == 1);
            ++kept;
        }
    }
    CHECK(kept == 3);
    // Their neighbours across their other edges are input triangles too.
    size_t neighbours = 0;
    for (size_t t = 0; t < base.mesh.triangleCount(); ++t)
    {
        std::array<uint32_t, 3> v;
        for (int k = 0; k < 3; ++k)
            v[size_t(k)] = base.source_vertex[base.mesh.indices[t * 3 + size_t(k)]];
        const bool has_a = std::count(v.begin(), v.end(), a) == 1,
                   has_b = std::count(v.begin(), v.end(), b) == 1;
        if (has_a == has_b)
            continue; // on the edge, or away from it
        // Shares an edge with one of the three: two of its vertices are one of theirs.
        bool adjacent = false;
        for (const auto& n : near)
        {
            int shared = 0;
            for (uint32_t x : v)
                shared += int(std::count(n.begin(), n.end(), x));
            adjacent = adjacent || shared == 2;
        }
        if (!adjacent)
            continue;
        std::sort(v.begin(), v.end());
        CHECK(input_triangles.count(v) == 1);
        ++neighbours;
    }
    CHECK(neighbours >= 4);
}

TEST_CASE("parallel: a part that throws is rethrown on the caller's thread once every part is done")
{
    // It used to end the process (an exception leaving a std::thread calls std::terminate).
    for (unsigned thrower : {0u, 1u, 3u})
    {
        CAPTURE(thrower);
        std::atomic<int> finished{0};
        auto work = [&](unsigned part, unsigned)
        {
            if (part == thrower)
                throw Error("part " + std::to_string(part) + " failed");
            ++finished;
        };
        CHECK_THROWS_WITH_AS(runParts(4, work), ("part " + std::to_string(thrower) + " failed").c_str(),
                             Error);
        CHECK(finished == 3);
    }
    // With several failures the first part's (in part order) is the one rethrown.
    CHECK_THROWS_WITH_AS(runParts(3, [](unsigned part, unsigned) { throw Error(std::to_string(part)); }), "0",
                         Error);
}
