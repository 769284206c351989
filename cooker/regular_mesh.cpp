#include "regular_mesh.h"

#include "bvh.h"
#include "error.h"
#include "mesh_report.h"
#include "parallel.h"

#include "codec.h"
#include "wavelod/format.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>
#include <unordered_set>

namespace wavelod
{

uint8_t coarseStepCode(double growth, int levels, int j)
{
    const int below = levels - 1 - j; // levels between j and the finest
    if (below <= 0 || !(growth > 1.0))
        return 0;
    const double times = std::min(std::pow(std::min(growth, 2.0), double(below)), 2.0);
    return uint8_t(std::lround(8.0 * (times - 1.0)));
}

bool levelMovesAway(double rms, double previous)
{
    // Farther by more than rounding: a flat plane's levels differ by 1e-8 of the diagonal.
    return rms > previous * 1.01 + 1e-6;
}

size_t RegularMesh::vertexCount(size_t level) const
{
    size_t count = positions.size();
    for (size_t j = levels.size(); j > level; --j)
        count -= levels[j - 1].edges.size();
    return count;
}

Mesh RegularMesh::mesh(size_t level) const
{
    Mesh m;
    const size_t count = vertexCount(level);
    m.positions.assign(positions.begin(), positions.begin() + long(count));
    m.indices = level == 0 ? base_indices : levels[level - 1].indices;
    return m;
}

namespace
{

// What a cover-filtered query needs to decide on a triangle of the initial mesh.
struct CoverFilter
{
    const CoverSets* covers;
    const std::vector<glm::vec3>* normals; // unit normals of the initial triangles
    uint32_t owner_a, owner_b;             // base triangles whose covers are searched
    glm::vec3 facing;                      // accepted triangles face this way (zero: any)

