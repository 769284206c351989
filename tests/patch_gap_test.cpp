// The decimation's gap term (patch_gap.h): exact on a pyramid, and never below the two-sided
// distance between random fans and their re-triangulations, measured by brute force.
#include "bvh.h"
#include "patch_gap.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

using namespace wavelod;

namespace
{

using Triangle = std::array<glm::vec3, 3>;

// Largest distance from the points of `from` (a barycentric grid on each triangle) to `to`.
double oneSided(const std::vector<Triangle>& from, const std::vector<Triangle>& to)
{
    constexpr int kSteps = 20;
    double worst = 0.0;
    for (const Triangle& t : from)
        for (int i = 0; i <= kSteps; ++i)
            for (int j = 0; i + j <= kSteps; ++j)
            {
                const float a = float(i) / kSteps, b = float(j) / kSteps;
                const glm::vec3 p = t[0] * (1.0f - a - b) + t[1] * a + t[2] * b;
                double best = INFINITY;
                for (const Triangle& o : to)
                    best = std::min(
                        best, double(glm::length(closestPointOnTriangleInDouble(p, o[0], o[1], o[2]) - p)));
                worst = std::max(worst, best);
            }
    return worst;
}

struct Case
{
    glm::vec3 centre;
    std::vector<glm::vec3> chain;
    bool closed = false;
    std::vector<std::array<uint8_t, 3>> triangles;
    std::vector<std::array<uint8_t, 2>> edges;

    double gap(bool* over_plane = nullptr) const
    {
        FanPiece piece;
        piece.centre = centre;
        piece.chain = chain.data();
        piece.count = int(chain.size());
        piece.closed = closed;
        piece.triangles = triangles.data();
        piece.triangle_count = int(triangles.size());
        piece.edges = edges.data();
        piece.edge_count = int(edges.size());
        return patchGap(piece, over_plane);
    }

    double measured() const
    {
        std::vector<Triangle> old_fan, new_patch;
        const int n = int(chain.size());
        for (int i = 0; i < (closed ? n : n - 1); ++i)
            old_fan.push_back({centre, chain[i], chain[(i + 1) % n]});
        for (const auto& t : triangles)
            new_patch.push_back({chain[t[0]], chain[t[1]], chain[t[2]]});
        if (new_patch.empty()) // two chain vertices: the new surface is their edge
            new_patch.push_back({chain[0], chain[1], chain[1]});
        return std::max(oneSided(old_fan, new_patch), oneSided(new_patch, old_fan));
    }
};

// The fan triangulation of the chain from position `apex`.
void triangulateFrom(Case& c, int apex)
{
    const int n = int(c.chain.size());
    for (int i = 1; i + 1 < n; ++i)
        c.triangles.push_back({uint8_t(apex), uint8_t((apex + i) % n), uint8_t((apex + i + 1) % n)});
    for (int i = 2; i + 1 < n; ++i)
        c.edges.push_back({uint8_t(apex), uint8_t((apex + i) % n)});
}

} // namespace

TEST_CASE("patchGap: the height of a pyramid's apex over its base, and zero when flat")
{
    for (float height : {0.0f, 0.25f, -1.5f})
    {
        Case c;
        c.centre = {0.0f, 0.0f, height};
        c.chain = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
        c.closed = true;
        triangulateFrom(c, 0);
        CHECK(c.gap() == doctest::Approx(std::fabs(height)).epsilon(1e-6));
        CHECK(c.measured() <= c.gap() + 1e-6); // the samples are float
    }
    // A folded fan has no plane: the coarse bound, which still holds.
    Case folded;
    folded.centre = {0, 0, 0};
    folded.chain = {{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, 1, 0.5f}};
    folded.closed = true;
    triangulateFrom(folded, 0);
    bool over_plane = true;
    CHECK(folded.measured() <= folded.gap(&over_plane) + 1e-6);
    CHECK(!over_plane);
    // An open piece on a straight boundary: nothing moves; at a bent one, the corner cut off.
    Case straight;
    straight.centre = {0, 0, 0};
    straight.chain = {{1, 0, 0}, {0.5f, 1, 0}, {-0.5f, 1, 0}, {-1, 0, 0}};
    triangulateFrom(straight, 0);
    CHECK(straight.gap() == doctest::Approx(0.0).epsilon(1e-6));
    Case bent = straight;
    bent.centre = {0, -0.5f, 0};
    CHECK(bent.gap() == doctest::Approx(0.5).epsilon(1e-6));
    CHECK(bent.measured() <= bent.gap() + 1e-6);
}

