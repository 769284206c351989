// The regular mesh's connectivity and the reconstruction of its vertices: what the runtime does to
// rebuild every level and what the cooker calls, unchanged, to compute the coefficients against
// the mesh as the runtime rebuilds it (docs/format.md, "Floating point and the closed loop").
//
// Level j+1 follows from level j by structure alone, with no search or hashing:
//
//            v2                     face f of level j, sides k = (v_k, v_k+1), mid m_k on side k
//           /  \                    children 4f+0 = (v0, m0, m2)   4f+1 = (m0, v1, m1)
//         m2 -- m1                           4f+2 = (m2, m1, v2)   4f+3 = (m0, m1, m2)
//        /  \  /  \                 edge e = (a, b) of level j gives the new vertex
//      v0 -- m0 -- v1                   first_vertex(j+1) + e, and the edges 2e = (a, m), 2e+1 = (m, b);
//                                   side k of child 4f+3 is the edge 2E + 3f + k (E = edges of level j).
//
// The base level's edges are the sorted, distinct vertex pairs; an edge with more than two faces
// (a non-manifold input) is split into edges of at most two faces, paired in face order, each
// flagged `shared`. Their vertices could not be selected without opening the sheets against each
// other, so the LOD selection never selects them, nor what depends on them (lod.cpp).
#pragma once

#include "allocator.h"
#include <cstddef>
#include <cstdint>

#include <cmath>

namespace wavelod::detail
{

constexpr uint32_t kNone = UINT32_MAX;

struct Vec3
{
    float x, y, z;
};

struct Edge
{
    uint32_t a, b;    // end vertices
    uint32_t face[2]; // kNone when absent (a boundary edge has one face)
    uint8_t side[2];  // which side of face[i] the edge is
    uint8_t crease;   // 1 on a feature edge: the prediction stays on the edge
    uint8_t shared;   // 1 on a base edge of a vertex pair with more than two faces (see below)
    uint8_t padding[4];
};
static_assert(sizeof(Edge) == 24, "Edge is packed for the level tables");

struct Level
{
    uint32_t first_vertex = 0;   // ids of the vertices this level adds (0 for the base)
    uint32_t vertex_count = 0;   // vertices of the whole level (all coarser ones included)
    Vector<uint32_t> faces;      // 3 vertex ids per triangle
    Vector<uint32_t> face_edges; // 3 edge ids per triangle, side k = (v_k, v_k+1)
    Vector<Edge> edges;          // empty on the finest level (nothing splits it)

