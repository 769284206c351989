#include "mesh_report.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <numeric>

namespace wavelod
{

namespace
{

class DisjointSets
{
public:
    explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), uint32_t(0)); }

    uint32_t find(uint32_t x)
    {
        while (parent_[x] != x)
        {
            parent_[x] = parent_[parent_[x]];
            x = parent_[x];
        }
        return x;
    }

    void unite(uint32_t a, uint32_t b)
    {
        a = find(a);
        b = find(b);
        if (a != b)
            parent_[std::max(a, b)] = std::min(a, b);
    }

private:
    std::vector<uint32_t> parent_;
};

struct HalfEdgeKey
{
    uint32_t lo, hi; // endpoints, lo < hi
    uint32_t corner; // triangle * 3 + k: the half-edge from corner k to corner k+1
    bool forward;    // lo -> hi in the triangle's winding
};

} // namespace

MeshReport analyzeMesh(const Mesh& mesh)
{
    MeshReport r;
    r.vertices = mesh.positions.size();
    r.triangles = mesh.triangleCount();
    r.bounds = computeBounds(mesh);
    r.area = surfaceArea(mesh);

    const double diagonal = r.bounds.diagonal();
    const double min_double_area = 2e-12 * diagonal * diagonal;

    std::vector<bool> referenced(r.vertices, false);
    std::vector<bool> proper(r.triangles, false); // three distinct corners
    std::vector<HalfEdgeKey> halfedges;
    halfedges.reserve(r.triangles * 3);
    for (size_t t = 0; t < r.triangles; ++t)
    {
        const uint32_t* v = &mesh.indices[t * 3];
        for (int k = 0; k < 3; ++k)
            referenced[v[k]] = true;
        if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0])
        {
            ++r.degenerate_triangles;
            continue;
        }
        proper[t] = true;
        glm::dvec3 a = mesh.positions[v[0]], b = mesh.positions[v[1]], c = mesh.positions[v[2]];
        if (glm::length(glm::cross(b - a, c - a)) <= min_double_area)
            ++r.degenerate_triangles;
        for (int k = 0; k < 3; ++k)
        {
            uint32_t from = v[k], to = v[(k + 1) % 3];
            halfedges.push_back({std::min(from, to), std::max(from, to), uint32_t(t * 3 + k), from < to});
        }
    }
    r.unreferenced_vertices = size_t(std::count(referenced.begin(), referenced.end(), false));

    std::sort(halfedges.begin(), halfedges.end(),
              [](const HalfEdgeKey& a, const HalfEdgeKey& b) {
                  return a.lo != b.lo ? a.lo < b.lo : a.hi != b.hi ? a.hi < b.hi : a.corner < b.corner;
              });

    // Corners around a vertex are joined across every two-triangle edge; each vertex then has one
    // set of corners per fan, and a manifold vertex has exactly one.
    DisjointSets corner_sets(r.triangles * 3);
    DisjointSets boundary_sets(r.vertices);
    std::vector<bool> on_boundary(r.vertices, false);
    auto cornerOf = [&](uint32_t halfedge_corner, uint32_t vertex)
    {
        uint32_t t = halfedge_corner / 3;
        for (uint32_t k = 0; k < 3; ++k)
            if (mesh.indices[t * 3 + k] == vertex)
                return t * 3 + k;
        return halfedge_corner;
    };

    for (size_t i = 0; i < halfedges.size();)
    {
        size_t j = i;
        while (j < halfedges.size() && halfedges[j].lo == halfedges[i].lo &&
               halfedges[j].hi == halfedges[i].hi)
            ++j;
        const size_t count = j - i;
        ++r.edges;
        if (count == 1)
        {
            ++r.boundary_edges;
            boundary_sets.unite(halfedges[i].lo, halfedges[i].hi);
            on_boundary[halfedges[i].lo] = on_boundary[halfedges[i].hi] = true;
        }
        else if (count == 2)
        {
            const HalfEdgeKey& a = halfedges[i];
            const HalfEdgeKey& b = halfedges[i + 1];
            if (a.forward == b.forward)
                ++r.misoriented_edges;
            for (uint32_t vertex : {a.lo, a.hi})
                corner_sets.unite(cornerOf(a.corner, vertex), cornerOf(b.corner, vertex));
        }
        else
            ++r.non_manifold_edges;
        i = j;
    }

    // Fans per vertex: count distinct corner-set roots among each vertex's corners.
    std::vector<uint32_t> first_root(r.vertices, UINT32_MAX);
    std::vector<bool> non_manifold(r.vertices, false);
    for (size_t t = 0; t < r.triangles; ++t)
    {
        if (!proper[t])
            continue;
        for (uint32_t k = 0; k < 3; ++k)
        {
            uint32_t corner = uint32_t(t * 3 + k);
            uint32_t vertex = mesh.indices[corner];
            uint32_t root = corner_sets.find(corner);
            if (first_root[vertex] == UINT32_MAX)
                first_root[vertex] = root;
            else if (first_root[vertex] != root)
                non_manifold[vertex] = true;
        }
    }
    r.non_manifold_vertices = size_t(std::count(non_manifold.begin(), non_manifold.end(), true));

    DisjointSets vertex_sets(r.vertices);
    for (size_t t = 0; t < r.triangles; ++t)
    {
        vertex_sets.unite(mesh.indices[t * 3], mesh.indices[t * 3 + 1]);
        vertex_sets.unite(mesh.indices[t * 3], mesh.indices[t * 3 + 2]);
    }
    size_t referenced_count = 0;
    for (uint32_t v = 0; v < r.vertices; ++v)
    {
        if (!referenced[v])
            continue;
        ++referenced_count;
        if (vertex_sets.find(v) == v)
            ++r.components;
        if (on_boundary[v] && boundary_sets.find(v) == v)
            ++r.boundary_loops;
    }

    const size_t proper_triangles = size_t(std::count(proper.begin(), proper.end(), true));
    r.euler_characteristic = int64_t(referenced_count) - int64_t(r.edges) + int64_t(proper_triangles);
    if (r.isManifold() && proper_triangles == r.triangles)
    {
        int64_t twice_genus = 2 * int64_t(r.components) - int64_t(r.boundary_loops) - r.euler_characteristic;
        if (twice_genus >= 0 && twice_genus % 2 == 0)
            r.genus = twice_genus / 2;
    }
    return r;
}

