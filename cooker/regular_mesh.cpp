#include "regular_mesh.h"

#include "bvh.h"
#include "error.h"
#include "parallel.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

namespace wavelod
{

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

    // Each level multiplies the triangles by 4; the finest level stays under max_triangles.
    constexpr int kMaxLevels = 16;
    int levels = std::min(options.levels, kMaxLevels);
    if (levels <= 0)
    {
        levels = 0;
        for (size_t t = base.mesh.triangleCount(); t < initial.triangleCount() && levels < kMaxLevels; t *= 4)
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
    const TriangleBvh bvh(initial);
    // The input's creases as degenerate triangles (a, b, b): a closest-point query on them is a
    // query on the crease segments.
    Mesh crease_segments;
    crease_segments.positions = initial.positions;
    for (size_t i = 0; i + 1 < base.input_feature_edges.size(); i += 2)
        crease_segments.indices.insert(
            crease_segments.indices.end(),
            {base.input_feature_edges[i], base.input_feature_edges[i + 1], base.input_feature_edges[i + 1]});
    const TriangleBvh crease_bvh(crease_segments);
    std::unordered_map<uint64_t, uint8_t> creases; // edges of the current level that lie on a crease
    for (size_t i = 0; i + 1 < base.feature_edges.size(); i += 2)
        creases.emplace(edgeKey(base.feature_edges[i], base.feature_edges[i + 1]), 1);
    const float scale = float(computeBounds(initial).diagonal());

    RegularMeshReport report;
    std::vector<uint32_t> indices = base.mesh.indices;
    std::vector<uint32_t> owner(base.mesh.triangleCount());
    for (uint32_t t = 0; t < owner.size(); ++t)
        owner[t] = t;

    for (int level = 0; level < levels; ++level)
    {
        RegularLevel next;
        const size_t faces = indices.size() / 3;

        // One new vertex per edge; each edge remembers the (up to two) faces it borders.
        std::unordered_map<uint64_t, uint32_t> edge_vertex;
        edge_vertex.reserve(faces * 2);
        struct EdgeInfo
        {
            glm::vec3 normal_sum{0.0f};
            uint32_t owner_a = UINT32_MAX, owner_b = UINT32_MAX;
            uint32_t face_a = UINT32_MAX, face_b = UINT32_MAX; // the (up to two) faces on the edge
            int faces = 0;
        };
        std::vector<EdgeInfo> info;
        const uint32_t first_new = uint32_t(regular.positions.size());
        auto vertexOn = [&](uint32_t a, uint32_t b)
        {
            auto [it, inserted] = edge_vertex.emplace(edgeKey(a, b), uint32_t(first_new + next.edges.size()));
            if (inserted)
            {
                next.edges.push_back({std::min(a, b), std::max(a, b)});
                info.emplace_back();
            }
            return it->second;
        };
        std::vector<uint32_t> mids(faces * 3);
        for (size_t f = 0; f < faces; ++f)
        {
            const uint32_t* v = &indices[f * 3];
            const glm::vec3 n = glm::cross(regular.positions[v[1]] - regular.positions[v[0]],
                                           regular.positions[v[2]] - regular.positions[v[0]]);
            const float len = glm::length(n);
            for (int k = 0; k < 3; ++k)
            {
                uint32_t m = vertexOn(v[k], v[(k + 1) % 3]);
                mids[f * 3 + size_t(k)] = m;
                EdgeInfo& e = info[m - first_new];
                if (len > 0.0f)
                    e.normal_sum += n / len;
                (e.owner_a == UINT32_MAX ? e.owner_a : e.owner_b) = owner[f];
                (e.face_a == UINT32_MAX ? e.face_a : e.face_b) = uint32_t(f);
                ++e.faces;
            }
        }

        // Edges on a crease: their new vertices stay on it, and so do the halves.
        const size_t count = next.edges.size();
        std::vector<uint8_t> on_crease(count, 0);
        std::unordered_map<uint64_t, uint8_t> next_creases;
        for (size_t i = 0; i < count; ++i)
            if (creases.count(edgeKey(next.edges[i][0], next.edges[i][1])))
            {
                on_crease[i] = 1;
                const uint32_t mid = first_new + uint32_t(i);
                next_creases.emplace(edgeKey(next.edges[i][0], mid), 1);
                next_creases.emplace(edgeKey(mid, next.edges[i][1]), 1);
            }

        // The vertex of face f opposite its edge (a, b), and the face across f's edge (x, y).
        auto opposite = [&](uint32_t f, uint32_t a, uint32_t b)
        {
            const uint32_t* v = &indices[size_t(f) * 3];
            return v[0] != a && v[0] != b ? v[0] : v[1] != a && v[1] != b ? v[1] : v[2];
        };
        auto across = [&](uint32_t f, uint32_t x, uint32_t y, uint32_t& vertex)
        {
            const EdgeInfo& e = info[edge_vertex.at(edgeKey(x, y)) - first_new];
            if (e.faces != 2)
                return false;
            vertex = opposite(e.face_a == f ? e.face_b : e.face_a, x, y);
            return true;
        };
        auto predict = [&](uint32_t i, const glm::vec3& pa, const glm::vec3& pb)
        {
            const glm::vec3 midpoint = (pa + pb) * 0.5f;
            const EdgeInfo& e = info[i];
            if (options.prediction == Prediction::Midpoint || e.faces != 2 || on_crease[i])
                return midpoint;
            const uint32_t a = next.edges[i][0], b = next.edges[i][1];
            const uint32_t c = opposite(e.face_a, a, b), d = opposite(e.face_b, a, b);
            // The stencil must not reach across a crease: it would pull the vertex off the flat side.
            for (uint64_t key : {edgeKey(a, c), edgeKey(b, c), edgeKey(a, d), edgeKey(b, d)})
                if (creases.count(key))
                    return midpoint;
            uint32_t w[4];
            if (!across(e.face_a, a, c, w[0]) || !across(e.face_a, b, c, w[1]) ||
                !across(e.face_b, a, d, w[2]) || !across(e.face_b, b, d, w[3]))
                return midpoint;
            const auto& p = regular.positions;
            return midpoint + (p[c] + p[d]) * 0.125f - (p[w[0]] + p[w[1]] + p[w[2]] + p[w[3]]) * 0.0625f;
        };

        // Predict and displace every new vertex (independent of each other: both cores).
        next.normals.resize(count);
        next.coefficients.resize(count);
        std::vector<glm::vec3> moved(count);
        auto work = [&](size_t part, size_t parts)
        {
            for (size_t i = part; i < count; i += parts)
            {
                const glm::vec3 pa = regular.positions[next.edges[i][0]],
                                pb = regular.positions[next.edges[i][1]];
                const glm::vec3 prediction = predict(uint32_t(i), pa, pb);
                const EdgeInfo& e = info[i];
                const float sum_length = glm::length(e.normal_sum);
                const glm::vec3 n = sum_length > 0.0f ? e.normal_sum / sum_length : glm::vec3(0.0f);
                next.normals[i] = n;
                CoverFilter filter{&base.covers, &initial_normals, e.owner_a,
                                   e.owner_b == UINT32_MAX ? e.owner_a : e.owner_b, n};
                // Plausible hits lie within the edge's length, and within twice the base triangles'
                // error bound (the input is that close to the base surface).
                const float bound =
                    std::max(base.triangle_error[filter.owner_a], base.triangle_error[filter.owner_b]);
                const float limit =
                    std::min(options.max_hit_distance * glm::length(pb - pa), 2.0f * bound + 1e-6f * scale);
                Coefficient c;
                bool found = false;
                if (on_crease[i])
                {
                    // A vertex on a crease edge stays on the input's crease: the closest point of
                    // the crease segments, as a vector coefficient.
                    TriangleBvh::Closest snap = crease_bvh.closestPoint(prediction, limit * limit);
                    if (snap.triangle != UINT32_MAX)
                    {
                        c.kind = CoefficientKind::Vector;
                        c.vector = snap.point - prediction;
                        moved[i] = snap.point;
                        next.coefficients[i] = c;
                        continue;
                    }
                }
                if (n != glm::vec3(0.0f))
                {
                    TriangleBvh::RayHit ahead =
                        bvh.raycast(prediction, n, 0.0f, limit, CoverFilter::accept, &filter);
                    TriangleBvh::RayHit behind = bvh.raycast(prediction, -n, 0.0f, std::min(limit, ahead.t),
                                                             CoverFilter::accept, &filter);
                    if (behind.triangle != UINT32_MAX && behind.t < ahead.t)
                        c.scalar = -behind.t, found = true;
                    else if (ahead.triangle != UINT32_MAX)
                        c.scalar = ahead.t, found = true;
                }
                if (found)
                    moved[i] = prediction + n * c.scalar;
                else
                {
                    filter.facing = glm::vec3(0.0f);
                    TriangleBvh::Closest closest =
                        bvh.closestPoint(prediction, INFINITY, CoverFilter::accept, &filter);
                    c.kind = CoefficientKind::Vector;
                    c.vector = closest.triangle == UINT32_MAX ? glm::vec3(0.0f) : closest.point - prediction;
                    moved[i] = prediction + c.vector;
                }
                next.coefficients[i] = c;
            }
        };
        runParts(threadCount(0, count, 1024), work);
        for (size_t i = 0; i < count; ++i)
        {
            const Coefficient& c = next.coefficients[i];
            next.scalar_count += c.kind == CoefficientKind::Normal;
            report.coefficient_energy += c.kind == CoefficientKind::Normal
                                             ? double(c.scalar) * c.scalar
                                             : double(glm::dot(c.vector, c.vector));
        }
        regular.positions.insert(regular.positions.end(), moved.begin(), moved.end());

        // 1 -> 4: the corner triangles keep their corners' winding, the middle one joins the mids.
        next.indices.reserve(faces * 12);
        next.face_owner.reserve(faces * 4);
        for (size_t f = 0; f < faces; ++f)
        {
            const uint32_t a = indices[f * 3], b = indices[f * 3 + 1], c = indices[f * 3 + 2];
            const uint32_t ab = mids[f * 3], bc = mids[f * 3 + 1], ca = mids[f * 3 + 2];
            next.indices.insert(next.indices.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
            next.face_owner.insert(next.face_owner.end(), 4, owner[f]);
        }
        indices = next.indices;
        owner = next.face_owner;
        creases.swap(next_creases);
        report.scalar_coefficients += next.scalar_count;
        report.vector_coefficients += count - next.scalar_count;
        regular.levels.push_back(std::move(next));
    }

    report.levels = regular.levels.size();
    report.vertices = regular.positions.size();
    report.triangles = indices.size() / 3;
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