    size_t triangleCount() const { return faces.size() / 3; }
};

// Builds the base level's edges (crease flags all zero: the caller sets them) from its faces.
// Returns false for a face with a repeated vertex or a vertex id outside [0, vertex_count).
bool buildBaseLevel(Level& level, uint32_t vertex_count);

// The next level's faces, face edges and (unless `last`) edges, by the rule above.
void subdivideLevel(const Level& coarse, Level& fine, bool with_edges);

// Per vertex of `level`, its two neighbours along the curves of crease and boundary edges (not
// `shared` ones) through it, for the four-point rule of predictVertex: 2 * vertex_count entries,
// both kNone unless exactly two curve edges meet at the vertex (an end or a corner of a curve
// has none). Needs the level's edges.
void findCurveNeighbours(const Level& level, Vector<uint32_t>& neighbours);

// The averaging step for edge e of `level`: the butterfly stencil (8 points, 1/2, 1/8, -1/16) where
// its whole stencil exists and no crease is near, otherwise the edge's midpoint. With
// `curve_neighbours` (findCurveNeighbours, the format's kFlagCurves), a crease or boundary edge
// (a, b) whose ends both continue along their curve, to a' before a and b' after b, takes the
// four-point rule of the curve instead (Dyn, Levin, Gregory 1987; the butterfly's rule on its
// boundaries): 9/16 (a + b) - 1/16 (a' + b'); with only b' (a ends the curve, or is a corner),
// the quadratic through a, b and b': 3/8 a + 3/4 b - 1/8 b'; with neither, the midpoint.
Vec3 predictVertex(const Level& level, const Vec3* positions, uint32_t edge, bool butterfly,
                   const uint32_t* curve_neighbours = nullptr);

// The direction of edge e's scalar coefficients: the normalized sum of its faces' unit normals;
// zero when both faces are degenerate.
Vec3 edgeNormal(const Level& level, const Vec3* positions, uint32_t edge);

// The base grid and the coefficient step, as the runtime applies them.
inline float dequantize(float origin, uint32_t q, float step)
{
    return origin + float(q) * step;
}

inline Vec3 applyScalar(Vec3 prediction, Vec3 normal, int32_t q, float step)
{
    const float t = float(q) * step;
    return {prediction.x + normal.x * t, prediction.y + normal.y * t, prediction.z + normal.z * t};
}

inline Vec3 applyVector(Vec3 prediction, const int32_t q[3], float step)
{
    return {prediction.x + float(q[0]) * step, prediction.y + float(q[1]) * step,
            prediction.z + float(q[2]) * step};
}

// The crack fix's quad: face (v_k, v_k+1, v_k+2) drawn through m_k and m_k+1 (the edge vertices of
// sides k and k+1) is the corner triangle (m_k, v_k+1, m_k+1) and the quad (v_k, m_k, m_k+1, v_k+2),
// split along its shorter diagonal: true for v_k m_k+1, false for m_k v_k+2. The LOD output and
// the error bounds both ask this, so that the bounds measure the triangles drawn.
inline bool quadSplitsAtCorner(Vec3 vk, Vec3 mk, Vec3 mk1, Vec3 vk2)
{
    const float ax = vk.x - mk1.x, ay = vk.y - mk1.y, az = vk.z - mk1.z;
    const float bx = mk.x - vk2.x, by = mk.y - vk2.y, bz = mk.z - vk2.z;
    return std::sqrt(ax * ax + ay * ay + az * az) <= std::sqrt(bx * bx + by * by + bz * bz);
}

// Per vertex of levels[0..count), a bound of how far the surface moves when the vertex and all that
// depends on it are left out (0 for base vertices); `bounds` has levels[count - 1].vertex_count
// entries. With B_j(f) the bound of the finest given surface over face f of level j from the flat
// triangle f (the surfaces share a parametrization, so the distance is largest at finer vertices):
//   B_finest(f) = 0,   B_j(f) = max over f's three new vertices m of |m - midpoint of m's edge|
//                               + max over f's four children c of B_j+1(c);
// a vertex on edge e of level j takes, over e's faces, the larger of B_j and of the same with the
// crack fix's deviation from the four-way split in place of the first term (docs/format.md, "Error
// bounds": a face drawn through one or two of its edge vertices), and then at least the bound of
// every vertex that needs it (a vertex is active only when the faces of its edge exist, that is
// when the three edge vertices of each face's parent are active), so bounds never grow from a
// vertex to the vertices that depend on it. `scratch` holds two floats per face
// of the finest level.
void computeErrorBounds(const Level* levels, size_t count, const Vec3* positions, float* bounds,
                        Vector<float>& scratch);

// The same bounds measured (kLoadExactBounds), with count at most format::kMaxLevels + 1: each face
// f of a level with edge vertices can be drawn seven ways short of its split in four, through
// none, one or two of its edge vertices (the crack fix, quadSplitsAtCorner). Each way's largest
// distance from the finest given surface, over the parameters they share, is measured exactly:
// both are piecewise linear, so it is largest at a finer vertex inside f or where a median the
// way draws crosses an edge of the finest level. Each way then goes to the edge vertex with the
// largest displacement (from its edge's midpoint) among those it leaves out: if every vertex left
// out projects under the tolerance, so does the face, however it is drawn. Then the same
// dependency closure. Never above computeErrorBounds' but by rounding (each way's distance is at most the
// summed rule's term for it, given to the same vertex) and mostly well below at the coarse levels: the levels
// do not move the surface as far together as the sum of their largest displacements (on the bunny's default
// cook, a flat face's distance from the finest level is 0.57-0.72 of its summed bound at levels 0-2). Costs
// every finer vertex visited once per level above it.
void measureErrorBounds(const Level* levels, size_t count, const Vec3* positions, float* bounds);

} // namespace wavelod::detail
