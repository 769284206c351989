// A bounding volume hierarchy over the triangles of a mesh, for exact closest-point queries
// (mesh distance now; the regular-mesh stage adds ray casts). Built with a binned surface-area
// heuristic; nodes are 32 bytes and triangles are copied into leaf order so that a query touches
// memory in sequence.
#pragma once

#include "mesh.h"

#include <glm/vec3.hpp>

#include <cstdint>
#include <limits>
#include <vector>

namespace wavelod
{

// Ray (origin + t * direction) against triangle (a, b, c), either side: true with t and the
// barycentrics u, v of b and c when it hits (Moller and Trumbore 1997).
bool intersectRayTriangle(const glm::vec3& origin, const glm::vec3& direction, const glm::vec3& a,
                          const glm::vec3& b, const glm::vec3& c, float& t, float& u, float& v);

// The point of triangle (a, b, c) closest to p (Ericson, Real-Time Collision Detection, 5.1.5).
glm::vec3 closestPointOnTriangle(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b,
                                 const glm::vec3& c);

// Restricts a query to some triangles: called with the mesh's triangle index and the context given
// to the query; false skips the triangle.
using TriangleFilter = bool (*)(uint32_t triangle, const void* context);

class TriangleBvh
{
public:
    // Degenerate triangles are kept (their closest points are still exact).
    explicit TriangleBvh(const Mesh& mesh);

    struct Closest
    {
        glm::vec3 point{0.0f};
        float distance_sq = std::numeric_limits<float>::infinity();
        uint32_t triangle = UINT32_MAX; // index into the mesh's triangles; UINT32_MAX when none is in range
    };

    // Exact closest point of the mesh to p among points closer than sqrt(max_distance_sq).
    Closest closestPoint(const glm::vec3& p, float max_distance_sq = std::numeric_limits<float>::infinity(),
                         TriangleFilter filter = nullptr, const void* context = nullptr) const;

    struct RayHit
    {
        float t = std::numeric_limits<float>::infinity(); // origin + t * direction
        float u = 0.0f, v = 0.0f;                         // barycentrics of corners 1 and 2
        uint32_t triangle = UINT32_MAX;                   // UINT32_MAX when the ray hits nothing
    };

    // Nearest intersection of the ray origin + t * direction, t in (t_min, t_max), with either
    // side of any triangle (Moller-Trumbore). `direction` need not be normalised.
    RayHit raycast(const glm::vec3& origin, const glm::vec3& direction, float t_min = 0.0f,
                   float t_max = std::numeric_limits<float>::infinity(), TriangleFilter filter = nullptr,
                   const void* context = nullptr) const;

    bool empty() const { return triangles_.empty(); }
    size_t nodeCount() const { return nodes_.size(); }

private:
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
};

} // namespace wavelod
