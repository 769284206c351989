// The nearest of a few triangles to a point, four triangles at a time: the inner loop of the
// decimation's planning (each planned removal measures about a hundred point-triangle distances
// against the fan's old triangles or the hole's new ones, docs/decimation.md "Speed").
//
// Without branches, so that four lanes run in step: the distance to a triangle is the distance to
// its plane when the point projects inside it, else the least of the distances to its three edges
// (each a clamped projection onto the segment, its offset formed and measured directly rather than
// from expanded dot products, which cancel). A triangle too thin for the inside test
// (|ab x ac|^2 <= 1e-6 |ab|^2 |ac|^2, where closestPointOnTriangle in bvh.h also gives up on its
// region tests) is measured by its edges alone: exact for a segment, and otherwise off by at most
// the triangle's own thickness. A zero-length edge measures its end point.
#pragma once

#include <glm/vec3.hpp>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

// WAVELOD_SCALAR_LANES builds the lane-by-lane version where vector extensions exist too (the test
// compares the two); each lives in a namespace of its own.
#if (defined(__GNUC__) || defined(__clang__)) && !defined(WAVELOD_SCALAR_LANES)
#define WAVELOD_VECTOR_LANES 1
#define WAVELOD_LANES_NAMESPACE vector_lanes
#else
#define WAVELOD_VECTOR_LANES 0
#define WAVELOD_LANES_NAMESPACE scalar_lanes
#endif

namespace wavelod
{
namespace WAVELOD_LANES_NAMESPACE
{

namespace lanes
{
#if WAVELOD_VECTOR_LANES
// GCC and Clang vector extensions: four floats in one SSE register (the x86-64 baseline) or NEON.
typedef float F4 __attribute__((vector_size(16)));
typedef int32_t I4 __attribute__((vector_size(16))); // comparison results: lanes of all ones or 0
inline F4 splat(float x)
{
    return F4{x, x, x, x};
}
inline I4 splatInt(int32_t x)
{
    return I4{x, x, x, x};
}
inline I4 laneIndices()
{
    return I4{0, 1, 2, 3};
}
inline I4 selectInt(I4 mask, I4 a, I4 b)
{
    return (a & mask) | (b & ~mask);
}
inline F4 select(I4 mask, F4 a, F4 b)
{
    return F4(selectInt(mask, I4(a), I4(b)));
}
inline I4 lessInt(I4 a, I4 b)
{
    return a < b;
}
inline I4 equal(F4 a, F4 b)
{
    return a == b;
}
// Lanes (1, 0, 3, 2) and (2, 3, 0, 1): two steps of a horizontal minimum.
#if defined(__clang__)
template <typename V> V swapPairs(V x)
{
    return __builtin_shufflevector(x, x, 1, 0, 3, 2);
}
template <typename V> V swapHalves(V x)
{
    return __builtin_shufflevector(x, x, 2, 3, 0, 1);
}
#else
template <typename V> V swapPairs(V x)
{
    return __builtin_shuffle(x, I4{1, 0, 3, 2});
}
template <typename V> V swapHalves(V x)
{
    return __builtin_shuffle(x, I4{2, 3, 0, 1});
}
#endif
#else
// Elsewhere the same arithmetic lane by lane (with contraction off, bit for bit the same).
struct F4
{
    float v[4];
    float& operator[](int i) { return v[i]; }
    float operator[](int i) const { return v[i]; }
};
struct I4
{
    int32_t v[4];
    int32_t operator[](int i) const { return v[i]; }
};
#define WAVELOD_LANES(R, T, op, expr)                                                                        \
    inline R operator op(T a, T b)                                                                           \
    {                                                                                                        \
        R r;                                                                                                 \
        for (int i = 0; i < 4; ++i)                                                                          \
            r.v[i] = expr;                                                                                   \
        return r;                                                                                            \
    }
WAVELOD_LANES(F4, F4, +, a.v[i] + b.v[i])
WAVELOD_LANES(F4, F4, -, a.v[i] - b.v[i])
WAVELOD_LANES(F4, F4, *, a.v[i] * b.v[i])
WAVELOD_LANES(I4, F4, <, a.v[i] < b.v[i] ? -1 : 0)
WAVELOD_LANES(I4, F4, >, a.v[i] > b.v[i] ? -1 : 0)
WAVELOD_LANES(I4, F4, <=, a.v[i] <= b.v[i] ? -1 : 0)
WAVELOD_LANES(I4, F4, >=, a.v[i] >= b.v[i] ? -1 : 0)
WAVELOD_LANES(I4, I4, &, a.v[i] & b.v[i])
WAVELOD_LANES(I4, I4, +, a.v[i] + b.v[i])
#undef WAVELOD_LANES
inline I4 operator<<(I4 a, int shift)
{
    I4 r;
    for (int i = 0; i < 4; ++i)
        r.v[i] = a.v[i] << shift;
    return r;
}
inline I4 lessInt(I4 a, I4 b)
{
    I4 r;
    for (int i = 0; i < 4; ++i)
        r.v[i] = a.v[i] < b.v[i] ? -1 : 0;
    return r;
}
inline I4 equal(F4 a, F4 b)
{
    I4 r;
    for (int i = 0; i < 4; ++i)
        r.v[i] = a.v[i] == b.v[i] ? -1 : 0;
    return r;
}
template <typename V> V swapPairs(V x)
{
    return V{{x.v[1], x.v[0], x.v[3], x.v[2]}};
}
template <typename V> V swapHalves(V x)
{
    return V{{x.v[2], x.v[3], x.v[0], x.v[1]}};
}
inline F4 splat(float x)
{
    return F4{{x, x, x, x}};
}
inline I4 splatInt(int32_t x)
{
    return I4{{x, x, x, x}};
}
inline I4 laneIndices()
{
    return I4{{0, 1, 2, 3}};
}
inline I4 selectInt(I4 mask, I4 a, I4 b)
{
    I4 r;
    for (int i = 0; i < 4; ++i)
        r.v[i] = mask.v[i] ? a.v[i] : b.v[i];
    return r;
}
inline F4 select(I4 mask, F4 a, F4 b)
{
    F4 r;
    for (int i = 0; i < 4; ++i)
        r.v[i] = mask.v[i] ? a.v[i] : b.v[i];
    return r;
}
#endif
inline F4 min(F4 a, F4 b)
{
    return select(a < b, a, b);
}
inline I4 minInt(I4 a, I4 b)
{
    return selectInt(lessInt(a, b), a, b);
}
// Every lane the least of the four (of lanes that hold no NaN).
inline F4 horizontalMin(F4 x)
{
    x = min(x, swapPairs(x));
    return min(x, swapHalves(x));
}
inline I4 horizontalMinInt(I4 x)
{
    x = minInt(x, swapPairs(x));
    return minInt(x, swapHalves(x));
}
inline F4 clamp01(F4 t)
{
    return select(t > splat(0.0f), select(t < splat(1.0f), t, splat(1.0f)), splat(0.0f));
}
} // namespace lanes

// A few triangles, set up once and then asked many times which is nearest to a point.
class NearestTriangle
{
public:
    using Triangle = std::array<glm::vec3, 3>;