    static bool accept(uint32_t triangle, const void* context)
    {
        const CoverFilter& f = *static_cast<const CoverFilter*>(context);
        if (f.facing != glm::vec3(0.0f) && glm::dot((*f.normals)[triangle], f.facing) <= 0.0f)
            return false;
        return f.covers->contains(f.owner_a, triangle) ||
               (f.owner_b != f.owner_a && f.covers->contains(f.owner_b, triangle));
    }
};

uint64_t edgeKey(uint32_t a, uint32_t b)
{
    return (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
}

int32_t quantizeCoefficient(float value, float step)
{
    const double q = std::nearbyint(double(value) / double(step));
    return int32_t(std::clamp(q, -double(detail::kMaxCoefficient), double(detail::kMaxCoefficient)));
}

// base_component of a base triangle with an empty cover set.
constexpr uint32_t kUncovered = UINT32_MAX;

// The sampled distance of a level's surface to the initial mesh (see RegularMeshReport::level_rms):
// the area-weighted RMS distance of the centroids of evenly spread faces, each searched in its base
// triangle's component. Per-face values are summed in face order, so the figure does not depend on
// the thread count.
double sampledRms(const std::vector<glm::vec3>& positions, const uint32_t* faces, size_t face_count,
                  int owner_shift, const std::vector<uint32_t>& base_component, const TriangleBvh& bvh)
{
    // An odd stride: the children of face f are 4f..4f+3, and an even one would never land on a
    // centre child (nor on child 1).
    constexpr size_t kSamples = 16384;
    size_t stride = std::max<size_t>(1, (face_count + kSamples - 1) / kSamples);
    stride += stride > 1 && stride % 2 == 0;
    const size_t samples = (face_count + stride - 1) / stride;
    std::vector<double> weighted(samples), area(samples);
    runParts(threadCount(0, samples, 1024),
             [&](size_t part, size_t parts)
             {
                 for (size_t i = part; i < samples; i += parts)
                 {
                     const size_t f = i * stride;
                     const glm::vec3 a = positions[faces[f * 3]], b = positions[faces[f * 3 + 1]],
                                     c = positions[faces[f * 3 + 2]];
                     const glm::vec3 centroid = (a + b + c) / 3.0f;
                     const uint32_t group = base_component[f >> owner_shift];
                     if (group == kUncovered)
                         continue; // no input triangle of its own to be measured against
                     const TriangleBvh::Closest near =
                         bvh.closestPoint(centroid, INFINITY, nullptr, nullptr, group);
                     const double d =
                         near.triangle == UINT32_MAX ? 0.0 : double(glm::length(near.point - centroid));
                     area[i] = 0.5 * double(glm::length(glm::cross(b - a, c - a)));
                     weighted[i] = area[i] * d * d;
                 }
             });
    double sum = 0.0, total = 0.0;
    for (size_t i = 0; i < samples; ++i)
        sum += weighted[i], total += area[i];
    return total > 0.0 ? std::sqrt(sum / total) : 0.0;
}

} // namespace

RegularMesh buildRegularMesh(const Mesh& initial, const BaseMesh& base, const RegularMeshOptions& options,
                             RegularMeshReport* report_out)
{
    const auto start = std::chrono::steady_clock::now();
    if (base.mesh.triangleCount() == 0)
        throw Error("the base mesh has no triangles");
    if (base.covers.triangleCount() != base.mesh.triangleCount())
        throw Error("the base mesh's cover sets do not match its triangles");

    RegularMesh regular;
    regular.positions = base.mesh.positions;
    regular.base_indices = base.mesh.indices;
    const bool butterfly = options.prediction == Prediction::Butterfly;
    const bool curves = butterfly && options.curves;
    // The base's positions and the finest levels are on coefficient_step; coarser levels on theirs.
    float largest_step = options.coefficient_step;

    // Each level multiplies the triangles by 4; the finest level stays under max_triangles.
    int levels = std::min(options.levels, int(format::kMaxLevels));
    if (levels <= 0)
    {
        levels = 0;
        // Against the input's triangles that the decimation kept (not its degenerate ones, nor
        // repeats: 10,000 copies of one triangle are one triangle).
        for (size_t t = base.mesh.triangleCount();
             t < base.covers.order.size() && levels < int(format::kMaxLevels); t *= 4)
            ++levels;
    }
    auto trianglesAt = [&](int level)
    {
        double t = double(base.mesh.triangleCount());
        for (int j = 0; j < level; ++j)
            t *= 4.0;
        return t;
    };
    while (levels > 0 && trianglesAt(levels) > double(options.max_triangles))
        --levels;

    std::vector<glm::vec3> initial_normals(initial.triangleCount());
    for (size_t t = 0; t < initial.triangleCount(); ++t)
    {
        const glm::vec3 a = initial.positions[initial.indices[t * 3]],
                        b = initial.positions[initial.indices[t * 3 + 1]],
                        c = initial.positions[initial.indices[t * 3 + 2]];
        glm::vec3 n = glm::cross(b - a, c - a);
        float len = glm::length(n);
        initial_normals[t] = len > 0.0f ? n / len : glm::vec3(0.0f);
    }
    // Over the kept triangles only: a stack of repeated triangles would make every search visit
    // all of them (300,000 copies of one triangle took the cook past two minutes). And a tree per
    // connected component, searched by the base triangles of that component only (their covers
    // lie in it): sheets that overlap, like 400 copies of one grid, would make each search visit
    // every copy (the cook took 72 s on 720,000 triangles, against 5.7 s on 100 copies).
    const std::vector<uint32_t> component = triangleComponents(initial);
    const TriangleBvh bvh(initial, base.covers.order, component);
    // Per base triangle, the component of its cover set (searches of a triangle without one go to
    // component 0, and the level check leaves it out).
    std::vector<uint32_t> base_component(base.mesh.triangleCount(), kUncovered), sampled_component;
    for (size_t t = 0; t < base_component.size(); ++t)
        if (base.covers.range_offsets[t] < base.covers.range_offsets[t + 1])
            base_component[t] =
                component[base.covers.order[base.covers.ranges[base.covers.range_offsets[t]].begin]];
    sampled_component = base_component;
    for (uint32_t& c : base_component)
        c = c == kUncovered ? 0 : c;
    // The input's creases as degenerate triangles (a, b, b): a closest-point query on them is a
    // query on the crease segments. Grouped by component as well.
    Mesh crease_segments;
    crease_segments.positions = initial.positions;
    std::vector<uint32_t> vertex_component(initial.positions.size(), 0), crease_component;
    for (size_t t = 0; t < component.size(); ++t)
        for (int k = 0; k < 3; ++k)
            vertex_component[initial.indices[t * 3 + size_t(k)]] = component[t];
    for (size_t i = 0; i + 1 < base.input_feature_edges.size(); i += 2)
    {
        crease_segments.indices.insert(
            crease_segments.indices.end(),
            {base.input_feature_edges[i], base.input_feature_edges[i + 1], base.input_feature_edges[i + 1]});
        crease_component.push_back(vertex_component[base.input_feature_edges[i]]);
    }
    std::vector<uint32_t> all_segments(crease_component.size());
    for (size_t i = 0; i < all_segments.size(); ++i)
        all_segments[i] = uint32_t(i);
    const TriangleBvh crease_bvh(crease_segments, std::move(all_segments), crease_component);
    const float scale = float(computeBounds(initial).diagonal());

    // The connectivity is the runtime's (subdivision.h): the same edge order, the same crease flags.
    // One entry per level built (the loop adds each; capacity for all, so `coarse` stays valid).
    regular.topology.reserve(size_t(levels) + 1);
    regular.topology.emplace_back();
    detail::Level& base_level = regular.topology[0];
    base_level.faces.assign(base.mesh.indices.begin(), base.mesh.indices.end());
    if (!detail::buildBaseLevel(base_level, uint32_t(base.mesh.positions.size())))
        throw Error("the base mesh has a degenerate triangle");
    {
        std::unordered_set<uint64_t> creases;
        for (size_t i = 0; i + 1 < base.feature_edges.size(); i += 2)
            creases.insert(edgeKey(base.feature_edges[i], base.feature_edges[i + 1]));
        for (detail::Edge& e : base_level.edges)
            e.crease = creases.count(edgeKey(e.a, e.b)) ? 1 : 0;
    }

    RegularMeshReport report;
    const double diagonal = double(scale) > 0.0 ? double(scale) : 1.0;
    report.level_rms.push_back(sampledRms(regular.positions, regular.base_indices.data(),
                                          base.mesh.triangleCount(), 0, sampled_component, bvh) /
                               diagonal);
    for (int level = 0; level < levels; ++level)
    {
        const detail::Level& coarse = regular.topology[size_t(level)];
        const uint8_t step_code = coarseStepCode(options.coarse_step_growth, levels, level + 1);
        const float step =
            options.coefficient_step > 0.0f ? format::levelStep(options.coefficient_step, step_code) : 0.0f;
        largest_step = std::max(largest_step, step);
        detail::Vector<uint32_t> curve_neighbours;
        if (curves)
            detail::findCurveNeighbours(coarse, curve_neighbours);
        const uint32_t* curve_table = curves ? curve_neighbours.data() : nullptr;
        RegularLevel next;
        next.step_code = step > 0.0f ? step_code : 0;
        next.step = step;
        const size_t count = coarse.edges.size();
        next.edges.resize(count);
        next.normals.resize(count);
        next.coefficients.resize(count);
        std::vector<glm::vec3> moved(count);
        const detail::Vec3* p = reinterpret_cast<const detail::Vec3*>(regular.positions.data());
        const int owner_shift = 2 * level; // face f of this level lies in base triangle f >> owner_shift

        // Predict and displace every new vertex (independent of each other: both cores).
        auto work = [&](size_t part, size_t parts)
        {
            for (size_t i = part; i < count; i += parts)
            {
                const detail::Edge& edge = coarse.edges[i];
                next.edges[i] = {std::min(edge.a, edge.b), std::max(edge.a, edge.b)};
                const glm::vec3 pa = regular.positions[edge.a], pb = regular.positions[edge.b];
                const detail::Vec3 pr = detail::predictVertex(coarse, p, uint32_t(i), butterfly, curve_table);
                const detail::Vec3 nr = detail::edgeNormal(coarse, p, uint32_t(i));
                const glm::vec3 prediction(pr.x, pr.y, pr.z), n(nr.x, nr.y, nr.z);
                next.normals[i] = n;
                const uint32_t owner_a = edge.face[0] >> owner_shift;
                const uint32_t owner_b =
                    edge.face[1] == detail::kNone ? owner_a : edge.face[1] >> owner_shift;
                CoverFilter filter{&base.covers, &initial_normals, owner_a, owner_b, n};
                const uint32_t group = base_component[owner_a]; // owner_b's too: they share an edge
                // Plausible hits lie within the edge's length, and within twice the base triangles'
                // error bound (the input is that close to the base surface) plus what quantization
                // moved the vertices (up to half a step per axis, on the base and on every level;
                // the coarsest levels' steps are the largest).
                const float bound = std::max(base.triangle_error[owner_a], base.triangle_error[owner_b]);
                const float limit = std::min(options.max_hit_distance * glm::length(pb - pa),
                                             2.0f * bound + 2.0f * largest_step + 1e-6f * scale);
                Coefficient c;
                glm::vec3 target;
                bool found = false;
                if (edge.crease)
                {
                    // A vertex on a crease edge stays on the input's crease: the closest point of
                    // the crease segments, as a vector coefficient. The curve's rule may place the
                    // prediction off the edge (past a sharp turn of the crease): as far again.
                    const float reach = limit + glm::length(prediction - (pa + pb) * 0.5f);
                    TriangleBvh::Closest snap =
                        crease_bvh.closestPoint(prediction, reach * reach, nullptr, nullptr, group);
                    if (snap.triangle != UINT32_MAX)
                    {
                        c.kind = CoefficientKind::Vector;
                        target = snap.point;
                        found = true;
                    }
                }
                if (!found && n != glm::vec3(0.0f))
                {
                    TriangleBvh::RayHit ahead =
                        bvh.raycast(prediction, n, 0.0f, limit, CoverFilter::accept, &filter, group);
                    TriangleBvh::RayHit behind = bvh.raycast(prediction, -n, 0.0f, std::min(limit, ahead.t),
                                                             CoverFilter::accept, &filter, group);
                    if (behind.triangle != UINT32_MAX && behind.t < ahead.t)
                        c.scalar = -behind.t, found = true;
                    else if (ahead.triangle != UINT32_MAX)
                        c.scalar = ahead.t, found = true;
                    target = prediction + n * c.scalar;
                    // A hit much farther than the nearest covered surface that faces the same way
                    // is another part of the surface: on fandisk a base edge over a notch in the
                    // top face sent its vertex 0.116 down a wall below, with the face's edge about
                    // 0.02 away, and the triangles to it cut 0.05 through space.
                    const float t = std::fabs(c.scalar);
                    if (found && options.max_hit_over_closest > 0.0f && t > 2.0f * step)
                    {
                        const float within = t / options.max_hit_over_closest;
                        TriangleBvh::Closest near = bvh.closestPoint(prediction, within * within,
                                                                     CoverFilter::accept, &filter, group);
                        if (near.triangle != UINT32_MAX &&
                            t > options.max_hit_over_closest * glm::length(near.point - prediction) +
                                    2.0f * step)
                        {
                            c.kind = CoefficientKind::Vector;
                            c.scalar = 0.0f;
                            target = near.point;
                        }
                    }
                }
                if (!found)
                {
                    filter.facing = glm::vec3(0.0f);
                    TriangleBvh::Closest closest =
                        bvh.closestPoint(prediction, INFINITY, CoverFilter::accept, &filter, group);
                    c.kind = CoefficientKind::Vector;
                    target = closest.triangle == UINT32_MAX ? prediction : closest.point;
                }

                // Closed loop: the vertex goes where the runtime will put it, quantization included,
                // and the finer levels are predicted from there.
                if (c.kind == CoefficientKind::Vector)
                {
                    c.vector = target - prediction;
                    if (step > 0.0f)
                    {
                        for (int k = 0; k < 3; ++k)
                            c.quantized[size_t(k)] = quantizeCoefficient(c.vector[k], step);
                        const detail::Vec3 r = detail::applyVector(pr, c.quantized.data(), step);
                        moved[i] = {r.x, r.y, r.z};
                        c.vector = moved[i] - prediction;
                    }
                    else
                        moved[i] = target;
                }
                else if (step > 0.0f)
                {
                    c.quantized[0] = quantizeCoefficient(c.scalar, step);
                    const detail::Vec3 r = detail::applyScalar(pr, nr, c.quantized[0], step);
                    moved[i] = {r.x, r.y, r.z};
                    c.scalar = float(c.quantized[0]) * step;
                }
                else
                    moved[i] = prediction + n * c.scalar;
                next.coefficients[i] = c;
            }
        };
        runParts(threadCount(0, count, 1024), work);
        double energy = 0.0;
        for (size_t i = 0; i < count; ++i)
        {
            const Coefficient& c = next.coefficients[i];
            next.scalar_count += c.kind == CoefficientKind::Normal;
            energy += c.kind == CoefficientKind::Normal ? double(c.scalar) * c.scalar
                                                        : double(glm::dot(c.vector, c.vector));
        }
        regular.positions.insert(regular.positions.end(), moved.begin(), moved.end());

        detail::Level& fine = regular.topology.emplace_back();
        detail::subdivideLevel(coarse, fine, level + 1 < levels);
        next.indices.assign(fine.faces.begin(), fine.faces.end());
        next.face_owner.resize(fine.triangleCount());
        for (size_t f = 0; f < next.face_owner.size(); ++f)
            next.face_owner[f] = uint32_t(f >> (2 * (level + 1)));
        const double rms = sampledRms(regular.positions, fine.faces.data(), fine.triangleCount(),
                                      2 * (level + 1), sampled_component, bvh) /
                           diagonal;
        if (options.levels <= 0 && level > 0 && levelMovesAway(rms, report.level_rms.back()))
        {
            // A level farther from the input than the one before: the finer ones would be predicted
            // from it. Automatic levels stop before it; the level before becomes the finest. Level 1
            // always stays: an asset has at least one level (and the base level keeps its edges,
            // which the base coder reads).
            regular.positions.resize(regular.positions.size() - count);
            regular.topology.pop_back();
            detail::Level& finest = regular.topology.back(); // as subdivideLevel leaves a finest level
            detail::Vector<detail::Edge>().swap(finest.edges);
            detail::Vector<uint32_t>().swap(finest.face_edges);
            report.dropped_level = size_t(level) + 1;
            report.dropped_rms = rms;
            break;
        }
        report.level_rms.push_back(rms);
        report.coefficient_energy += energy;
        report.scalar_coefficients += next.scalar_count;
        report.vector_coefficients += count - next.scalar_count;
        regular.levels.push_back(std::move(next));
    }

    report.levels = regular.levels.size();
    report.vertices = regular.positions.size();
    report.triangles = regular.topology.back().triangleCount();
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (report_out)
        *report_out = report;
    return regular;
}

} // namespace wavelod

namespace wavelod
{

std::vector<std::vector<glm::vec3>> liftedLevels(const RegularMesh& regular)
{
    const size_t levels = regular.levels.size();
    std::vector<std::vector<glm::vec3>> out(levels + 1);
    out[levels] = regular.positions;

    for (size_t j = levels; j-- > 0;)
    {
        const RegularLevel& fine = regular.levels[j]; // level j+1: its triangles and new vertices
        const std::vector<glm::vec3>& x = out[j + 1];
        const uint32_t coarse_count = uint32_t(regular.vertexCount(j));
        const size_t news = fine.edges.size();

        // Details with the midpoint prediction (the polyhedral subdivision the hats refine by).
        std::vector<glm::vec3> detail(news);
        for (size_t m = 0; m < news; ++m)
            detail[m] = x[coarse_count + m] - (x[fine.edges[m][0]] + x[fine.edges[m][1]]) * 0.5f;

        // phi^j_k in level-(j+1) hats: 1 at k, 1/2 at each new vertex on an edge of k. On one fine
        // triangle of area A, <sum c_p phi_p, sum e_q phi_q> = A/12 (S_c S_e + sum_p c_p e_p).
        auto weight = [&](uint32_t k, uint32_t p) -> float
        {
            if (p == k)
                return 1.0f;
            if (p < coarse_count)
                return 0.0f;
            const auto& e = fine.edges[p - coarse_count];
            return e[0] == k || e[1] == k ? 0.5f : 0.0f;
        };
        std::unordered_map<uint64_t, double> gram;                // <phi^j_k, phi^j_i>, keyed (k, i), k <= i
        std::vector<std::array<double, 2>> rhs(news, {0.0, 0.0}); // <phi^j_parent, phi^{j+1}_m>
        auto key = [](uint32_t a, uint32_t b)
        {
            return (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
        };
        for (size_t f = 0; f < fine.indices.size() / 3; ++f)
        {
            const uint32_t* v = &fine.indices[f * 3];
            const double area =
                0.5 * glm::length(glm::cross(glm::dvec3(x[v[1]] - x[v[0]]), glm::dvec3(x[v[2]] - x[v[0]])));
            // The coarse vertices whose hats reach this triangle.
            uint32_t reach[9];
            int count = 0;
            auto add = [&](uint32_t k)
            {
                for (int i = 0; i < count; ++i)
                    if (reach[i] == k)
                        return;
                reach[count++] = k;
            };
            for (int c = 0; c < 3; ++c)
            {
                if (v[c] < coarse_count)
                    add(v[c]);
                else
                {
                    add(fine.edges[v[c] - coarse_count][0]);
                    add(fine.edges[v[c] - coarse_count][1]);
                }
            }
            auto sum = [&](uint32_t k)
            {
                return weight(k, v[0]) + weight(k, v[1]) + weight(k, v[2]);
            };
            for (int a = 0; a < count; ++a)
                for (int b = a; b < count; ++b)
                {
                    double dot = 0.0;
                    for (int c = 0; c < 3; ++c)
                        dot += double(weight(reach[a], v[c])) * weight(reach[b], v[c]);
                    gram[key(reach[a], reach[b])] +=
                        area / 12.0 * (double(sum(reach[a])) * sum(reach[b]) + dot);
                }
            for (int c = 0; c < 3; ++c)
            {
                if (v[c] < coarse_count)
                    continue;
                const size_t m = v[c] - coarse_count;
                for (int side = 0; side < 2; ++side)
                {
                    const uint32_t k = fine.edges[m][size_t(side)];
                    rhs[m][size_t(side)] += area / 12.0 * (double(sum(k)) + weight(k, v[c]));
                }
            }
        }

        // alpha from the 2 x 2 system of each new vertex's parents, then the update.
        std::vector<glm::vec3> coarse(x.begin(), x.begin() + coarse_count);
        for (size_t m = 0; m < news; ++m)
        {
            const uint32_t a = fine.edges[m][0], b = fine.edges[m][1];
            const double gaa = gram[key(a, a)], gbb = gram[key(b, b)], gab = gram[key(a, b)];
            const double det = gaa * gbb - gab * gab;
            if (!(std::fabs(det) > 1e-30))
                continue;
            const double alpha_a = (rhs[m][0] * gbb - rhs[m][1] * gab) / det;
            const double alpha_b = (rhs[m][1] * gaa - rhs[m][0] * gab) / det;
            coarse[a] += detail[m] * float(alpha_a);
            coarse[b] += detail[m] * float(alpha_b);
        }
        out[j] = std::move(coarse);
    }
    return out;
}

} // namespace wavelod
