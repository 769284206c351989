// Topology and geometry statistics of an indexed triangle mesh: what `wavelod info` prints and
// what the decimation tests compare before and after.
#pragma once

#include "mesh.h"

#include <cstdint>
#include <optional>
#include <vector>

namespace wavelod
{

struct MeshReport
{
    size_t vertices = 0;              // all stored vertices
    size_t unreferenced_vertices = 0; // vertices no triangle uses
    size_t triangles = 0;
    size_t degenerate_triangles =
        0;                     // repeated corner index, or zero area (below 1e-12 of the diagonal squared)
    size_t edges = 0;          // distinct undirected edges of the non-repeated-index triangles
    size_t boundary_edges = 0; // edges with one triangle
    size_t non_manifold_edges = 0;    // edges with three or more triangles
    size_t non_manifold_vertices = 0; // vertices whose triangles form more than one fan
    size_t misoriented_edges = 0;     // two-triangle edges both triangles traverse the same way
    size_t components = 0;            // connected components of triangles (sharing a vertex)
    size_t boundary_loops = 0;        // connected components of boundary edges
    int64_t euler_characteristic = 0; // V - E + F over referenced vertices
    std::optional<int64_t> genus;     // sum over components of g in V-E+F = 2-2g-b; only for manifold meshes
    Bounds bounds;
    double area = 0.0;

    bool isManifold() const { return non_manifold_edges == 0 && non_manifold_vertices == 0; }
    bool isClosed() const { return boundary_edges == 0; }
    bool isConsistentlyOriented() const { return misoriented_edges == 0; }
};

MeshReport analyzeMesh(const Mesh& mesh);

// Per triangle, its connected component (triangles sharing a vertex are connected), numbered 0, 1,
// ... in the order of each component's first triangle. Indices must be in range.
std::vector<uint32_t> triangleComponents(const Mesh& mesh);
// The same over some of the triangles of `indices` (three per triangle) on vertex_count vertices:
// into component (per triangle index), for the listed triangles only.
void triangleComponents(size_t vertex_count, const uint32_t* indices, const std::vector<uint32_t>& triangles,
                        std::vector<uint32_t>& component);

} // namespace wavelod
