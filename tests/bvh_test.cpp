// The BVH's closest-point query must agree with a brute-force scan of every triangle.
#include "fixtures.h"

#include "bvh.h"
#include "io/mesh_io.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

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

TEST_CASE("bvh: centroid extents too small or too large for the bins' scale still build a tree")
{
    // Concentric triangles in the plane x = 0, one moved off it by 1e-40 or 2e38: the widest
    // centroid extent made the bins' scale infinite or zero, and the bin index of inf or NaN a
    // write far outside the bins (a review found the crash; the readers accept such files).
    for (float off : {1e-40f, 2e38f, -3e38f})
    {
        CAPTURE(off);
        Mesh m;
        for (int i = 0; i < 5; ++i)
        {
            const float s = 1.0f + float(i);
            const float x = i == 2 ? off : 0.0f;
            const uint32_t base = uint32_t(m.positions.size());
            m.positions.insert(m.positions.end(), {{x, -s, -s}, {x, 2 * s, -s}, {x, -s, 2 * s}});
            m.indices.insert(m.indices.end(), {base, base + 1, base + 2});
        }
        const TriangleBvh bvh(m);
        for (const glm::vec3& p : {glm::vec3(0.5f, 0.1f, 0.2f), glm::vec3(-2.0f, 3.0f, -1.0f)})
        {
            const TriangleBvh::Closest c = bvh.closestPoint(p);
            CHECK(c.distance_sq == bruteForce(m, p));
            CHECK(c.triangle < m.triangleCount());
        }
    }
}

TEST_CASE("bvh: the search radius limits the answer")
{
    TriangleBvh bvh(test::gridPlane(8));
    CHECK(bvh.closestPoint({0.5f, 0.5f, 2}, 1.0f).triangle == UINT32_MAX);
    CHECK(bvh.closestPoint({0.5f, 0.5f, 2}, 5.0f).distance_sq == doctest::Approx(4.0f));
}

TEST_CASE("bvh: a grouped tree answers within the group asked, by closest point and by ray")
{
    // The bunny's triangles dealt into three groups by index: each query must agree with brute
    // force over its own group alone, and name a triangle of it.
    const Mesh bunny = readMesh(test::bunnyPath());
    std::vector<uint32_t> group_of(bunny.triangleCount()), listed;
    Mesh part[3];
    for (auto& m : part)
        m.positions = bunny.positions;
    for (uint32_t t = 0; t < bunny.triangleCount(); ++t)
    {
        group_of[t] = t % 3;
        if (t % 7 != 0) // and a few left out of the tree altogether
        {
            listed.push_back(t);
            part[t % 3].indices.insert(part[t % 3].indices.end(), &bunny.indices[size_t(t) * 3],
                                       &bunny.indices[size_t(t) * 3 + 3]);
        }
    }
    const TriangleBvh bvh(bunny, listed, group_of);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(-1.5f, 1.5f);
    for (int i = 0; i < 150; ++i)
    {
        const glm::vec3 p(u(rng), u(rng), u(rng));
        const uint32_t g = uint32_t(i % 3);
        const TriangleBvh::Closest c = bvh.closestPoint(p, INFINITY, nullptr, nullptr, g);
        REQUIRE(c.triangle < bunny.triangleCount());
        CHECK(group_of[c.triangle] == g);
        CHECK(c.triangle % 7 != 0);
        CHECK(c.distance_sq == doctest::Approx(bruteForce(part[g], p)).epsilon(1e-5));
        // A ray from p towards the bunny's centre hits what the group's own tree hits.
        const glm::vec3 d = glm::vec3(0.0f, 0.1f, 0.0f) - p;
        const TriangleBvh::RayHit hit = bvh.raycast(p, d, 0.0f, INFINITY, nullptr, nullptr, g);
        const TriangleBvh::RayHit alone = TriangleBvh(part[g]).raycast(p, d);
        CHECK(hit.t == alone.t);
        if (hit.triangle != UINT32_MAX)
            CHECK(group_of[hit.triangle] == g);
    }
    // A group that holds nothing finds nothing.
    CHECK(bvh.closestPoint({0, 0, 0}, INFINITY, nullptr, nullptr, 7).triangle == UINT32_MAX);
}