    void assign(const Triangle* triangles, size_t count)
    {
        count_ = count;
        groups_.resize((count + 3) / 4);
        for (size_t i = 0; i < groups_.size() * 4; ++i)
        {
            // Spare lanes repeat the last triangle: a tie goes to the lower index, so they never win.
            const Triangle& t = triangles[i < count ? i : count - 1];
            setLane(groups_[i / 4], int(i % 4), t[0], t[1], t[2]);
        }
    }
    size_t size() const { return count_; }

    // The least squared distance from p to the triangles, and in `index` the first triangle at
    // that distance; with no triangles, infinity and 0.
    float nearest(const glm::vec3& p, uint32_t& index) const
    {
        using namespace lanes;
        F4 best = splat(INFINITY);
        I4 best_group = splatInt(0);
        const F4 px = splat(p.x), py = splat(p.y), pz = splat(p.z);
        for (size_t g = 0; g < groups_.size(); ++g)
        {
            const F4 d = distanceSquared(groups_[g], px, py, pz);
            const I4 closer = d < best; // strictly: the earlier group keeps a tie
            best = select(closer, d, best);
            best_group = selectInt(closer, splatInt(int32_t(g)), best_group);
        }
        // The least distance, then the lowest triangle index among the lanes that have it.
        const F4 least = horizontalMin(best);
        const I4 candidate =
            selectInt(equal(best, least), (best_group << 2) + laneIndices(), splatInt(INT32_MAX));
        const uint32_t at = uint32_t(horizontalMinInt(candidate)[0]);
        index = at < count_ ? at : 0; // (no lane holds NaN: d < best is false for it)
        return least[0];
    }

    // The least squared distance from p to the triangles.
    float nearest(const glm::vec3& p) const
    {
        using namespace lanes;
        F4 best = splat(INFINITY);
        const F4 px = splat(p.x), py = splat(p.y), pz = splat(p.z);
        for (size_t g = 0; g < groups_.size(); ++g)
            best = min(distanceSquared(groups_[g], px, py, pz), best);
        return horizontalMin(best)[0];
    }

private:
    struct Group
    {
        lanes::F4 ax, ay, az;       // corner a
        lanes::F4 e0x, e0y, e0z;    // b - a
        lanes::F4 e1x, e1y, e1z;    // c - a
        lanes::F4 e2x, e2y, e2z;    // c - b
        lanes::F4 nx, ny, nz;       // unit normal: (b - a) x (c - a) over its length
        lanes::F4 d00, d01, d11;    // e0.e0, e0.e1, e1.e1
        lanes::F4 nn;               // d00 d11 - d01^2 (|ab x ac|^2), -1 when too thin for the inside test
        lanes::F4 inv0, inv1, inv2; // 1 / |e|^2 per edge, 0 for an edge of length 0
    };