TEST_CASE("patchGap: never below the measured distance between random fans and their new triangles")
{
    std::mt19937 rng(20261217);
    std::uniform_real_distribution<float> unit(0.0f, 1.0f);
    // Per kind (closed, open around less than half a turn, open around more), how many cases the
    // plane's bound applied to (the others fold: the coarse bound), so that both are exercised.
    int over[3] = {}, tried[3] = {};
    std::vector<double> ratios[3]; // over a plane: bound over measured distance
    for (int iteration = 0; iteration < 1500; ++iteration)
    {
        const int kind = iteration % 3;
        const int n = 3 + int(unit(rng) * 7.0f);
        const float span = kind == 0   ? 2.0f * float(M_PI)
                           : kind == 1 ? float(M_PI) * (0.3f + 0.65f * unit(rng))
                                       : float(M_PI) * (1.05f + 0.9f * unit(rng));
        Case c;
        c.closed = kind == 0;
        std::vector<float> angles(n);
        for (float& a : angles)
            a = unit(rng) * span;
        std::sort(angles.begin(), angles.end());
        if (!c.closed)
            angles.front() = 0.0f, angles.back() = span;
        const float relief = unit(rng) < 0.5f ? 0.1f : 0.6f;
        for (float a : angles)
        {
            const float r = 0.5f + unit(rng);
            c.chain.push_back({r * std::cos(a), r * std::sin(a), relief * (unit(rng) - 0.5f)});
        }
        c.centre = {0.2f * (unit(rng) - 0.5f), 0.2f * (unit(rng) - 0.5f), relief * (unit(rng) - 0.5f)};
        // A random rotation, so that no plane is an axis plane.
        const glm::vec3 axis = glm::normalize(glm::vec3(unit(rng), unit(rng), unit(rng)) + 0.1f);
        const float turn = unit(rng) * 6.0f;
        auto rotate = [&](const glm::vec3& p)
        {
            return p * std::cos(turn) + glm::cross(axis, p) * std::sin(turn) +
                   axis * glm::dot(axis, p) * (1.0f - std::cos(turn));
        };
        c.centre = rotate(c.centre);
        for (glm::vec3& p : c.chain)
            p = rotate(p);
        triangulateFrom(c, int(unit(rng) * float(n)) % n);

        ++tried[kind];
        bool over_plane = false;
        const double gap = c.gap(&over_plane);
        const double measured = c.measured();
        INFO("iteration " << iteration << " kind " << kind << " n " << n << " over a plane " << over_plane);
        CHECK(measured <= gap * (1.0 + 1e-5) + 1e-6);
        if (!over_plane)
            continue;
        ++over[kind];
        if (measured > 1e-4)
            ratios[kind].push_back(gap / measured);
    }
    for (int kind = 0; kind < 3; ++kind)
    {
        INFO("kind " << kind << ": " << over[kind] << " of " << tried[kind] << " over a plane");
        CHECK(over[kind] * 4 >= tried[kind]);
        CHECK(over[kind] * 10 <= tried[kind] * 9);
        // And it is tight: exact up to the sampling on a typical closed fan (measured: median
        // 1.02), looser where an open piece's corner strip is estimated (1.2 and 1.5).
        std::sort(ratios[kind].begin(), ratios[kind].end());
        REQUIRE(ratios[kind].size() > 50);
        CHECK(ratios[kind][ratios[kind].size() / 2] < (kind == 0 ? 1.1 : 2.0));
    }
}
