// The decimation's nearest-triangle queries (nearest_triangle.h) against closest points worked
// out in double, on well-shaped, thin and degenerate triangles, and the lane-by-lane build
// against the vector one.
#include "bvh.h"
#include "nearest_triangle.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>
#include <vector>

using namespace wavelod;

namespace wavelod
{
float scalarNearestTriangle(const std::array<glm::vec3, 3>* triangles, size_t count, const glm::vec3& p,
                            uint32_t& index);
}

namespace
{

using Triangle = std::array<glm::vec3, 3>;

double exactDistance(const glm::vec3& p, const Triangle& t)
{
    const glm::dvec3 q(closestPointOnTriangleInDouble(p, t[0], t[1], t[2]));
    return glm::length(q - glm::dvec3(p));
}

// How far from its plane a triangle reaches: twice its area over its longest side.
double thickness(const Triangle& t)
{
    const glm::dvec3 a(t[0]), b(t[1]), c(t[2]);
    const double longest = std::max({glm::length(b - a), glm::length(c - a), glm::length(c - b)});
    return longest > 0.0 ? glm::length(glm::cross(b - a, c - a)) / longest : 0.0;
}

// A triangle of one of several shapes around the origin, within about unit size.
Triangle randomTriangle(std::mt19937& rng)
{
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    auto point = [&]
    {
        return glm::vec3(u(rng), u(rng), u(rng));
    };
    const glm::vec3 a = point(), b = point(), c = point();
    switch (rng() % 6)
    {
    case 0: // collinear
        return {a, b, a + (b - a) * u(rng) * 1.5f};
    case 1: // nearly collinear: c a hair off the line
        return {a, b, a + (b - a) * 0.3f + glm::vec3(1e-5f, -2e-5f, 1e-5f)};
    case 2: // two corners the same
        return {a, a, b};
    case 3: // all three the same
        return {a, a, a};
    default:
        return {a, b, c};
    }
}

} // namespace

TEST_CASE("nearest triangle: the distance and the triangle agree with closest points in double")
{
    std::mt19937 rng(20261217);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::uniform_real_distribution<float> scale(0.0f, 1.0f);
    int compared = 0;
    for (int round = 0; round < 4000; ++round)
    {
        std::vector<Triangle> set(1 + rng() % 9); // 1 to 9 triangles: every count of spare lanes
        for (Triangle& t : set)
            t = randomTriangle(rng);
        NearestTriangle nearest;
        nearest.assign(set.data(), set.size());
        REQUIRE(nearest.size() == set.size());
        for (int q = 0; q < 8; ++q)
        {
            // Points near the triangles (some on them) and farther off.
            glm::vec3 p = glm::vec3(u(rng), u(rng), u(rng)) * (q < 6 ? 1.2f : 5.0f);
            if (q == 0)
                p = set[0][0] * 0.3f + set[0][1] * 0.3f + set[0][2] * 0.4f;
            double best = INFINITY, slack = 0.0;
            for (const Triangle& t : set)
                best = std::min(best, exactDistance(p, t));
            uint32_t index = 99;
            const float squared = nearest.nearest(p, index);
            const double got = std::sqrt(double(squared));
            REQUIRE(index < set.size());
            // Float rounding, plus a thin triangle's thickness (measured by its edges alone).
            for (const Triangle& t : set)
                slack = std::max(slack, thickness(t) < 1e-2 ? thickness(t) : 0.0);
            const double tolerance = 2e-5 * (1.0 + glm::length(p)) + slack;
            CHECK(std::fabs(got - best) <= tolerance);
            CHECK(std::fabs(exactDistance(p, set[index]) - best) <= 2.0 * tolerance);
            CHECK(nearest.nearest(p) == squared);
            // The lane-by-lane build gives the same bits.
            uint32_t scalar_index = 99;
            const float scalar = scalarNearestTriangle(set.data(), set.size(), p, scalar_index);
            CHECK(scalar == squared);
            CHECK(scalar_index == index);
            ++compared;
        }
    }
    CHECK(compared == 32000);
}

TEST_CASE("nearest triangle: tiny and huge triangles measure their plane distance in range")
{
    // Through the raw cross product the plane distance's square grew as the sixth power of the
    // size: a triangle 3e-8 across measured 0 for a point half its size above it, one 1e9 across
    // infinity (a review).
    for (const float size : {3e-8f, 1e-6f, 1e-3f, 1.0f, 1e3f, 1e6f, 1e9f})
    {
        CAPTURE(size);
        const Triangle t{glm::vec3(0.0f), glm::vec3(size, 0.0f, 0.0f), glm::vec3(0.0f, size, 0.0f)};
        NearestTriangle nearest;
        nearest.assign(&t, 1);
        const glm::vec3 p(0.25f * size, 0.25f * size, 0.5f * size);
        const double got = std::sqrt(double(nearest.nearest(p)));
        CHECK(std::fabs(got - 0.5 * double(size)) <= 1e-5 * double(size));
        uint32_t index = 99;
        const float scalar = scalarNearestTriangle(&t, 1, p, index);
        CHECK(std::sqrt(double(scalar)) == got);
    }
    // From about 4e9 across, |ab x ac|^2 itself overflows: the inside test then passed a point
    // beyond the far edge, which measured its plane distance, 8.64e9, not 9.96e9 (a review).
    const Triangle huge{glm::vec3(0.0f), glm::vec3(1e10f, 0.0f, 0.0f), glm::vec3(0.0f, 1e10f, 0.0f)};
    NearestTriangle nearest;
    nearest.assign(&huge, 1);
    const glm::vec3 beyond(1.44e10f, 2.34e9f, 8.64e9f);
    CHECK(std::sqrt(double(nearest.nearest(beyond))) ==
          doctest::Approx(exactDistance(beyond, huge)).epsilon(1e-5));
}

TEST_CASE("nearest triangle: a tie goes to the first triangle, and odd points do not index outside")
{
    const Triangle far{glm::vec3(10, 0, 0), glm::vec3(11, 0, 0), glm::vec3(10, 1, 0)};
    const Triangle t{glm::vec3(0, 0, 0), glm::vec3(1, 0, 0), glm::vec3(0, 1, 0)};
    // The same triangle at 1, 4 and 6: in different lanes and different groups.
    const std::vector<Triangle> set{far, t, far, far, t, far, t};
    NearestTriangle nearest;
    nearest.assign(set.data(), set.size());
    uint32_t index = 99;
    CHECK(nearest.nearest(glm::vec3(0.25f, 0.25f, 2.0f), index) == doctest::Approx(4.0f));
    CHECK(index == 1);
    CHECK(nearest.nearest(glm::vec3(10.25f, 0.25f, -1.0f), index) == doctest::Approx(1.0f));
    CHECK(index == 0);

    index = 99;
    const float nan = std::nanf("");
    nearest.nearest(glm::vec3(nan, 0.0f, 0.0f), index);
    CHECK(index < set.size());

    NearestTriangle empty;
    empty.assign(nullptr, 0);
    CHECK(empty.nearest(glm::vec3(0.0f), index) == INFINITY);
    CHECK(index == 0);
}