namespace
{

// Numbers the components of triangles first .. last (each an index t of indices[3t..3t+2]) in the
// order of each component's first triangle; out(t, number).
template <typename Triangles, typename Out>
void numberComponents(size_t vertex_count, const uint32_t* indices, const Triangles& triangles,
                      const Out& out)
{
    DisjointSets sets(vertex_count);
    for (const uint32_t t : triangles)
    {
        sets.unite(indices[size_t(t) * 3], indices[size_t(t) * 3 + 1]);
        sets.unite(indices[size_t(t) * 3], indices[size_t(t) * 3 + 2]);
    }
    std::vector<uint32_t> number(vertex_count, UINT32_MAX);
    uint32_t count = 0;
    for (const uint32_t t : triangles)
    {
        uint32_t& n = number[sets.find(indices[size_t(t) * 3])];
        if (n == UINT32_MAX)
            n = count++;
        out(t, n);
    }
}

// 0, 1, ..., n - 1 without storing them.
struct Iota
{
    uint32_t n;
    struct Iterator
    {
        uint32_t i;
        uint32_t operator*() const { return i; }
        Iterator& operator++()
        {
            ++i;
            return *this;
        }
        bool operator!=(const Iterator& o) const { return i != o.i; }
    };
    Iterator begin() const { return {0}; }
    Iterator end() const { return {n}; }
};

} // namespace

std::vector<uint32_t> triangleComponents(const Mesh& mesh)
{
    std::vector<uint32_t> component(mesh.triangleCount());
    numberComponents(mesh.positions.size(), mesh.indices.data(), Iota{uint32_t(component.size())},
                     [&](uint32_t t, uint32_t n) { component[t] = n; });
    return component;
}

void triangleComponents(size_t vertex_count, const uint32_t* indices, const std::vector<uint32_t>& triangles,
                        std::vector<uint32_t>& component)
{
    numberComponents(vertex_count, indices, triangles, [&](uint32_t t, uint32_t n) { component[t] = n; });
}

} // namespace wavelod
