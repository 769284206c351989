// 1->4 subdivision connectivity and the averaging step (the paper's section 3.2; the butterfly
// stencil of Dyn, Levin and Gregory 1990, "A butterfly subdivision scheme for surface
// interpolation with tension control").
#include "subdivision.h"

#include "wavelod/format.h"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace wavelod::detail
{

namespace
{

struct SideRef
{
    uint64_t key; // (min << 32) | max
    uint32_t face;
    uint8_t side;
};

Vec3 sub(Vec3 a, Vec3 b)
{
    return {a.x - b.x, a.y - b.y, a.z - b.z};
}

Vec3 cross(Vec3 a, Vec3 b)
{
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}

float length(Vec3 a)
{
    return std::sqrt(a.x * a.x + a.y * a.y + a.z * a.z);
}

void attach(Edge& e, uint32_t face, uint8_t side)
{
    const int slot = e.face[0] == kNone ? 0 : 1;
    e.face[slot] = face;
    e.side[slot] = side;
}

Edge makeEdge(uint32_t a, uint32_t b, uint8_t crease)
{
    Edge e{};
    e.a = a;
    e.b = b;
    e.face[0] = e.face[1] = kNone;
    e.crease = crease;
    return e;
}

// The vertex of face f opposite its side s.
uint32_t opposite(const Level& level, uint32_t f, uint8_t s)
{
    return level.faces[size_t(f) * 3 + (s + 2u) % 3u];
}

// Across side s of face f: the vertex opposite that side in the neighbouring face, or kNone when
// the side is a boundary or a crease (the stencil must not reach across a crease: it would pull the
// vertex off the flat side).
uint32_t wing(const Level& level, uint32_t f, uint32_t s)
{
    const Edge& e = level.edges[level.face_edges[size_t(f) * 3 + s]];
    if (e.crease || e.face[1] == kNone)
        return kNone;
    const int other = e.face[0] == f && e.side[0] == s ? 1 : 0;
    return opposite(level, e.face[other], e.side[other]);
}

} // namespace

bool buildBaseLevel(Level& level, uint32_t vertex_count)
{
    const size_t faces = level.triangleCount();
    level.first_vertex = 0;
    level.vertex_count = vertex_count;
    Vector<SideRef> sides(faces * 3);
    for (size_t f = 0; f < faces; ++f)
    {
        const uint32_t* v = &level.faces[f * 3];
        if (v[0] >= vertex_count || v[1] >= vertex_count || v[2] >= vertex_count || v[0] == v[1] ||
            v[1] == v[2] || v[2] == v[0])
            return false;
        for (uint8_t k = 0; k < 3; ++k)
        {
            const uint32_t a = v[k], b = v[(k + 1) % 3];
            sides[f * 3 + k] = {(uint64_t(std::min(a, b)) << 32) | std::max(a, b), uint32_t(f), k};
        }
    }
    std::sort(
        sides.begin(), sides.end(),
        [](const SideRef& x, const SideRef& y) {
            return x.key != y.key ? x.key < y.key : x.face != y.face ? x.face < y.face : x.side < y.side;
        });

    level.edges.clear();
    level.face_edges.assign(faces * 3, kNone);
    for (size_t i = 0; i < sides.size();)
    {
        size_t j = i;
        while (j < sides.size() && sides[j].key == sides[i].key)
            ++j;
        // More than two faces on one pair (non-manifold): edges of two faces each, in face order.
        for (size_t k = i; k < j; k += 2)
        {
            const uint32_t id = uint32_t(level.edges.size());
            Edge e = makeEdge(uint32_t(sides[i].key >> 32), uint32_t(sides[i].key), 0);
            e.shared = j - i > 2 ? 1 : 0;
            for (size_t m = k; m < std::min(j, k + 2); ++m)
            {
                attach(e, sides[m].face, sides[m].side);
                level.face_edges[size_t(sides[m].face) * 3 + sides[m].side] = id;
            }
            level.edges.push_back(e);
        }
        i = j;
    }
    return true;
}

void subdivideLevel(const Level& coarse, Level& fine, bool with_edges)
{
    const size_t faces = coarse.triangleCount();
    const uint32_t edge_count = uint32_t(coarse.edges.size());
    const uint32_t first = coarse.vertex_count;
    fine.first_vertex = first;
    fine.vertex_count = first + edge_count;
    fine.faces.resize(faces * 12);
    fine.face_edges.clear();
    fine.edges.clear();

    for (size_t f = 0; f < faces; ++f)
    {
        const uint32_t* v = &coarse.faces[f * 3];
        const uint32_t* e = &coarse.face_edges[f * 3];
        const uint32_t m0 = first + e[0], m1 = first + e[1], m2 = first + e[2];
        const uint32_t children[12] = {v[0], m0, m2, m0, v[1], m1, m2, m1, v[2], m0, m1, m2};
        std::copy(children, children + 12, &fine.faces[f * 12]);
    }
    if (!with_edges)
        return;

    fine.edges.resize(size_t(edge_count) * 2 + faces * 3);
    fine.face_edges.resize(faces * 12);
    for (uint32_t e = 0; e < edge_count; ++e)
    {
        const Edge& c = coarse.edges[e];
        fine.edges[size_t(e) * 2] = makeEdge(c.a, first + e, c.crease);
        fine.edges[size_t(e) * 2 + 1] = makeEdge(first + e, c.b, c.crease);
    }
    // The half of coarse edge e that ends at vertex x.
    auto half = [&](uint32_t e, uint32_t x)
    {
        return coarse.edges[e].a == x ? e * 2 : e * 2 + 1;
    };
    for (size_t f = 0; f < faces; ++f)
    {
        const uint32_t* v = &coarse.faces[f * 3];
        const uint32_t* e = &coarse.face_edges[f * 3];
        const uint32_t m0 = first + e[0], m1 = first + e[1], m2 = first + e[2];
        const uint32_t inner = edge_count * 2 + uint32_t(f) * 3;
        fine.edges[inner + 0] = makeEdge(m0, m1, 0);
        fine.edges[inner + 1] = makeEdge(m1, m2, 0);
        fine.edges[inner + 2] = makeEdge(m2, m0, 0);
        const uint32_t sides[12] = {half(e[0], v[0]), inner + 2, half(e[2], v[0]), half(e[0], v[1]),
                                    half(e[1], v[1]), inner + 0, inner + 1,        half(e[1], v[2]),
                                    half(e[2], v[2]), inner + 0, inner + 1,        inner + 2};
        for (uint32_t k = 0; k < 12; ++k)
        {
            const uint32_t child = uint32_t(f) * 4 + k / 3;
            fine.face_edges[f * 12 + k] = sides[k];
            attach(fine.edges[sides[k]], child, uint8_t(k % 3));
        }
    }
}

namespace
{

bool isCurve(const Edge& e)
{
    return (e.crease || e.face[1] == kNone) && !e.shared;
}

// Vertex x's neighbour along its curve other than y, or kNone.
uint32_t beyond(const uint32_t* neighbours, uint32_t x, uint32_t y)
{
    const uint32_t n0 = neighbours[size_t(x) * 2], n1 = neighbours[size_t(x) * 2 + 1];
    if (n0 == kNone || n1 == kNone)
        return kNone;
    return n0 == y ? n1 : n1 == y ? n0 : kNone;
}

} // namespace

void findCurveNeighbours(const Level& level, Vector<uint32_t>& neighbours)
{
    // A third curve edge at a vertex makes it a corner: both entries kCorner, then kNone.
    constexpr uint32_t kCorner = kNone - 1;
    neighbours.assign(size_t(level.vertex_count) * 2, kNone);
    for (const Edge& e : level.edges)
    {
        if (!isCurve(e))
            continue;
        const uint32_t ends[2] = {e.a, e.b};
        for (int k = 0; k < 2; ++k)
        {
            uint32_t* slot = &neighbours[size_t(ends[k]) * 2];
            const uint32_t other = ends[1 - k];
            if (slot[0] == kNone)
                slot[0] = other;
            else if (slot[1] == kNone && slot[0] != kCorner)
                slot[1] = other;
            else
                slot[0] = slot[1] = kCorner;
        }
    }
    for (uint32_t& n : neighbours)
        if (n == kCorner)
            n = kNone;
    for (size_t v = 0; v < level.vertex_count; ++v)
        if (neighbours[v * 2 + 1] == kNone)
            neighbours[v * 2] = kNone; // one curve edge: the end of a curve
}

Vec3 predictVertex(const Level& level, const Vec3* p, uint32_t edge, bool butterfly,
                   const uint32_t* curve_neighbours)
{
    const Edge& e = level.edges[edge];
    const Vec3 a = p[e.a], b = p[e.b];
    const Vec3 mid{(a.x + b.x) * 0.5f, (a.y + b.y) * 0.5f, (a.z + b.z) * 0.5f};
    if (curve_neighbours && isCurve(e))
    {
        // The curve's four-point rule; at an end of the curve (a corner, or where it stops), the
        // quadratic through the end, the other end and the vertex beyond it: 3/8, 3/4, -1/8.
        const uint32_t before = beyond(curve_neighbours, e.a, e.b),
                       after = beyond(curve_neighbours, e.b, e.a);
        if (before != kNone && after != kNone)
        {
            const Vec3 c = p[before], d = p[after];
            return {mid.x + (mid.x - (c.x + d.x) * 0.5f) * 0.125f,
                    mid.y + (mid.y - (c.y + d.y) * 0.5f) * 0.125f,
                    mid.z + (mid.z - (c.z + d.z) * 0.5f) * 0.125f};
        }
        if (before == kNone && after == kNone)
            return mid;
        const Vec3 end = after != kNone ? a : b, next = after != kNone ? b : a;
        const Vec3 far = p[after != kNone ? after : before];
        return {(end.x * 0.375f + next.x * 0.75f) - far.x * 0.125f,
                (end.y * 0.375f + next.y * 0.75f) - far.y * 0.125f,
                (end.z * 0.375f + next.z * 0.75f) - far.z * 0.125f};
    }
    if (!butterfly || e.crease || e.face[1] == kNone)
        return mid;
    const uint32_t f0 = e.face[0], f1 = e.face[1];
    const uint32_t s0 = e.side[0], s1 = e.side[1];
    const uint32_t w[4] = {wing(level, f0, (s0 + 1) % 3), wing(level, f0, (s0 + 2) % 3),
                           wing(level, f1, (s1 + 1) % 3), wing(level, f1, (s1 + 2) % 3)};
    if (w[0] == kNone || w[1] == kNone || w[2] == kNone || w[3] == kNone)
        return mid;
    const Vec3 c = p[opposite(level, f0, uint8_t(s0))], d = p[opposite(level, f1, uint8_t(s1))];
    const Vec3 w0 = p[w[0]], w1 = p[w[1]], w2 = p[w[2]], w3 = p[w[3]];
    return {mid.x + (c.x + d.x) * 0.125f - (w0.x + w1.x + w2.x + w3.x) * 0.0625f,
            mid.y + (c.y + d.y) * 0.125f - (w0.y + w1.y + w2.y + w3.y) * 0.0625f,
            mid.z + (c.z + d.z) * 0.125f - (w0.z + w1.z + w2.z + w3.z) * 0.0625f};
}

Vec3 edgeNormal(const Level& level, const Vec3* p, uint32_t edge)
{
    const Edge& e = level.edges[edge];
    Vec3 sum{0.0f, 0.0f, 0.0f};
    for (int i = 0; i < 2; ++i)
    {
        if (e.face[i] == kNone)
            continue;
        const uint32_t* v = &level.faces[size_t(e.face[i]) * 3];
        const Vec3 n = cross(sub(p[v[1]], p[v[0]]), sub(p[v[2]], p[v[0]]));
        const float len = length(n);
        if (len > 0.0f)
            sum = {sum.x + n.x / len, sum.y + n.y / len, sum.z + n.z / len};
    }
    const float len = length(sum);
    return len > 0.0f ? Vec3{sum.x / len, sum.y / len, sum.z / len} : Vec3{0.0f, 0.0f, 0.0f};
}

namespace
{

// A new vertex's displacement d from the midpoint of its edge (a, b), as both bounds take it.
Vec3 offsetFromMidpoint(Vec3 m, Vec3 a, Vec3 b)
{
    return {m.x - (a.x + b.x) * 0.5f, m.y - (a.y + b.y) * 0.5f, m.z - (a.z + b.z) * 0.5f};
}

void closeErrorBounds(const Level* levels, size_t count, float* bounds)
{
    // Dependency closure, finest first so that it carries all the way up: the vertex on an edge of
    // level j (j >= 1) needs that edge's faces to exist, that is the three edge vertices of each
    // face's parent (level j-1) to be active; those take at least its bound.
    for (size_t j = count - 1; j-- > 1;)
    {
        const Level& level = levels[j];
        const Level& parent = levels[j - 1];
        for (size_t e = 0; e < level.edges.size(); ++e)
        {
            const float b = bounds[level.vertex_count + e];
            for (uint32_t face : level.edges[e].face)
            {
                if (face == kNone)
                    continue;
                const uint32_t* mids = &parent.face_edges[size_t(face >> 2) * 3];
                for (int k = 0; k < 3; ++k)
                {
                    float& needed = bounds[level.first_vertex + mids[k]];
                    needed = std::max(needed, b);
                }
            }
        }
    }
}

// Face f of level j drawn with the edge vertices of S active (S not all three, emitFace's crack
// fix): over f's parameters w (barycentric, w_0 + w_1 + w_2 = 1) the surface is
//   T_S(w) = flat(w) + sum over k in S of h_k(w) d_k,   d_k = p(m_k) - midpoint of side k,
// flat(w) the triangle f itself and h_k the hat function of m_k in the triangulation drawn:
//   S = {k}:        2 min(w_k, w_k+1)                 (split along the median m_k v_k+2)
//   S = {k, k+1}:   the corner triangle (m_k, v_k+1, m_k+1) where 2 w_k+1 >= 1: h_k = 2 w_k,
//                   h_k+1 = 2 w_k+2; below it the quad (v_k, m_k, m_k+1, v_k+2), split along
//                   v_k m_k+1 (w_k+1 = w_k+2) or m_k v_k+2 (w_k = w_k+1), as quadSplitsAtCorner says.
// `largest` keeps, per way of drawing f, the largest squared distance from the finest surface
// seen so far: [0] S = {}, [1 + k] S = {k}, [4 + k] S = {k, k+1}.
struct FaceWays
{
    Vec3 corner[3];
    Vec3 d[3];
    bool at_corner[3]; // for S = {k, k+1}: the quad splits along v_k m_k+1
    float largest[7];
};

float squaredLength(float x, float y, float z)
{
    return x * x + y * y + z * z;
}

// One point of the finest surface, q at parameters w of f.
void measure(FaceWays& f, const float w[3], Vec3 q)
{
    const Vec3 *c = f.corner, *d = f.d;
    const float rx = q.x - (c[0].x * w[0] + c[1].x * w[1] + c[2].x * w[2]);
    const float ry = q.y - (c[0].y * w[0] + c[1].y * w[1] + c[2].y * w[2]);
    const float rz = q.z - (c[0].z * w[0] + c[1].z * w[1] + c[2].z * w[2]);
    f.largest[0] = std::max(f.largest[0], squaredLength(rx, ry, rz));
    for (int k = 0; k < 3; ++k)
    {
        const int k1 = (k + 1) % 3, k2 = (k + 2) % 3;
        const float h = 2.0f * std::min(w[k], w[k1]);
        f.largest[1 + k] =
            std::max(f.largest[1 + k], squaredLength(rx - h * d[k].x, ry - h * d[k].y, rz - h * d[k].z));
        float hk, hk1;
        if (2.0f * w[k1] >= 1.0f)
        {
            hk = 2.0f * w[k];
            hk1 = 2.0f * w[k2];
        }
        else if (f.at_corner[k])
        {
            hk = w[k1] >= w[k2] ? 2.0f * (w[k1] - w[k2]) : 0.0f;
            hk1 = 2.0f * std::min(w[k1], w[k2]);
        }
        else
        {
            hk = 2.0f * std::min(w[k], w[k1]);
            hk1 = w[k1] >= w[k] ? 2.0f * (w[k1] - w[k]) : 0.0f;
        }
        f.largest[4 + k] = std::max(f.largest[4 + k], squaredLength(rx - hk * d[k].x - hk1 * d[k1].x,
                                                                    ry - hk * d[k].y - hk1 * d[k1].y,
                                                                    rz - hk * d[k].z - hk1 * d[k1].z));
    }
}

// Measures every way of drawing face f of level j against the finest of levels[0..count): both
// surfaces are piecewise linear over f's parameters, so their distance is largest at a vertex of
// the two triangulations' overlay: a finer vertex inside f, or where a median that a way draws
// crosses an edge of the finest level.
void measureFace(const Level* levels, size_t count, const Vec3* p, size_t j, uint32_t face, FaceWays& ways)
{
    // Parameters as integers over 2^depth, exact: the corners of a face at `depth` below f. Each
    // point is measured once: of two faces with a side in common, one owns it (bit k of `owned`:
    // side k), and measures its middle, or where a median crosses it. f owns its sides, the centre
    // child its three, and a corner child the halves of its parent's sides that its parent owns.
    struct Item
    {
        uint32_t face;
        uint32_t depth;
        uint32_t owned;
        int32_t w[3][3];
    };
    // Per corner child: the sides that halve its parent's (bit k, side k of either), the others
    // shared with the centre child.
    static const uint32_t kHalves[3] = {1u | 4u, 1u | 2u, 2u | 4u};
    const uint32_t depth_max = uint32_t(count - 1 - j);
    const int32_t one = int32_t(1) << depth_max;
    const float unit = 1.0f / float(one);
    Item stack[3 * format::kMaxLevels + 1]; // a face pops one and pushes four: 3 per level below f
    size_t top = 0;
    stack[top++] = {face, 0, 7, {{one, 0, 0}, {0, one, 0}, {0, 0, one}}};
    while (top > 0)
    {
        const Item t = stack[--top];
        const Level& level = levels[j + t.depth];
        const uint32_t* v = &level.faces[size_t(t.face) * 3];
        if (t.depth == depth_max)
        {
            // A finest face: where a median w_k = w_k+1 crosses one of its edges.
            for (int k = 0; k < 3; ++k)
            {
                int32_t s[3];
                for (int c = 0; c < 3; ++c)
                    s[c] = t.w[c][k] - t.w[c][(k + 1) % 3];
                for (int c = 0; c < 3; ++c)
                {
                    const int n = (c + 1) % 3;
                    if (!(t.owned & (1u << c)) || !((s[c] < 0 && s[n] > 0) || (s[c] > 0 && s[n] < 0)))
                        continue;
                    const float a = float(s[c]) / float(s[c] - s[n]);
                    float w[3];
                    for (int i = 0; i < 3; ++i)
                        w[i] = (float(t.w[c][i]) + a * float(t.w[n][i] - t.w[c][i])) * unit;
                    const Vec3 x = p[v[c]], y = p[v[n]];
                    measure(ways, w, {x.x + a * (y.x - x.x), x.y + a * (y.y - x.y), x.z + a * (y.z - x.z)});
                }
            }
            continue;
        }
        const uint32_t first = levels[j + t.depth + 1].first_vertex;
        int32_t m[3][3];
        for (int k = 0; k < 3; ++k)
        {
            float w[3];
            for (int i = 0; i < 3; ++i)
            {
                m[k][i] = (t.w[k][i] + t.w[(k + 1) % 3][i]) / 2; // even: depth < depth_max
                w[i] = float(m[k][i]) * unit;
            }
            if (t.owned & (1u << k))
                measure(ways, w, p[first + level.face_edges[size_t(t.face) * 3 + size_t(k)]]);
        }
        if (t.depth + 1 == depth_max)
        {
            // The finest faces have nothing to measure but median crossings: none unless a median
            // passes through this face (its corners strictly on both sides of it).
            bool crossed = false;
            for (int k = 0; k < 3 && !crossed; ++k)
            {
                int32_t lo = INT32_MAX, hi = INT32_MIN;
                for (int c = 0; c < 3; ++c)
                {
                    const int32_t sc = t.w[c][k] - t.w[c][(k + 1) % 3];
                    lo = std::min(lo, sc);
                    hi = std::max(hi, sc);
                }
                crossed = lo < 0 && hi > 0;
            }
            if (!crossed)
                continue;
        }
        const int32_t(*corner)[3] = t.w;
        const int32_t* children[4][3] = {
            {corner[0], m[0], m[2]}, {m[0], corner[1], m[1]}, {m[2], m[1], corner[2]}, {m[0], m[1], m[2]}};
        for (uint32_t c = 0; c < 4; ++c)
        {
            Item& child = stack[top++];
            child.face = t.face * 4 + c;
            child.depth = t.depth + 1;
            child.owned = c == 3 ? 7u : t.owned & kHalves[c];
            for (int k = 0; k < 3; ++k)
                for (int i = 0; i < 3; ++i)
                    child.w[k][i] = children[c][k][i];
        }
    }
}

} // namespace

void computeErrorBounds(const Level* levels, size_t count, const Vec3* p, float* bounds,
                        Vector<float>& scratch)
{
    const size_t vertices = levels[count - 1].vertex_count;
    std::fill(bounds, bounds + vertices, 0.0f);
    const size_t finest_faces = levels[count - 1].triangleCount();
    scratch.assign(finest_faces * 2, 0.0f);
    float* finer = scratch.data();               // B_j+1 per face of level j+1
    float* here = scratch.data() + finest_faces; // B_j per face of level j
    for (size_t j = count - 1; j-- > 0;)
    {
        const Level& coarse = levels[j];
        const uint32_t first = coarse.vertex_count;
        for (size_t e = 0; e < coarse.edges.size(); ++e)
            bounds[first + e] = 0.0f;
        for (size_t f = 0; f < coarse.triangleCount(); ++f)
        {
            const uint32_t* e = &coarse.face_edges[f * 3];
            Vec3 d[3]; // m_k - the midpoint of its side
            float largest = 0.0f;
            for (int k = 0; k < 3; ++k)
            {
                const Edge& edge = coarse.edges[e[k]];
                const Vec3 a = p[edge.a], b = p[edge.b], m = p[first + e[k]];
                d[k] = offsetFromMidpoint(m, a, b);
                largest = std::max(largest, length(d[k]));
            }
            float below = 0.0f;
            if (j + 2 < count)
                for (size_t c = 0; c < 4; ++c)
                    below = std::max(below, finer[f * 4 + c]);
            here[f] = largest + below;
            // Partly refined, the face is drawn through its active edge vertices (the crack fix):
            // with m_k active alone, as (v_k, m_k, v_k+2) and (m_k, v_k+1, v_k+2). Against the
            // face split in four, both piecewise linear over the same parameters, the two differ
            // most at a vertex of their overlay: an inactive m (by |d|), or where the new edge
            // from an active m_k to v_k+2 crosses m_k+1 m_k+2, by c_k = |d_k - d_k+1 - d_k+2| / 2.
            // With two active, the quad's diagonal crosses one of those segments at its middle:
            // c of either active vertex, whichever diagonal. (A helper's fuzz found selections
            // 1.04-1.43 times the largest |d| they left out, on such triangles.) The four-way
            // split is within `below` of the finest surface.
            //
            // A vertex's bound need not cover every way the face is drawn, only enough that each
            // way is covered by one of the vertices it leaves out: if all of those project under
            // the tolerance, so does the face. So each way goes to the largest |d| it leaves out.
            // Left out alone, m_j must cover c of the two others (both active); left out with
            // another, the larger of the two covers its own |d| and c of the one active (of the
            // same two); all three left out, the largest covers its own |d|. So m_j's bound is
            // max(|d_j|, c_a, c_b) over the other two, a and b: next to one large displacement a
            // small one takes about half of it (c), not all of it, as with the largest and every
            // c for all three.
            float c[3];
            for (int k = 0; k < 3; ++k)
            {
                const Vec3 &x = d[k], &y = d[(k + 1) % 3], &z = d[(k + 2) % 3];
                c[k] = 0.5f * length(Vec3{x.x - y.x - z.x, x.y - y.y - z.y, x.z - y.z - z.z});
            }
            for (int k = 0; k < 3; ++k)
            {
                const float own = std::max({length(d[k]), c[(k + 1) % 3], c[(k + 2) % 3]});
                bounds[first + e[k]] = std::max(bounds[first + e[k]], own + below);
            }
        }
        std::swap(finer, here);
    }
    closeErrorBounds(levels, count, bounds);
}

void measureErrorBounds(const Level* levels, size_t count, const Vec3* p, float* bounds)
{
    assert(count <= format::kMaxLevels + 1 && "measureFace's stack holds 3 faces per level below the face");
    const size_t vertices = levels[count - 1].vertex_count;
    std::fill(bounds, bounds + vertices, 0.0f);
    for (size_t j = 0; j + 1 < count; ++j)
    {
        const Level& coarse = levels[j];
        const uint32_t first = coarse.vertex_count;
        for (uint32_t f = 0; f < coarse.triangleCount(); ++f)
        {
            FaceWays ways{};
            const uint32_t* v = &coarse.faces[size_t(f) * 3];
            const uint32_t* e = &coarse.face_edges[size_t(f) * 3];
            float size[3];
            for (int k = 0; k < 3; ++k)
            {
                const Vec3 a = p[v[k]], b = p[v[(k + 1) % 3]], m = p[first + e[k]];
                ways.corner[k] = a;
                ways.d[k] = offsetFromMidpoint(m, a, b);
                size[k] = length(ways.d[k]);
            }
            for (int k = 0; k < 3; ++k)
                ways.at_corner[k] = quadSplitsAtCorner(p[v[k]], p[first + e[k]], p[first + e[(k + 1) % 3]],
                                                       p[v[(k + 2) % 3]]);
            measureFace(levels, count, p, j, f, ways);
            // Each way of drawing f must be covered by one of the edge vertices it leaves out: if
            // every vertex left out projects under the tolerance, so does the face. Any of them
            // would do; each way goes to the one with the largest displacement (on a tie, the
            // first in side order), as with the summed bounds, so that no bound here exceeds the
            // summed one.
            auto cover = [&](int k, float squared)
            {
                float& b = bounds[first + e[k]];
                b = std::max(b, std::sqrt(squared));
            };
            const int largest = size[0] >= size[1] && size[0] >= size[2] ? 0 : size[1] >= size[2] ? 1 : 2;
            cover(largest, ways.largest[0]);
            for (int k = 0; k < 3; ++k)
            {
                const int a = (k + 1) % 3, b = (k + 2) % 3;
                cover(size[a] >= size[b] ? a : b, ways.largest[1 + k]); // S = {k}
                cover(b, ways.largest[4 + k]);                          // S = {k, k+1}
            }
        }
    }
    closeErrorBounds(levels, count, bounds);
}

} // namespace wavelod::detail