    static void setLane(Group& g, int i, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c)
    {
        const glm::vec3 e0 = b - a, e1 = c - a, e2 = c - b;
        const glm::vec3 n(e0.y * e1.z - e0.z * e1.y, e0.z * e1.x - e0.x * e1.z, e0.x * e1.y - e0.y * e1.x);
        const float d00 = e0.x * e0.x + e0.y * e0.y + e0.z * e0.z;
        const float d11 = e1.x * e1.x + e1.y * e1.y + e1.z * e1.z;
        const float d22 = e2.x * e2.x + e2.y * e2.y + e2.z * e2.z;
        const float d01 = e0.x * e1.x + e0.y * e1.y + e0.z * e1.z;
        const float nn = d00 * d11 - d01 * d01;
        // The unit normal keeps the plane distance in range: through the raw cross product, v.n
        // grows as the cube of the triangle's size and its square as the sixth power (0 for a
        // triangle 3e-8 across, infinity for one 1e9 across; a review, 2026-12-17).
        const double n_length =
            std::sqrt(double(n.x) * double(n.x) + double(n.y) * double(n.y) + double(n.z) * double(n.z));
        // nn itself overflows from about 4e9 across: then the inside test would pass points beyond
        // the far edge (a review).
        const bool thick = nn > 1e-6f * d00 * d11 && std::isfinite(nn) && n_length > 0.0 &&
                           std::isfinite(float(1.0 / n_length));
        g.ax[i] = a.x, g.ay[i] = a.y, g.az[i] = a.z;
        g.e0x[i] = e0.x, g.e0y[i] = e0.y, g.e0z[i] = e0.z;
        g.e1x[i] = e1.x, g.e1y[i] = e1.y, g.e1z[i] = e1.z;
        g.e2x[i] = e2.x, g.e2y[i] = e2.y, g.e2z[i] = e2.z;
        const float unit = thick ? float(1.0 / n_length) : 0.0f;
        g.nx[i] = n.x * unit, g.ny[i] = n.y * unit, g.nz[i] = n.z * unit;
        g.d00[i] = d00, g.d01[i] = d01, g.d11[i] = d11;
        g.nn[i] = thick ? nn : -1.0f; // s + t <= -1 fails: s and t must be >= 0
        g.inv0[i] = d00 > 0.0f ? 1.0f / d00 : 0.0f;
        g.inv1[i] = d11 > 0.0f ? 1.0f / d11 : 0.0f;
        g.inv2[i] = d22 > 0.0f ? 1.0f / d22 : 0.0f;
    }

    static lanes::F4 distanceSquared(const Group& g, lanes::F4 px, lanes::F4 py, lanes::F4 pz)
    {
        using namespace lanes;
        const F4 zero = splat(0.0f);
        const F4 vx = px - g.ax, vy = py - g.ay, vz = pz - g.az;
        const F4 d20 = vx * g.e0x + vy * g.e0y + vz * g.e0z;
        const F4 d21 = vx * g.e1x + vy * g.e1y + vz * g.e1z;
        // Inside: both barycentric numerators and their complement non-negative (over |n|^2).
        const F4 s = g.d11 * d20 - g.d01 * d21, t = g.d00 * d21 - g.d01 * d20;
        const I4 inside = (s >= zero) & (t >= zero) & (s + t <= g.nn);
        const F4 vn = vx * g.nx + vy * g.ny + vz * g.nz;
        const F4 plane = vn * vn;
        // Edge a-b.
        F4 u = clamp01(d20 * g.inv0);
        F4 qx = vx - u * g.e0x, qy = vy - u * g.e0y, qz = vz - u * g.e0z;
        F4 edge = qx * qx + qy * qy + qz * qz;
        // Edge a-c.
        u = clamp01(d21 * g.inv1);
        qx = vx - u * g.e1x, qy = vy - u * g.e1y, qz = vz - u * g.e1z;
        edge = min(edge, qx * qx + qy * qy + qz * qz);
        // Edge b-c, from b.
        const F4 wx = vx - g.e0x, wy = vy - g.e0y, wz = vz - g.e0z;
        u = clamp01((wx * g.e2x + wy * g.e2y + wz * g.e2z) * g.inv2);
        qx = wx - u * g.e2x, qy = wy - u * g.e2y, qz = wz - u * g.e2z;
        edge = min(edge, qx * qx + qy * qy + qz * qz);
        return select(inside, plane, edge);
    }

    std::vector<Group> groups_;
    size_t count_ = 0;
};

} // namespace WAVELOD_LANES_NAMESPACE
using WAVELOD_LANES_NAMESPACE::NearestTriangle;
} // namespace wavelod

#undef WAVELOD_LANES_NAMESPACE
#undef WAVELOD_VECTOR_LANES
