// A bounding volume hierarchy over the triangles of a mesh, for exact closest-point queries
// (mesh distance now; the regular-mesh stage adds ray casts). Built with a binned surface-area
// heuristic; nodes are 32 bytes and triangles are copied into leaf order so that a query touches
// memory in sequence.
#pragma once

#include "mesh.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

namespace wavelod
{

// Ray (origin + t * direction) against triangle (a, b, c), either side: true with t and the
// barycentrics u, v of b and c when it hits (Moller and Trumbore 1997).
bool intersectRayTriangle(const glm::vec3& origin, const glm::vec3& direction, const glm::vec3& a,
                          const glm::vec3& b, const glm::vec3& c, float& t, float& u, float& v);

// The point of triangle (a, b, c) closest to p, in double: the nearest of the projection onto its
// plane (when it falls inside) and the nearest points of its three edges. Right for any triangle,
// slower than closestPointOnTriangle; for those the float routine gets wrong: thin ones, whose
// float region tests cancel, and ones too small or too large for its fourth powers.
glm::vec3 closestPointOnTriangleInDouble(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b,
                                         const glm::vec3& c);

// The point of triangle (a, b, c) closest to p (Ericson, Real-Time Collision Detection, 5.1.5).
// Inline: the decimation calls it about a hundred times per planned removal.
inline glm::vec3 closestPointOnTriangle(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b,
                                        const glm::vec3& c)
{
    // Voronoi regions of the vertices, then of the edges, then the face.
    const glm::vec3 ab = b - a, ac = c - a, ap = p - a;
    const float d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0.0f && d2 <= 0.0f)
        return a;

    const glm::vec3 bp = p - b;
    const float d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0.0f && d4 <= d3)
        return b;

    const float vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0f && d1 >= 0.0f && d3 <= 0.0f)
        return a + ab * (d1 / (d1 - d3));

    const glm::vec3 cp = p - c;
    const float d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0.0f && d5 <= d6)
        return c;

    const float vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0f && d2 >= 0.0f && d6 <= 0.0f)
        return a + ac * (d2 / (d2 - d6));

    const float va = d3 * d6 - d5 * d4;
    if (va <= 0.0f && (d4 - d3) >= 0.0f && (d5 - d6) >= 0.0f)
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));

    // sum is |ab x ac|^2. A (nearly) degenerate triangle that fell through is solved apart:
    // barycentrics over a sum lost to rounding land far off the triangle (a nearly collinear one
    // gave points up to 10 times too far).
    const float sum = va + vb + vc;
    if (!(sum > 1e-6f * glm::dot(ab, ab) * glm::dot(ac, ac)))
        return closestPointOnTriangleInDouble(p, a, b, c);
    const float denom = 1.0f / sum;
    return a + ab * (vb * denom) + ac * (vc * denom);
}

// Restricts a query to some triangles: called with the mesh's triangle index and the context given
// to the query; false skips the triangle.
using TriangleFilter = bool (*)(uint32_t triangle, const void* context);

// Triangles as three indices each into an array of positions: a Mesh's, or arrays kept elsewhere
// (the decimation's), so that a tree is built without copying them.
struct TriangleView
{
    const glm::vec3* positions;
    const uint32_t* indices; // three per triangle
    TriangleView(const glm::vec3* p, const uint32_t* i) : positions(p), indices(i) {}
    TriangleView(const Mesh& mesh) : positions(mesh.positions.data()), indices(mesh.indices.data()) {}
};

class TriangleBvh
{
public:
    // Degenerate triangles are kept (their closest points are still exact).
    explicit TriangleBvh(const Mesh& mesh);
    // Over the listed triangles of `mesh` only (indices into its triangles; answers name them).
    TriangleBvh(const Mesh& mesh, std::vector<uint32_t> triangles);
    // The same in groups (group_of: per mesh triangle), each a tree of its own: a query names the
    // group it searches, and triangles of other groups cost it nothing, however they overlap.
    TriangleBvh(const Mesh& mesh, std::vector<uint32_t> triangles, const std::vector<uint32_t>& group_of);
    // The same, from triangles listed in ascending order of `keys` (keys[i] a Morton code of
    // triangles[i]'s centre; a list out of order is sorted first): each node splits its run where
    // the keys first differ, at their highest differing bit (a linear BVH). No bins and no
    // partitioning: a quarter to a third of the time of the SAH tree above, for queries about a
    // third slower (docs/decimation.md).
    TriangleBvh(TriangleView mesh, std::vector<uint32_t> triangles, std::vector<uint32_t> keys,
                const std::vector<uint32_t>& group_of);

    struct Closest
    {
        glm::vec3 point{0.0f};
        float distance_sq = std::numeric_limits<float>::infinity();
        uint32_t triangle = UINT32_MAX; // index into the mesh's triangles; UINT32_MAX when none is in range
    };

    // Exact closest point of the mesh to p among points closer than sqrt(max_distance_sq), within
    // `group` (0 for a tree built without groups; a group without triangles finds nothing).
    Closest closestPoint(const glm::vec3& p, float max_distance_sq = std::numeric_limits<float>::infinity(),
                         TriangleFilter filter = nullptr, const void* context = nullptr,
                         uint32_t group = 0) const;

    struct RayHit
    {
        float t = std::numeric_limits<float>::infinity(); // origin + t * direction
        float u = 0.0f, v = 0.0f;                         // barycentrics of corners 1 and 2
        uint32_t triangle = UINT32_MAX;                   // UINT32_MAX when the ray hits nothing
    };

    // Nearest intersection of the ray origin + t * direction, t in (t_min, t_max), with either
    // side of any triangle (Moller-Trumbore), within `group`. `direction` need not be normalised.
    RayHit raycast(const glm::vec3& origin, const glm::vec3& direction, float t_min = 0.0f,
                   float t_max = std::numeric_limits<float>::infinity(), TriangleFilter filter = nullptr,
                   const void* context = nullptr, uint32_t group = 0) const;

    bool empty() const { return triangles_.empty(); }
    size_t nodeCount() const { return nodes_.size(); }

private:
    // Groups: order[group_begin[g], group_begin[g + 1]) is group g (empty: one group of all).
    void build(TriangleView mesh, std::vector<uint32_t> order, std::vector<uint32_t> group_begin = {});
    void buildSorted(TriangleView mesh, std::vector<uint32_t> order, const std::vector<uint32_t>& keys,
                     const std::vector<uint32_t>& group_begin);
    void storeLeaves(TriangleView mesh, std::vector<uint32_t> order); // triangles_, ids_, in_double_
    static constexpr uint32_t kNoRoot = UINT32_MAX;

    struct Node
    {
        glm::vec3 min;
        uint32_t first; // interior: index of the left child (the right one follows); leaf: first triangle
        glm::vec3 max;
        uint32_t count; // 0 for an interior node, else the number of triangles in the leaf
    };
    static_assert(sizeof(Node) == 32, "two nodes per cache line");

    struct Triangle
    {
        glm::vec3 a, b, c;
    };

    std::vector<Node> nodes_;
    std::vector<Triangle> triangles_; // leaf order
    std::vector<uint32_t> ids_;       // leaf order -> mesh triangle index
    std::vector<uint8_t> in_double_;  // leaf order: solved in double (thin, or too small or large for float)
    std::vector<uint32_t> group_roots_; // per group, its tree's root node (kNoRoot when empty)
};

} // namespace wavelod