TEST_CASE("bvh: a tree built from sorted keys answers as the SAH tree does, whatever the keys")
{
    // The linear build splits runs by their keys' bits and never looks at the geometry until the
    // boxes: it must give the exact answers for Morton codes (its use), for keys unrelated to the
    // geometry, for keys all equal (split at the middle, as deep as log2(n)) and for Morton codes
    // not in order (sorted first: unsorted splits could go deeper than a query's stack), in
    // groups and over a subset.
    const Mesh bunny = readMesh(test::bunnyPath());
    const uint32_t n = uint32_t(bunny.triangleCount());
    std::vector<uint32_t> group_of(n), listed;
    for (uint32_t t = 0; t < n; ++t)
    {
        group_of[t] = t % 2;
        if (t % 5 != 0)
            listed.push_back(t);
    }
    const TriangleBvh sah(bunny, listed, group_of);

    auto spread = [](uint32_t x) // 10 bits to every third of 30
    {
        x &= 0x3ff;
        x = (x | (x << 16)) & 0x30000ff;
        x = (x | (x << 8)) & 0x300f00f;
        x = (x | (x << 4)) & 0x30c30c3;
        return (x | (x << 2)) & 0x9249249;
    };
    std::mt19937 rng(5);
    size_t morton_nodes = 0;
    for (const char* keying : {"morton", "random", "equal", "unsorted"})
    {
        CAPTURE(keying);
        std::vector<std::pair<uint32_t, uint32_t>> keyed;
        for (uint32_t t : listed)
        {
            const glm::vec3 c =
                (bunny.positions[bunny.indices[t * 3]] + bunny.positions[bunny.indices[t * 3 + 1]] +
                 bunny.positions[bunny.indices[t * 3 + 2]]) /
                3.0f;
            const glm::vec3 u = glm::clamp((c + 1.0f) / 2.0f, glm::vec3(0.0f), glm::vec3(1.0f)) * 1023.0f;
            const uint32_t morton =
                spread(uint32_t(u.x)) | (spread(uint32_t(u.y)) << 1) | (spread(uint32_t(u.z)) << 2);
            const uint32_t key = keying[0] == 'm' || keying[0] == 'u' ? morton
                                 : keying[0] == 'r'                   ? uint32_t(rng())
                                                                      : 42u;
            keyed.push_back({key, t});
        }
        if (keying[0] != 'u') // else given in triangle order: the tree must sort them itself
            std::sort(keyed.begin(), keyed.end());
        std::vector<uint32_t> order, keys;
        for (const auto& k : keyed)
        {
            keys.push_back(k.first);
            order.push_back(k.second);
        }
        const TriangleBvh linear(bunny, order, keys, group_of);
        // Sorted inside, the unsorted codes make the very tree the sorted ones do.
        if (keying[0] == 'm')
            morton_nodes = linear.nodeCount();
        if (keying[0] == 'u')
            CHECK(linear.nodeCount() == morton_nodes);
        std::uniform_real_distribution<float> u(-1.5f, 1.5f);
        for (int i = 0; i < 100; ++i)
        {
            const glm::vec3 p(u(rng), u(rng), u(rng));
            const uint32_t g = uint32_t(i % 2);
            const TriangleBvh::Closest a = linear.closestPoint(p, INFINITY, nullptr, nullptr, g);
            const TriangleBvh::Closest b = sah.closestPoint(p, INFINITY, nullptr, nullptr, g);
            REQUIRE(a.triangle < n);
            CHECK(group_of[a.triangle] == g);
            CHECK(a.triangle % 5 != 0);
            CHECK(a.distance_sq == b.distance_sq);
            const glm::vec3 d = glm::vec3(0.0f, 0.1f, 0.0f) - p;
            CHECK(linear.raycast(p, d, 0.0f, INFINITY, nullptr, nullptr, g).t ==
                  sah.raycast(p, d, 0.0f, INFINITY, nullptr, nullptr, g).t);
        }
    }
    // Keys that do not match the list are refused, not read past.
    CHECK_THROWS_AS(TriangleBvh(bunny, listed, std::vector<uint32_t>(3), group_of), std::invalid_argument);
    // Nothing listed: an empty tree that finds nothing.
    const TriangleBvh none(bunny, {}, {}, group_of);
    CHECK(none.empty());
    CHECK(none.closestPoint({0, 0, 0}).triangle == UINT32_MAX);
}
