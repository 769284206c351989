// Inputs the benchmarks share.
#pragma once

#include "io/mesh_io.h"
#include "mesh.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <unordered_map>

namespace wavelod::bench
{

// 1->4 midpoint subdivision with each new vertex pushed along the face normal by a small
// deterministic offset, so that the fine mesh is a different surface (non-zero distances) of the
// same shape.
inline Mesh subdivide(const Mesh& m, float bump)
{
    Mesh out;
    out.positions = m.positions;
    std::unordered_map<uint64_t, uint32_t> midpoints;
    auto midpoint = [&](uint32_t a, uint32_t b, const glm::vec3& normal)
    {
        uint64_t key = (uint64_t(std::min(a, b)) << 32) | std::max(a, b);
        auto it = midpoints.find(key);
        if (it != midpoints.end())
            return it->second;
        uint32_t hash = (a * 2654435761u) ^ (b * 40503u);
        float offset = bump * (float(hash % 1000) / 500.0f - 1.0f);
        uint32_t index = uint32_t(out.positions.size());
        out.positions.push_back((m.positions[a] + m.positions[b]) * 0.5f + normal * offset);
        midpoints.emplace(key, index);
        return index;
    };
    for (size_t t = 0; t < m.triangleCount(); ++t)
    {
        uint32_t a = m.indices[t * 3], b = m.indices[t * 3 + 1], c = m.indices[t * 3 + 2];
        glm::vec3 n = glm::cross(m.positions[b] - m.positions[a], m.positions[c] - m.positions[a]);
        float len = glm::length(n);
        n = len > 0.0f ? n / len : glm::vec3(0.0f);
        uint32_t ab = midpoint(a, b, n), bc = midpoint(b, c, n), ca = midpoint(c, a, n);
        out.indices.insert(out.indices.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
    }
    return out;
}

// The Stanford bunny subdivided twice: 1,114,656 triangles.
inline Mesh subdividedBunny(float bump_fraction = 1e-4f, float second_bump_fraction = 1e-4f)
{
    Mesh bunny = readMesh(WAVELOD_BUNNY_PATH);
    float diagonal = float(computeBounds(bunny).diagonal());
    return subdivide(subdivide(bunny, diagonal * bump_fraction), diagonal * second_bump_fraction);
}

} // namespace wavelod::bench
