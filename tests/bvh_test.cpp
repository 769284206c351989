// The BVH's closest-point query must agree with a brute-force scan of every triangle.
#include "fixtures.h"

#include "bvh.h"
#include "io/mesh_io.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace wavelod;

namespace
{

float bruteForce(const Mesh& m, const glm::vec3& p)
{
    float best = INFINITY;
    for (size_t t = 0; t < m.triangleCount(); ++t)
    {
        glm::vec3 q =
            closestPointOnTriangle(p, m.positions[m.indices[t * 3]], m.positions[m.indices[t * 3 + 1]],
                                   m.positions[m.indices[t * 3 + 2]]);
        best = std::min(best, glm::dot(q - p, q - p));
    }
    return best;
}

} // namespace

TEST_CASE("bvh: closest point on a triangle in every Voronoi region")
{
    glm::vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
    CHECK(closestPointOnTriangle({-1, -1, 5}, a, b, c) == a);
    CHECK(closestPointOnTriangle({2, -0.5f, 0}, a, b, c) == b);
    CHECK(closestPointOnTriangle({-0.5f, 3, 0}, a, b, c) == c);
    CHECK(closestPointOnTriangle({0.5f, -1, 0}, a, b, c) == glm::vec3(0.5f, 0, 0));
    CHECK(closestPointOnTriangle({-1, 0.5f, 0}, a, b, c) == glm::vec3(0, 0.5f, 0));
    glm::vec3 hyp = closestPointOnTriangle({1, 1, 0}, a, b, c);
    CHECK(hyp.x == doctest::Approx(0.5f));
    CHECK(hyp.y == doctest::Approx(0.5f));
    CHECK(closestPointOnTriangle({0.25f, 0.25f, -2}, a, b, c) == glm::vec3(0.25f, 0.25f, 0));
    // Degenerate: all three corners on a line.
    glm::vec3 q = closestPointOnTriangle({0.5f, 1, 0}, a, b, glm::vec3(2, 0, 0));
    CHECK(q == glm::vec3(0.5f, 0, 0));
}

TEST_CASE("bvh: closest point on nearly collinear triangles")
{
    // Corners on a line up to float rounding (c between a and b): the nearest point is on the
    // segment. Before the degenerate case was caught by its size, rounding sent about 1 % of these
    // probes to a point far off the triangle (up to 10 times the true distance).
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    auto point = [&]
    {
        return glm::vec3(unit(rng), unit(rng), unit(rng));
    };
    size_t off = 0;
    for (int trial = 0; trial < 20000; ++trial)
    {
        const glm::vec3 a = point(), b = point(), c = a + (b - a) * 0.37f, p = point() * 2.0f;
        const glm::vec3 q = closestPointOnTriangle(p, a, b, c);
        const glm::dvec3 d = glm::dvec3(b) - glm::dvec3(a);
        const double t = std::clamp(glm::dot(glm::dvec3(p) - glm::dvec3(a), d) / glm::dot(d, d), 0.0, 1.0);
        const glm::dvec3 nearest = glm::dvec3(a) + d * t;
        const double expected = glm::length(glm::dvec3(p) - nearest), got = glm::length(p - q);
        off += std::fabs(got - expected) > 1e-5 * (1.0 + expected);
    }
    CHECK(off == 0);
}

TEST_CASE("bvh: agrees with brute force on the bunny and on a degenerate stack")
{
    Mesh bunny = readMesh(test::bunnyPath());
    TriangleBvh bvh(bunny);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    for (int i = 0; i < 200; ++i)
    {
        glm::vec3 p(u(rng), u(rng), u(rng));
        TriangleBvh::Closest c = bvh.closestPoint(p);
        CHECK(c.distance_sq == doctest::Approx(bruteForce(bunny, p)).epsilon(1e-5));
        REQUIRE(c.triangle < bunny.triangleCount());
    }

    // Many triangles with one centroid: the builder must still terminate with a usable tree.
    Mesh stack;
    for (int i = 0; i < 1000; ++i)
    {
        float s = 1.0f + float(i) * 0.001f;
        uint32_t base = uint32_t(stack.positions.size());
        stack.positions.insert(stack.positions.end(), {{-s, -s, 0}, {2 * s, -s, 0}, {-s, 2 * s, 0}});
        stack.indices.insert(stack.indices.end(), {base, base + 1, base + 2});
    }
    TriangleBvh stack_bvh(stack);
    CHECK(stack_bvh.closestPoint({0, 0, 1}).distance_sq == doctest::Approx(1.0f));
    CHECK(TriangleBvh(Mesh{}).closestPoint({0, 0, 0}).triangle == UINT32_MAX);
}

TEST_CASE("bvh: the search radius limits the answer")
{
    TriangleBvh bvh(test::gridPlane(8));
    CHECK(bvh.closestPoint({0.5f, 0.5f, 2}, 1.0f).triangle == UINT32_MAX);
    CHECK(bvh.closestPoint({0.5f, 0.5f, 2}, 5.0f).distance_sq == doctest::Approx(4.0f));
}
