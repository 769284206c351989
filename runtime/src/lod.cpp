// Level of detail over the regular mesh: selection (by a triangle budget, or per frame from the
// camera) and the crack-free triangulation of the selection (the paper's section 3.3, with the
// intermediate-vertex fix of its reference [21]).
//
// A vertex v of level j sits on an edge e of level j-1; it may be active only when both faces of e
// exist, and a face of level j-1 exists when its parent's three edge vertices are active (base
// faces always exist). So activating v may force coarser vertices first: closure goes upwards,
// never down. A face whose three edge vertices are active is replaced by its four children; with
// one or two active it is cut through them: one active vertex m on side (a, b) of face (a, b, c)
// gives (a, m, c) and (m, b, c); two, on sides (a, b) and (b, c), give the corner (m_ab, b, m_bc)
// and the quad (a, m_ab, m_bc, c) cut along its shorter diagonal.
//
// Every edge vertex is seen the same way by both of its faces, so neighbours always agree.
#include "asset_data.h"
#include "lod_internal.h"

#include <algorithm>
#include <cassert>
#include <cfloat>
#include <cmath>
#include <cstdio>
#include <cstring>

namespace wavelod
{

using detail::Edge;
using detail::kNone;
using detail::Level;
using detail::Vec3;

namespace
{

float distance(Vec3 a, Vec3 b)
{
    const float x = a.x - b.x, y = a.y - b.y, z = a.z - b.z;
    return std::sqrt(x * x + y * y + z * z);
}

} // namespace

namespace detail
{

size_t faceBoundOffset(size_t base_triangles, uint32_t level)
{
    return base_triangles * (((size_t(1) << (2 * level)) - 1) / 3);
}

void reserveLodData(Asset& asset)
{
    const size_t vertices = asset.total_vertex_count;
    const size_t patches = asset.header.base_triangle_count;
    asset.radius.reserve(vertices);
    asset.normals.reserve(vertices);
    asset.morph_origin.reserve(vertices);
    asset.vertex_level.reserve(vertices);
    asset.unused.reserve(vertices);
    asset.by_error.reserve(vertices);
    asset.error_buckets.reserve(65537);
    asset.patch_center.reserve(patches);
    asset.patch_radius.reserve(patches);
    asset.face_bounds.reserve(faceBoundOffset(patches, asset.level_limit));
}

void markUnused(Asset& asset)
{
    asset.unused.assign(asset.levels.back().vertex_count, 0);
    asset.unused_count = 0;
    for (size_t j = 1; j < asset.levels.size(); ++j)
    {
        const Level& coarse = asset.levels[j - 1];
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            const Edge& edge = coarse.edges[e];
            bool unused = edge.shared != 0;
            // A vertex of level j >= 2 needs the edge vertices of its faces' parents.
            if (j >= 2)
                for (uint32_t f : edge.face)
                    if (f != kNone)
                        for (int k = 0; k < 3; ++k)
                            unused =
                                unused ||
                                asset.unused[coarse.first_vertex +
                                             asset.levels[j - 2].face_edges[size_t(f >> 2) * 3 + size_t(k)]];
            if (unused)
            {
                const uint32_t v = coarse.vertex_count + uint32_t(e);
                asset.unused[v] = 1;
                asset.errors[v] = 0.0f;
                ++asset.unused_count;
            }
        }
    }
}

void computeLodData(Asset& asset)
{
    const uint32_t vertices = asset.levels.back().vertex_count;
    const Vec3* p = asset.positions.data();

    asset.radius.assign(vertices, 0.0f);
    for (size_t j = 1; j < asset.levels.size(); ++j)
    {
        const Level& coarse = asset.levels[j - 1];
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            // The farthest corner of the edge's faces: its two ends, and each face's third corner.
            const uint32_t v = coarse.vertex_count + uint32_t(e);
            const Edge& edge = coarse.edges[e];
            float r = std::max(distance(p[v], p[edge.a]), distance(p[v], p[edge.b]));
            for (int i = 0; i < 2; ++i)
                if (edge.face[i] != kNone)
                    r = std::max(
                        r,
                        distance(p[v], p[coarse.faces[size_t(edge.face[i]) * 3 + (edge.side[i] + 2u) % 3u]]));
            asset.radius[v] = r;
        }
    }
    // Nested regions: a vertex's region holds the regions of the vertices that need it (the error
    // bounds already grow that way), finest first so that it carries all the way up. Then a wanted
    // vertex's dependencies are wanted too, for any camera: the selection is the set of wanted
    // vertices, whatever order finds them (the incremental update relies on it). The margin keeps
    // rounding in the tests from breaking the order.
    for (size_t j = asset.levels.size(); j-- > 2;)
    {
        const Level& level = asset.levels[j - 1];
        const Level& parent = asset.levels[j - 2];
        for (size_t e = 0; e < level.edges.size(); ++e)
        {
            const uint32_t v = level.vertex_count + uint32_t(e);
            const float reach = asset.radius[v] + asset.errors[v];
            for (uint32_t face : level.edges[e].face)
            {
                if (face == kNone)
                    continue;
                const uint32_t* mids = &parent.face_edges[size_t(face >> 2) * 3];
                for (int k = 0; k < 3; ++k)
                {
                    const uint32_t d = level.first_vertex + mids[k];
                    const float magnitude =
                        std::max({std::fabs(p[d].x), std::fabs(p[d].y), std::fabs(p[d].z)});
                    const float needed =
                        (distance(p[d], p[v]) + reach) * 1.0001f + magnitude * 1e-6f - asset.errors[d];
                    asset.radius[d] = std::max(asset.radius[d], needed);
                }
            }
        }
    }

    asset.normals.assign(vertices, Vec3{0.0f, 0.0f, 0.0f});
    const Level& finest = asset.levels.back();
    for (size_t f = 0; f < finest.triangleCount(); ++f)
    {
        const uint32_t* t = &finest.faces[f * 3];
        const Vec3 a = p[t[0]], b = p[t[1]], c = p[t[2]];
        const Vec3 u{b.x - a.x, b.y - a.y, b.z - a.z}, w{c.x - a.x, c.y - a.y, c.z - a.z};
        const Vec3 n{u.y * w.z - u.z * w.y, u.z * w.x - u.x * w.z, u.x * w.y - u.y * w.x};
        for (int k = 0; k < 3; ++k)
        {
            Vec3& s = asset.normals[t[k]];
            s = {s.x + n.x, s.y + n.y, s.z + n.z};
        }
    }
    for (Vec3& n : asset.normals)
    {
        // Scaled by the largest component first, so that the squares cannot overflow; a sum that
        // did (a hostile asset's huge triangles), or no area at all, gives +z.
        const float m = std::max({std::fabs(n.x), std::fabs(n.y), std::fabs(n.z)});
        if (!(m > 0.0f) || !std::isfinite(m))
        {
            n = {0.0f, 0.0f, 1.0f};
            continue;
        }
        const Vec3 s{n.x / m, n.y / m, n.z / m};
        const float len = std::sqrt(s.x * s.x + s.y * s.y + s.z * s.z);
        n = {s.x / len, s.y / len, s.z / len};
    }

    asset.morph_origin.assign(p, p + vertices);
    for (size_t j = 1; j < asset.levels.size(); ++j)
    {
        const Level& coarse = asset.levels[j - 1];
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            const Vec3 a = p[coarse.edges[e].a], b = p[coarse.edges[e].b];
            asset.morph_origin[coarse.vertex_count + e] = {(a.x + b.x) * 0.5f, (a.y + b.y) * 0.5f,
                                                           (a.z + b.z) * 0.5f};
        }
    }

    asset.vertex_level.assign(vertices, 0);
    for (uint32_t j = 1; j < asset.levels.size(); ++j)
        std::fill(asset.vertex_level.begin() + asset.levels[j].first_vertex,
                  asset.vertex_level.begin() + asset.levels[j].vertex_count, uint8_t(j));

    // Patch spheres: centred on the base triangle's centroid, reaching every vertex region.
    const Level& base = asset.levels[0];
    const size_t patches = base.triangleCount();
    asset.patch_center.resize(patches);
    asset.patch_radius.assign(patches, 0.0f);
    for (size_t f = 0; f < patches; ++f)
    {
        const Vec3 a = p[base.faces[f * 3]], b = p[base.faces[f * 3 + 1]], c = p[base.faces[f * 3 + 2]];
        asset.patch_center[f] = {(a.x + b.x + c.x) / 3.0f, (a.y + b.y + c.y) / 3.0f,
                                 (a.z + b.z + c.z) / 3.0f};
        for (const Vec3& x : {a, b, c})
            asset.patch_radius[f] = std::max(asset.patch_radius[f], distance(asset.patch_center[f], x));
    }
    for (size_t j = 1; j < asset.levels.size(); ++j)
    {
        const Level& coarse = asset.levels[j - 1];
        const int shift = int(2 * (j - 1));
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            const uint32_t v = coarse.vertex_count + uint32_t(e);
            const uint32_t* f = coarse.edges[e].face;
            for (int i = 0; i < 2; ++i)
                // Inside a patch both faces are the same patch's: one reach for both.
                if (f[i] != kNone && (i == 0 || f[0] == kNone || (f[1] >> shift) != (f[0] >> shift)))
                {
                    const uint32_t patch = f[i] >> shift;
                    asset.patch_radius[patch] =
                        std::max(asset.patch_radius[patch], distance(asset.patch_center[patch], p[v]) +
                                                                asset.radius[v] + asset.errors[v]);
                }
        }
    }

    // Face bounds. The reach is a little more than the farthest region's, so that rounding in the
    // test can only let a face through, never turn away one with a wanted edge vertex.
    asset.face_bounds.resize(faceBoundOffset(patches, uint32_t(asset.levels.size() - 1)));
    for (uint32_t j = 0; j + 1 < asset.levels.size(); ++j)
    {
        const Level& level = asset.levels[j];
        const uint32_t first_mid = asset.levels[j + 1].first_vertex;
        Asset::FaceBound* bounds = asset.face_bounds.data() + faceBoundOffset(patches, j);
        for (size_t f = 0; f < level.triangleCount(); ++f)
        {
            uint32_t m[3];
            for (int k = 0; k < 3; ++k)
                m[k] = first_mid + level.face_edges[f * 3 + size_t(k)];
            const Vec3 c{(p[m[0]].x + p[m[1]].x + p[m[2]].x) / 3.0f,
                         (p[m[0]].y + p[m[1]].y + p[m[2]].y) / 3.0f,
                         (p[m[0]].z + p[m[1]].z + p[m[2]].z) / 3.0f};
            float reach = 0.0f, error = 0.0f, magnitude = 0.0f;
            for (uint32_t v : m)
            {
                reach = std::max(reach, distance(c, p[v]) + asset.radius[v] + asset.errors[v]);
                error = std::max(error, asset.errors[v]);
            }
            for (float x : {c.x, c.y, c.z})
                magnitude = std::max(magnitude, std::fabs(x));
            bounds[f] = {c, reach * 1.0001f + magnitude * 1e-6f, error};
        }
    }
    asset.reach_max = 0.0f;
    for (float r : asset.patch_radius)
        asset.reach_max = std::max(asset.reach_max, r);
    for (const Asset::FaceBound& b : asset.face_bounds)
        asset.reach_max = std::max(asset.reach_max, b.reach);
    // A sphere around the patch spheres (which hold every vertex and its region).
    Vec3 lo{INFINITY, INFINITY, INFINITY}, hi{-INFINITY, -INFINITY, -INFINITY};
    for (const Vec3& c : asset.patch_center)
    {
        lo = {std::min(lo.x, c.x), std::min(lo.y, c.y), std::min(lo.z, c.z)};
        hi = {std::max(hi.x, c.x), std::max(hi.y, c.y), std::max(hi.z, c.z)};
    }
    asset.sphere_center = {(lo.x + hi.x) * 0.5f, (lo.y + hi.y) * 0.5f, (lo.z + hi.z) * 0.5f};
    float radius = 0.0f;
    for (size_t f = 0; f < patches; ++f)
        radius =
            std::max(radius, distance(asset.sphere_center, asset.patch_center[f]) + asset.patch_radius[f]);
    asset.sphere_radius = radius * 1.0001f;

    // Largest error first, ties by vertex id (coarser first): a counting sort on the top 16 bits of
    // the (non-negative) float bounds, 1/128 of an octave apart.
    const uint32_t first = asset.levels[0].vertex_count;
    Vector<uint32_t>& buckets = asset.error_buckets;
    buckets.assign(65537, 0);
    auto key = [&](uint32_t v)
    {
        uint32_t bits;
        std::memcpy(&bits, &asset.errors[v], 4);
        return 65535u - (bits >> 16);
    };
    for (uint32_t v = first; v < vertices; ++v)
        if (!asset.unused[v])
            ++buckets[key(v) + 1];
    for (size_t b = 1; b < buckets.size(); ++b)
        buckets[b] += buckets[b - 1];
    asset.by_error.resize(vertices - first - asset.unused_count);
    for (uint32_t v = first; v < vertices; ++v)
        if (!asset.unused[v])
            asset.by_error[buckets[key(v)]++] = v;
}

// The view frustum of a camera, as the view-dependent selection tests it.
struct Frustum
{
    float plane[5][4]; // left, right, bottom, top, in front of the eye; unit normals
    float row3[4];     // clip w
    float row3_length;
    float scale; // pixels per unit of length at clip w = 1
};

inline bool isFinite(const Frustum& f)
{
    bool finite = std::isfinite(f.row3_length) && std::isfinite(f.scale);
    for (const auto& p : f.plane)
        for (float x : p)
            finite = finite && std::isfinite(x);
    for (float x : f.row3)
        finite = finite && std::isfinite(x);
    return finite;
}

inline Frustum makeFrustum(const Camera& c)
{
    const float* m = c.view_projection;
    float r[4][4];
    for (int i = 0; i < 4; ++i)
        for (int k = 0; k < 4; ++k)
            r[i][k] = m[k * 4 + i];
    Frustum f{};
    for (int k = 0; k < 4; ++k)
    {
        f.plane[0][k] = r[3][k] + r[0][k];
        f.plane[1][k] = r[3][k] - r[0][k];
        f.plane[2][k] = r[3][k] + r[1][k];
        f.plane[3][k] = r[3][k] - r[1][k];
        f.plane[4][k] = r[3][k]; // w > 0: the near plane of either depth convention lies beyond it
        f.row3[k] = r[3][k];
    }
    for (auto& p : f.plane)
    {
        const float len = std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
        if (len > 0.0f)
            for (float& x : p)
                x /= len;
    }
    f.row3_length = std::sqrt(r[3][0] * r[3][0] + r[3][1] * r[3][1] + r[3][2] * r[3][2]);
    const float sx = std::sqrt(r[0][0] * r[0][0] + r[0][1] * r[0][1] + r[0][2] * r[0][2]);
    const float sy = std::sqrt(r[1][0] * r[1][0] + r[1][1] * r[1][1] + r[1][2] * r[1][2]);
    f.scale = std::max(sx * c.viewport_width, sy * c.viewport_height) * 0.5f;
    return f;
}

} // namespace detail

using detail::Frustum;
using detail::isFinite;
using detail::makeFrustum;

struct Lod
{
    const Asset* asset = nullptr;
    // Per vertex of the whole asset (base vertices always kActive). `active` is the selection in
    // force, `next` the one a budget or level selection builds (the view update changes `active`
    // in place, and lists its activations in `next_list`); each has the list of its non-base
    // active vertices, so that a frame costs what it touches, not what the asset holds.
    detail::Vector<uint8_t> active, next;
    detail::Vector<uint32_t> active_list, next_list;
    detail::Vector<uint32_t> decided; // vertices evaluated in this frame (their kDecided bit is set)
    // Faces to visit, one list per level, in the order they come to exist; visiting a level in
    // list order walks its vertex arrays almost in memory order.
    detail::Vector<uint32_t> level_queue[format::kMaxLevels];
    size_t level_done[format::kMaxLevels] = {};
    detail::Vector<uint32_t> stack, pending;
    detail::Vector<uint8_t> patch_dirty;     // per output patch: changed since the last emitPatches
    detail::Vector<uint32_t> patch_inactive; // per output patch: the loaded vertices it needs, not active
    detail::Vector<uint8_t> patch_view;      // per base triangle, this frame: kOutside, kInside or 0
    uint32_t revision_seen = 0;              // Asset::revision when patch_inactive was counted
    uint32_t revision_emitted = 0;           // Asset::revision at the last emitPatches
    bool all_dirty = false;                  // the asset changed: every patch rewritten (finish counts them)
    uint32_t patch_level = 0;                // the level whose faces are the output patches
    uint32_t triangles = 0;                  // of the selection in force
    bool emitted = false;
    bool has_camera = false;
    detail::Vector<float> morph;       // per vertex, the geomorph weight: 0 at the origin, 1 in place
    detail::Vector<uint32_t> morphing; // vertices whose weight is below 1
    Camera camera{};

    // The incremental view-dependent update (selectByView). The camera's motion since the last
    // reset, bounded over the asset's sphere and summed frame by frame, in four kinds (see
    // MotionKind): how far a region's nearest depth may have come closer or gone away, and how far
    // its distance to a frustum plane may have grown or shrunk. A decision made with some slack
    // holds until the motion of its kinds has grown by that slack. Depths are in units of
    // tolerance / projection scale, in which a vertex's error bound is its threshold: so a new
    // tolerance or a zoom is motion too. Plane distances are in each plane's unit (planeWeights):
    // a frame's plane motion is the largest change over weight among the planes.
    struct Expiry
    {
        float at[4]; // per kind: the decisions hold while the motion total is below this
    };
    struct VertexExpiry
    {
        float depth;  // against the motion closer or farther (vertex_kind says which)
        float across; // against plane distances growing or shrinking (vertex_kind says which)
    };
    detail::Vector<Expiry> expiry; // per face with edge vertices (face bound layout): its subtree
    detail::Vector<VertexExpiry> vertex_expiry; // per vertex: until when its last decision holds
    // Per vertex: the kinds of its decision's two slacks in the low 2 bits (kindBits), and the
    // generation (counting resets) the decision belongs to above them: a reset makes every decision
    // stale without touching them.
    detail::Vector<uint8_t> vertex_kind;
    uint8_t generation = 0;              // 0 to kStaleGeneration - 1
    detail::Vector<uint32_t> list_pos;   // per active vertex: its place in active_list
    detail::Vector<uint32_t> candidates; // active vertices found unwanted this frame
    double motion[4] = {};               // per kind, since the last reset
    // Per frustum plane, since the last reset: plane distances (slacks and motion alike) are
    // measured in units of this weight, see planeWeights.
    float plane_weight[5] = {1.0f, 1.0f, 1.0f, 1.0f, 1.0f};
    detail::Frustum frustum{};      // of the last view update
    float depth_unit = 0.0f;        // tolerance / projection scale of the last view update
    bool decide_everything = false; // tests: every view update decides everything
};

namespace
{

constexpr uint8_t kActive = 1;
constexpr uint8_t kPending = 2;
constexpr uint8_t kDecided = 4;
constexpr uint8_t kNew = 8; // view updates: activated in this frame

// What may turn a view decision: an unwanted vertex (by its error) turns wanted only if its region
// comes closer; one outside a frustum plane, only if its distance to that plane grows; a wanted
// one, if it goes farther or its distance to a plane shrinks. A camera that backs straight away
// moves every plane outwards, one that comes straight closer moves them inwards: each kind of
// decision waits only for the motion that can turn it.
enum MotionKind : uint8_t
{
    kCloser = 0,
    kFarther = 1,
    kPlaneRise = 2,
    kPlaneFall = 3,
};

// Generations of view decisions (6 bits); the last one marks none.
constexpr uint8_t kStaleGeneration = 63;

// How long a view decision holds: for how much motion closer or farther (`depth_kind`), and of
// plane distances growing or shrinking (`across_kind`).
struct Slack
{
    float depth;
    float across;
    uint8_t depth_kind;
    uint8_t across_kind;
};

// A decision's two kinds in the 2 bits Lod::vertex_kind keeps them in, and back.
uint8_t kindBits(const Slack& s)
{
    return uint8_t((s.depth_kind == kFarther ? 1 : 0) | (s.across_kind == kPlaneFall ? 2 : 0));
}
MotionKind depthKindOf(uint8_t bits)
{
    return (bits & 1) ? kFarther : kCloser;
}
MotionKind acrossKindOf(uint8_t bits)
{
    return (bits & 2) ? kPlaneFall : kPlaneRise;
}
// Per patch and frame: the frustum planes its sphere straddles (bit i: plane i), the ones its
// vertices must be tested against; kOutside when the sphere lies outside one of them.
constexpr uint8_t kOutside = 0x80;

uint32_t loadedLevels(const Lod& lod)
{
    return lod.asset->levels_loaded;
}

// The level whose faces are the output patches (emitPatches): the base triangles when they are
// many, otherwise the first level with at least kPatchTarget faces, at most the level above the
// finest (so that a patch holds at least 4 triangles, room for the 1 to 3 of a coarser face drawn
// in its first patch). A frame rewrites its changed patches whole: on the 1.1M-triangle bunny's
// 2,000-triangle base, patches as base triangles rewrote 58,800 triangles a frame of the 600-frame
// flythrough (0.58 of 2.0 ms), where the 11,146 of a base at 1% rewrote 14,150.
constexpr uint32_t kPatchTarget = 4096;

uint32_t patchLevelOf(const Asset& a)
{
    uint32_t p = 0;
    while (p + 1 < a.level_limit && (uint64_t(a.header.base_triangle_count) << (2 * p)) < kPatchTarget)
        ++p;
    return p;
}

uint32_t levelOf(const Asset& a, uint32_t v)
{
    return a.vertex_level[v];
}

// The edge of level j-1 that vertex v of level j sits on.
const Edge& edgeOf(const Asset& a, uint32_t v, uint32_t j)
{
    return a.levels[j - 1].edges[v - a.levels[j].first_vertex];
}

// The vertex on side k of face f of level j (a vertex of level j+1).
uint32_t midOf(const Asset& a, uint32_t j, uint32_t f, int k)
{
    return a.levels[j + 1].first_vertex + a.levels[j].face_edges[size_t(f) * 3 + size_t(k)];
}

bool isSplit(const Asset& a, const uint8_t* state, uint32_t j, uint32_t f)
{
    return (state[midOf(a, j, f, 0)] & kActive) && (state[midOf(a, j, f, 1)] & kActive) &&
           (state[midOf(a, j, f, 2)] & kActive);
}

// Calls f(patch) for each output patch (a face of level Lod::patch_level) whose triangles vertex v of
// level j can change: the patches its edge's faces (level j - 1) lie in, or, for a face coarser
// than the patches, every patch of that face's region (its triangles are drawn by the first of
// them while it is not split, and by all of them once it is).
template <typename F> void forPatches(const Lod& lod, uint32_t v, uint32_t j, F&& f)
{
    const Edge& e = edgeOf(*lod.asset, v, j);
    const uint32_t p = lod.patch_level, level = j - 1;
    if (level >= p)
    {
        const int shift = int(2 * (level - p));
        const uint32_t p0 = e.face[0] >> shift;
        f(p0);
        if (e.face[1] != kNone && (e.face[1] >> shift) != p0)
            f(e.face[1] >> shift);
        return;
    }
    const int shift = int(2 * (p - level));
    for (uint32_t face : e.face)
        if (face != kNone)
            for (uint32_t q = face << shift, end = (face + 1) << shift; q < end; ++q)
                f(q);
}

uint32_t trianglesAdded(const Asset& a, uint32_t v, uint32_t j)
{
    return edgeOf(a, v, j).face[1] == kNone ? 1u : 2u;
}

// Counts, per patch, the loaded vertices that are not active (for the emission's fast path).
void countPatches(Lod& lod)
{
    const Asset& a = *lod.asset;
    std::fill(lod.patch_inactive.begin(), lod.patch_inactive.end(), 0u);
    for (uint32_t j = 1; j <= loadedLevels(lod); ++j)
        for (uint32_t v = a.levels[j].first_vertex; v < a.levels[j].vertex_count; ++v)
            if (!(lod.active[v] & kActive))
                forPatches(lod, v, j, [&](uint32_t p) { ++lod.patch_inactive[p]; });
    lod.revision_seen = lod.asset->revision;
    // New or moved vertices (a partial level's, as its chunks arrive) may turn a quad's diagonal
    // (quadSplitsAtCorner) in a patch whose vertices stay as they were: every patch is rewritten.
    std::fill(lod.patch_dirty.begin(), lod.patch_dirty.end(), uint8_t(1));
    lod.all_dirty = true;
}

// The view update visits faces scattered over big arrays and is bound by memory latency, not
// arithmetic (measured with perf: most of its time sat on loads). So it fetches ahead in two
// steps: a face's own records a few places ahead in its level's list, and the records of its edge
// vertices (found through the first) half as far ahead.
void prefetchFaceRecords(const Lod& lod, uint32_t j, uint32_t f)
{
#if defined(__GNUC__) || defined(__clang__)
    const Asset& a = *lod.asset;
    const size_t offset = detail::faceBoundOffset(a.levels[0].triangleCount(), j);
    __builtin_prefetch(&a.levels[j].face_edges[size_t(f) * 3]);
    __builtin_prefetch(&a.face_bounds[offset + f]);
    __builtin_prefetch(&lod.expiry[offset + f]);
    if (j + 2 <= loadedLevels(lod))
        __builtin_prefetch(
            &lod.expiry[detail::faceBoundOffset(a.levels[0].triangleCount(), j + 1) + size_t(f) * 4]);
#else
    (void)lod, (void)j, (void)f;
#endif
}

void prefetchEdgeVertices(const Lod& lod, uint32_t j, uint32_t f)
{
#if defined(__GNUC__) || defined(__clang__)
    const Asset& a = *lod.asset;
    const uint32_t* e = &a.levels[j].face_edges[size_t(f) * 3];
    const uint32_t first = a.levels[j + 1].first_vertex;
    for (int k = 0; k < 3; ++k)
    {
        const uint32_t v = first + e[k];
        __builtin_prefetch(&lod.active[v]);
        __builtin_prefetch(&lod.vertex_expiry[v]);
        __builtin_prefetch(&lod.vertex_kind[v]);
        __builtin_prefetch(&a.errors[v]);
        __builtin_prefetch(&a.positions[v]);
        __builtin_prefetch(&a.radius[v]);
    }
#else
    (void)lod, (void)j, (void)f;
#endif
}

// After vertex v of level j became active: the faces of its edge that are now split queue their
// children for the view-dependent traversal (unless those are the finest loaded faces: no edge
// vertices to decide). A vertex still pending is not active yet, so a face is found split exactly
// once, when its last edge vertex arrives.
void queueSplitChildren(Lod& lod, const uint8_t* state, uint32_t v, uint32_t j)
{
    const Asset& a = *lod.asset;
    if (j >= loadedLevels(lod))
        return;
    for (uint32_t f : edgeOf(a, v, j).face)
        if (f != kNone && isSplit(a, state, j - 1, f))
            for (uint32_t c = 0; c < 4; ++c)
                lod.level_queue[j].push_back(f * 4 + c);
}

// Collects in lod.pending every inactive vertex that v needs (v included), marked kPending, and
// returns the triangles they add: one per face of each one's edge.
uint32_t gather(Lod& lod, uint8_t* state, uint32_t v)
{
    const Asset& a = *lod.asset;
    lod.pending.clear();
    lod.stack.clear();
    if (state[v] & (kActive | kPending))
        return 0;
    state[v] |= kPending;
    lod.pending.push_back(v);
    lod.stack.push_back(v);
    uint32_t added = 0;
    while (!lod.stack.empty())
    {
        const uint32_t x = lod.stack.back();
        lod.stack.pop_back();
        const uint32_t j = levelOf(a, x);
        const Edge& e = edgeOf(a, x, j);
        for (uint32_t f : e.face)
        {
            if (f == kNone)
                continue;
            ++added;
            if (j < 2)
                continue; // faces of the base always exist
            for (int k = 0; k < 3; ++k)
            {
                const uint32_t m = midOf(a, j - 2, f >> 2, k);
                if (!(state[m] & (kActive | kPending)))
                {
                    state[m] |= kPending;
                    lod.pending.push_back(m);
                    lod.stack.push_back(m);
                }
            }
        }
    }
    return added;
}

// Activates in `next` (or, with keep false, drops) what gather collected.
void commit(Lod& lod, uint8_t* state, bool keep)
{
    for (uint32_t v : lod.pending)
    {
        state[v] = uint8_t(state[v] & ~kPending);
        if (keep)
        {
            state[v] |= kActive;
            lod.next_list.push_back(v);
        }
    }
    lod.pending.clear();
}

// A vertex that has just become active starts at its morph origin.
void startMorph(Lod& lod, uint32_t v)
{
    if (lod.morph[v] >= 1.0f)
        lod.morphing.push_back(v);
    lod.morph[v] = 0.0f;
}

// Marks patch p changed since the last emitPatches.
void touchPatch(Lod& lod, LodStats& stats, uint32_t p)
{
    if (!lod.patch_dirty[p])
    {
        lod.patch_dirty[p] = 1;
        ++stats.dirty_patches;
    }
}

// Marks the patches whose triangles change when vertex v of level j turns on or off: those its
// edge's faces lie in, and for a face coarser than the patches, the first patch of its region
// (which draws the face while it is not split), or all of them when the face is split before or
// after (its two other edge vertices active in `before` or in `after`). forPatches gives every
// patch that v's state counts for; most of those keep their triangles.
void touchChangedPatches(Lod& lod, LodStats& stats, uint32_t v, uint32_t j, const uint8_t* before,
                         const uint8_t* after)
{
    const Asset& a = *lod.asset;
    const uint32_t p = lod.patch_level, level = j - 1;
    if (level >= p)
    {
        forPatches(lod, v, j, [&](uint32_t q) { touchPatch(lod, stats, q); });
        return;
    }
    const Edge& e = edgeOf(a, v, j);
    const int shift = int(2 * (p - level));
    for (int i = 0; i < 2; ++i)
    {
        const uint32_t face = e.face[i];
        if (face == kNone)
            continue;
        const int side = e.side[i];
        const uint32_t m1 = midOf(a, level, face, (side + 1) % 3), m2 = midOf(a, level, face, (side + 2) % 3);
        const bool split = ((before[m1] & before[m2]) | (after[m1] & after[m2])) & kActive;
        const uint32_t first = face << shift, end = split ? (face + 1) << shift : first + 1;
        for (uint32_t q = first; q < end; ++q)
            touchPatch(lod, stats, q);
    }
}

// After countPatches found the asset changed, every patch is dirty: the call's statistics say so.
void countAllDirty(Lod& lod, LodStats& stats)
{
    if (lod.all_dirty)
    {
        stats.dirty_patches = uint32_t(lod.patch_dirty.size());
        lod.all_dirty = false;
    }
}

// Makes `next` the selection in force: what changed, the patches it touches, the triangle count.
LodStats finish(Lod& lod)
{
    const Asset& a = *lod.asset;
    if (lod.revision_seen != lod.asset->revision)
        countPatches(lod);
    LodStats stats{};
    for (uint32_t v : lod.active_list)
        if (!(lod.next[v] & kActive))
        {
            ++stats.deactivated;
            forPatches(lod, v, levelOf(a, v), [&](uint32_t p) { ++lod.patch_inactive[p]; });
            touchChangedPatches(lod, stats, v, levelOf(a, v), lod.active.data(), lod.next.data());
        }
    uint64_t triangles = a.levels[0].triangleCount();
    for (uint32_t v : lod.next_list)
    {
        const uint32_t j = levelOf(a, v);
        triangles += trianglesAdded(a, v, j);
        if (!(lod.active[v] & kActive))
        {
            ++stats.activated;
            startMorph(lod, v);
            forPatches(lod, v, j, [&](uint32_t p) { --lod.patch_inactive[p]; });
            touchChangedPatches(lod, stats, v, j, lod.active.data(), lod.next.data());
        }
    }
    for (uint32_t v : lod.active_list)
        lod.active[v] = 0;
    lod.active.swap(lod.next);
    lod.active_list.swap(lod.next_list);
    lod.next_list.clear();
    stats.active_vertices = uint32_t(lod.active_list.size());
    stats.triangles = lod.triangles = uint32_t(triangles);
    countAllDirty(lod, stats);
    return stats;
}

// The per-frame constants of the view tests: the frustum, and the rounding margins of slacks
// (depths and plane distances are sums of products of this size; 1e-5 of it is far above float
// rounding).
struct ViewTest
{
    Frustum f;
    float tolerance;
    float depth_unit; // tolerance / scale: a depth in these units is compared with the error bound
    float depth_margin;
    float plane_margin;
    float plane_unit[5]; // 1 / Lod::plane_weight: a plane distance times this is a slack
};

// Whether a region (a sphere around p reaching `reach`) with error bound `error` is wanted: the
// bound, projected at the sphere's nearest point, exceeds the threshold; false outside one of the
// `planes` (bit i: plane i). `slack` tells how long the answer holds.
bool decideRegion(const ViewTest& t, Vec3 p, float reach, float error, float threshold, uint8_t planes,
                  Slack& slack)
{
    const Frustum& f = t.f;
    slack = {INFINITY, INFINITY, kCloser, kPlaneRise};
    if (error <= 0.0f)
        return false; // adds nothing to the surface, for any camera
    for (int i = 0; planes != 0; ++i, planes >>= 1)
    {
        if (!(planes & 1))
            continue;
        const float* plane = f.plane[i];
        const float d = plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3];
        if (d < -reach)
        {
            // Until this plane's distance grows.
            slack.across = std::max(0.0f, (-reach - d - t.plane_margin) * t.plane_unit[i]);
            return false;
        }
    }
    const float w = f.row3[0] * p.x + f.row3[1] * p.y + f.row3[2] * p.z + f.row3[3];
    const float nearest = w - reach * f.row3_length;
    // The camera inside the sphere, or the bound larger than the threshold where it is nearest.
    const bool wanted = nearest <= 0.0f || error * f.scale > threshold * nearest;
    // In depth units: the depth at which the answer would turn is the error bound for the
    // tolerance, error / hysteresis for the threshold an active vertex stays at.
    const float at = nearest * t.depth_unit;
    const float limit = error * (t.tolerance / threshold);
    const float margin = t.depth_margin + std::fabs(limit) * 1e-5f;
    const float depth = wanted ? limit - at - margin : at - limit - margin;
    slack.depth = depth > 0.0f ? depth : 0.0f; // NaN, too: decide again next frame
    if (wanted)
    {
        // How far inside every plane, the untested ones too: a plane the patch lies inside now
        // may be tested later.
        float inside = INFINITY;
        for (int i = 0; i < 5; ++i)
        {
            const float* plane = f.plane[i];
            const float d = plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3] + reach;
            inside = std::min(inside, (d - t.plane_margin) * t.plane_unit[i]);
        }
        slack.across = inside > 0.0f ? inside : 0.0f; // until a plane's distance shrinks
        slack.depth_kind = kFarther;
        slack.across_kind = kPlaneFall;
    }
    return wanted;
}

// The first motion total at which a decision with `slack`, made at motion total `motion`, may no
// longer hold (rounded down).
float expiresAt(double motion, float slack)
{
    const double at = motion + double(slack);
    if (at >= double(FLT_MAX))
        return at == INFINITY ? INFINITY : FLT_MAX;
    float x = float(at);
    if (double(x) > at)
        x = std::nextafter(x, -INFINITY);
    return x;
}

bool holds(const Lod::Expiry& e, const double motion[4])
{
    return motion[0] < double(e.at[0]) && motion[1] < double(e.at[1]) && motion[2] < double(e.at[2]) &&
           motion[3] < double(e.at[3]);
}

// Whether vertex v's last view decision still holds.
bool vertexHolds(const Lod& lod, uint32_t v)
{
    const Lod::VertexExpiry& e = lod.vertex_expiry[v];
    const uint8_t kind = lod.vertex_kind[v];
    return (kind >> 2) == lod.generation && lod.motion[depthKindOf(kind)] < double(e.depth) &&
           lod.motion[acrossKindOf(kind)] < double(e.across);
}

// Until when a decision with slack `s` made now holds.
Lod::VertexExpiry expiryFrom(const Lod& lod, const Slack& s)
{
    return {expiresAt(lod.motion[s.depth_kind], s.depth), expiresAt(lod.motion[s.across_kind], s.across)};
}

// Narrows a face's expiry by one decision's.
void narrow(Lod::Expiry& e, uint8_t kind_bits, const Lod::VertexExpiry& x)
{
    float& depth = e.at[depthKindOf(kind_bits)];
    depth = std::min(depth, x.depth);
    float& across = e.at[acrossKindOf(kind_bits)];
    across = std::min(across, x.across);
}

// Narrows a face's expiry by vertex v's last decision.
void narrow(Lod::Expiry& e, const Lod& lod, uint32_t v)
{
    narrow(e, lod.vertex_kind[v], lod.vertex_expiry[v]);
}

void emitTriangle(uint32_t*& out, uint32_t a, uint32_t b, uint32_t c)
{
    out[0] = a;
    out[1] = b;
    out[2] = c;
    out += 3;
}

void emitFace(const Asset& a, const uint8_t* active, uint32_t levels, uint32_t j, uint32_t f, uint32_t*& out)
{
    const uint32_t* v = &a.levels[j].faces[size_t(f) * 3];
    if (j == levels)
    {
        emitTriangle(out, v[0], v[1], v[2]);
        return;
    }
    const uint32_t m[3] = {midOf(a, j, f, 0), midOf(a, j, f, 1), midOf(a, j, f, 2)};
    const bool on[3] = {active[m[0]] != 0, active[m[1]] != 0, active[m[2]] != 0};
    const int count = int(on[0]) + int(on[1]) + int(on[2]);
    if (count == 3)
    {
        for (uint32_t c = 0; c < 4; ++c)
            emitFace(a, active, levels, j + 1, f * 4 + c, out);
        return;
    }
    if (count == 0)
    {
        emitTriangle(out, v[0], v[1], v[2]);
        return;
    }
    if (count == 1)
    {
        const int k = on[0] ? 0 : on[1] ? 1 : 2; // m_k on side (v_k, v_k+1)
        emitTriangle(out, v[k], m[k], v[(k + 2) % 3]);
        emitTriangle(out, m[k], v[(k + 1) % 3], v[(k + 2) % 3]);
        return;
    }
    // Two: sides k and k+1 active, side k+2 not. The corner triangle at v_k+1, then the quad
    // (v_k, m_k, m_k+1, v_k+2) along its shorter diagonal.
    const int k = !on[2] ? 0 : !on[0] ? 1 : 2;
    const uint32_t a0 = v[k], b0 = v[(k + 1) % 3], c0 = v[(k + 2) % 3], mk = m[k], mk1 = m[(k + 1) % 3];
    emitTriangle(out, mk, b0, mk1);
    const Vec3* p = a.positions.data();
    if (detail::quadSplitsAtCorner(p[a0], p[mk], p[mk1], p[c0]))
    {
        emitTriangle(out, a0, mk, mk1);
        emitTriangle(out, a0, mk1, c0);
    }
    else
    {
        emitTriangle(out, mk, mk1, c0);
        emitTriangle(out, mk, c0, a0);
    }
}

// The triangles of patch q when its face exists (every face above it split, its level loaded); a
// patch refined all the way down is its finest faces, copied as they are.
uint32_t* emitPatchFace(const Lod& lod, uint32_t q, uint32_t* out)
{
    const Asset& a = *lod.asset;
    const uint32_t levels = loadedLevels(lod), p = lod.patch_level;
    if (lod.revision_seen == lod.asset->revision && lod.patch_inactive[q] == 0)
    {
        const size_t count = size_t(3) << (2 * (levels - p));
        std::memcpy(out, &a.levels[levels].faces[q * count], count * sizeof(uint32_t));
        return out + count;
    }
    emitFace(a, lod.active.data(), levels, p, q, out);
    return out;
}

// A patch's triangles (patch q is face q of level Lod::patch_level): its face's, when every face above
// it is split; otherwise those of the coarsest unsplit face above it, written by the first patch
// of that face's region (the others write none).
uint32_t* emitPatch(const Lod& lod, uint32_t q, uint32_t* out)
{
    const Asset& a = *lod.asset;
    const uint32_t levels = loadedLevels(lod), p = lod.patch_level;
    const uint8_t* active = lod.active.data();
    const uint32_t top = std::min(p, levels);
    for (uint32_t j = 0; j < top; ++j)
    {
        const int shift = int(2 * (p - j));
        const uint32_t face = q >> shift;
        if (!isSplit(a, active, j, face))
        {
            if ((face << shift) == q)
                emitFace(a, active, levels, j, face, out);
            return out;
        }
    }
    if (p > levels) // streaming: the patch's level is not loaded yet; its finest face is drawn whole
    {
        const uint32_t face = q >> (2 * (p - levels));
        if ((face << (2 * (p - levels))) == q)
            emitFace(a, active, levels, levels, face, out);
        return out;
    }
    return emitPatchFace(lod, q, out);
}

// The triangles of face f of level j and below, every face above it split: the whole selection
// from the base faces, at a cost that follows the output (not the patch count).
uint32_t* emitRegion(const Lod& lod, uint32_t j, uint32_t f, uint32_t* out)
{
    const Asset& a = *lod.asset;
    const uint32_t levels = loadedLevels(lod), p = lod.patch_level;
    if (j == p && p <= levels)
        return emitPatchFace(lod, f, out);
    if (j == levels || !isSplit(a, lod.active.data(), j, f))
    {
        emitFace(a, lod.active.data(), levels, j, f, out);
        return out;
    }
    for (uint32_t c = 0; c < 4; ++c)
        out = emitRegion(lod, j + 1, f * 4 + c, out);
    return out;
}

bool sameCamera(const Camera& x, const Camera& y)
{
    return std::memcmp(&x, &y, sizeof(Camera)) == 0;
}

} // namespace

Status createLod(const Asset* asset, Lod** out, ErrorInfo* error)
{
    if (error)
        *error = ErrorInfo{};
    if (!out)
        return detail::fail(error, Status::invalid_argument, "no output pointer");
    *out = nullptr;
    if (!asset)
        return detail::fail(error, Status::invalid_argument, "no asset");
    void* memory = detail::allocate(sizeof(Lod));
    if (!memory)
        return detail::fail(error, Status::out_of_memory, "out of memory");
    Lod* lod = new (memory) Lod();
    try
    {
        const uint32_t vertices = asset->total_vertex_count;
        lod->asset = asset;
        lod->active.assign(vertices, 0);
        lod->next.assign(vertices, 0);
        const uint32_t non_base = vertices - asset->header.base_vertex_count;
        lod->active_list.reserve(non_base);
        lod->next_list.reserve(non_base);
        lod->decided.reserve(non_base);
        lod->stack.reserve(non_base);
        lod->pending.reserve(non_base);
        for (uint32_t j = 0; j < asset->level_limit; ++j)
            lod->level_queue[j].reserve(size_t(asset->header.base_triangle_count) << (2 * j));
        lod->patch_level = patchLevelOf(*asset);
        lod->patch_dirty.assign(lodPatchCount(asset), 1);
        lod->patch_inactive.assign(lodPatchCount(asset), 0);
        lod->patch_view.assign(asset->header.base_triangle_count, 0);
        lod->morph.assign(vertices, 1.0f);
        lod->morphing.reserve(non_base);
        lod->expiry.assign(detail::faceBoundOffset(asset->header.base_triangle_count, asset->level_limit),
                           Lod::Expiry{{-INFINITY, -INFINITY, -INFINITY, -INFINITY}});
        lod->vertex_expiry.assign(vertices, Lod::VertexExpiry{-INFINITY, -INFINITY});
        lod->vertex_kind.assign(vertices, uint8_t(kStaleGeneration << 2));
        lod->list_pos.assign(vertices, 0);
        lod->candidates.reserve(non_base);
        for (uint32_t v = 0; v < asset->header.base_vertex_count; ++v)
            lod->active[v] = lod->next[v] = kActive;
        countPatches(*lod);
        lod->triangles = asset->header.base_triangle_count;
    }
    catch (...) // bad_alloc from the allocator hook, or a container that refused to grow
    {
        destroyLod(lod);
        return detail::fail(error, Status::out_of_memory, "out of memory");
    }
    *out = lod;
    return Status::ok;
}

void destroyLod(Lod* lod)
{
    if (!lod)
        return;
    lod->~Lod();
    detail::deallocate(lod);
}

LodStats selectLevel(Lod* lod, uint32_t level)
{
    assert(lod && "a Lod from createLod");
    const Asset& a = *lod->asset;
    level = std::min(level, loadedLevels(*lod));
    if (level == loadedLevels(*lod) && lod->revision_seen == a.revision && a.unused_count == 0)
    {
        // Everything: no closure to compute, and every patch is either unchanged or refined all
        // the way down.
        const uint32_t first = a.levels[0].vertex_count, end = a.levels[level].vertex_count;
        LodStats stats{};
        stats.activated = (end - first) - uint32_t(lod->active_list.size());
        if (stats.activated > 0)
        {
            for (uint32_t v = first; v < end; ++v)
                if (!lod->active[v])
                    startMorph(*lod, v);
            std::fill(lod->active.begin() + first, lod->active.begin() + end, kActive);
            lod->active_list.resize(end - first);
            for (uint32_t v = first; v < end; ++v)
                lod->active_list[v - first] = v;
            std::fill(lod->patch_dirty.begin(), lod->patch_dirty.end(), uint8_t(1));
            std::fill(lod->patch_inactive.begin(), lod->patch_inactive.end(), 0u);
            stats.dirty_patches = uint32_t(lod->patch_dirty.size());
        }
        stats.active_vertices = end - first;
        stats.triangles = lod->triangles = uint32_t(a.levels[level].triangleCount());
        lod->has_camera = false;
        return stats;
    }
    for (uint32_t v = a.levels[0].vertex_count; v < a.levels[level].vertex_count; ++v)
        if (!a.unused[v])
        {
            lod->next[v] = kActive;
            lod->next_list.push_back(v);
        }
    lod->has_camera = false;
    return finish(*lod);
}

LodStats selectByTriangles(Lod* lod, size_t max_triangles)
{
    assert(lod && "a Lod from createLod");
    const Asset& a = *lod->asset;
    if (max_triangles >= a.levels.back().triangleCount())
        return selectLevel(lod, loadedLevels(*lod));
    uint8_t* state = lod->next.data();
    size_t triangles = a.levels[0].triangleCount();
    for (uint32_t v : a.by_error)
    {
        if (state[v])
            continue;
        const uint32_t added = gather(*lod, state, v);
        const bool fits = triangles + added <= max_triangles;
        commit(*lod, state, fits);
        if (!fits)
            break;
        triangles += added;
    }
    lod->has_camera = false;
    return finish(*lod);
}

namespace
{

// The threshold an active vertex is held to (no hysteresis for a value that is not a number).
float stayThreshold(const Camera& c)
{
    return c.tolerance * (std::isnan(c.hysteresis) ? 1.0f : std::clamp(c.hysteresis, 0.01f, 1.0f));
}

Lod::Expiry* expiryOf(Lod& lod, uint32_t j)
{
    return lod.expiry.data() + detail::faceBoundOffset(lod.asset->levels[0].triangleCount(), j);
}

// Face f of level j and every face above it: decide again next frame (a vertex of f changed
// outside f's visit, or after it). Stops at a face already marked: its ancestors were marked
// with it or, visited since, take the minimum over their split children in the reverse pass, so
// the mark reaches them either way.
void expireUp(Lod& lod, uint32_t j, uint32_t f)
{
    for (;; --j, f >>= 2)
    {
        Lod::Expiry& e = expiryOf(lod, j)[f];
        if (e.at[0] == -INFINITY && e.at[1] == -INFINITY && e.at[2] == -INFINITY && e.at[3] == -INFINITY)
            return;
        e = {{-INFINITY, -INFINITY, -INFINITY, -INFINITY}};
        if (j == 0)
            return;
    }
}

void expireFacesOf(Lod& lod, uint32_t v, uint32_t j)
{
    for (uint32_t f : edgeOf(*lod.asset, v, j).face)
        if (f != kNone)
            expireUp(lod, j - 1, f);
}

// View updates change the selection in place, with the bookkeeping finish() does for the others.
void activateInPlace(Lod& lod, LodStats& stats, uint32_t v)
{
    const Asset& a = *lod.asset;
    const uint32_t j = levelOf(a, v);
    lod.active[v] = uint8_t((lod.active[v] & ~kPending) | kActive | kNew);
    lod.next_list.push_back(v); // this frame's activations
    lod.list_pos[v] = uint32_t(lod.active_list.size());
    lod.active_list.push_back(v);
    ++stats.activated;
    startMorph(lod, v);
    lod.triangles += trianglesAdded(a, v, j);
    forPatches(lod, v, j, [&](uint32_t p) { --lod.patch_inactive[p]; });
    touchChangedPatches(lod, stats, v, j, lod.active.data(), lod.active.data());
    expireFacesOf(lod, v, j);
    queueSplitChildren(lod, lod.active.data(), v, j);
}

void deactivateInPlace(Lod& lod, LodStats& stats, uint32_t v)
{
    const Asset& a = *lod.asset;
    const uint32_t j = levelOf(a, v);
    lod.active[v] = uint8_t(lod.active[v] & ~kActive);
    const uint32_t last = lod.active_list.back();
    lod.active_list[lod.list_pos[v]] = last;
    lod.list_pos[last] = lod.list_pos[v];
    lod.active_list.pop_back();
    ++stats.deactivated;
    lod.triangles -= trianglesAdded(a, v, j);
    forPatches(lod, v, j, [&](uint32_t p) { ++lod.patch_inactive[p]; });
    touchChangedPatches(lod, stats, v, j, lod.active.data(), lod.active.data());
    expireFacesOf(lod, v, j);
}

// Whether an active vertex of a face split by active vertex v of level j needs v.
bool hasActiveDependent(const Asset& a, const uint8_t* state, uint32_t v, uint32_t j, uint32_t levels)
{
    if (j >= levels)
        return false;
    for (uint32_t f : edgeOf(a, v, j).face)
        if (f != kNone && isSplit(a, state, j - 1, f))
            for (uint32_t c = 0; c < 4; ++c)
                for (int k = 0; k < 3; ++k)
                    if (state[midOf(a, j, f * 4 + c, k)] & kActive)
                        return true;
    return false;
}

// Adds the camera's motion since the last view update to lod.motion: bounds, over the sphere
// that holds every region, on how much a region's nearest depth came closer or went farther, and
// on how much its distance to any frustum plane grew or shrank, in that plane's unit
// (planeWeights: the largest change / weight over the planes).
void addMotion(Lod& lod, const Frustum& now, float depth_unit)
{
    const Frustum& was = lod.frustum;
    const Asset& a = *lod.asset;
    const Vec3 c = a.sphere_center;
    const double r = a.sphere_radius;
    double d[4];
    for (int k = 0; k < 4; ++k)
        d[k] = double(now.row3[k]) - double(was.row3[k]);
    const double at_center = d[0] * c.x + d[1] * c.y + d[2] * c.z + d[3];
    const double spread = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) * r +
                          double(a.reach_max) * std::fabs(double(now.row3_length) - double(was.row3_length));
    // A plane's distance changes by (n' - n).p + (w' - w): that at the centre, plus or minus the
    // length of n' - n times the radius.
    double rise = 0.0, fall = 0.0;
    for (int i = 0; i < 5; ++i)
    {
        double n[4];
        for (int k = 0; k < 4; ++k)
            n[k] = double(now.plane[i][k]) - double(was.plane[i][k]);
        const double change = n[0] * c.x + n[1] * c.y + n[2] * c.z + n[3];
        const double swing = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) * r;
        const double unit = 1.0 / double(lod.plane_weight[i]);
        rise = std::max(rise, (change + swing) * unit);
        fall = std::max(fall, (swing - change) * unit);
    }
    // In depth units, where a new unit moves every depth too: a depth d (in world units, as the
    // last frame saw it) becomes d' u' from d u, that is (d' - d) u' + d (u' - u), with d within
    // what the sphere allows at the last frame.
    const double u = lod.depth_unit, du = double(depth_unit) - u;
    const double w = double(was.row3[0]) * c.x + double(was.row3[1]) * c.y + double(was.row3[2]) * c.z +
                     double(was.row3[3]);
    const double len = was.row3_length;
    const double highest = w + r * len, lowest = w - r * len - double(a.reach_max) * len;
    const double rises = du > 0.0 ? highest * du : lowest * du;
    const double falls = du > 0.0 ? -lowest * du : -highest * du;
    // A little more than the bounds, against their own rounding.
    lod.motion[kCloser] += (std::max(0.0, spread - at_center) * depth_unit + std::max(0.0, falls)) * 1.0001;
    lod.motion[kPlaneRise] += rise * 1.0001;
    lod.motion[kPlaneFall] += fall * 1.0001;
    lod.motion[kFarther] += (std::max(0.0, spread + at_center) * depth_unit + std::max(0.0, rises)) * 1.0001;
}

// The unit each frustum plane's distances are measured in, until the next reset: how fast that
// distance changes, against the others', when the camera moves straight ahead (the cosine between
// the plane's normal and the view direction; 1 for the plane through the eye). A decision on
// plane i holds while the distance it had to go has not been used up; with every distance in its
// plane's unit and each frame's motion the largest over the planes in those units, one motion
// total bounds them all: sum(change_i) <= weight_i * total for every i. Any positive weights are
// correct; these make the common motion, ahead or back, a tight bound for every plane, where one
// unit for all would charge a vertex near the top plane (half the eye plane's rate at a 60-degree
// field of view) the eye plane's motion and decide it again twice as often. An orthographic camera
// has no plane through the eye (its w row has a zero normal): every weight is then the floor,
// the same unit for all planes, as before the weights.
void planeWeights(Lod& lod, const Frustum& f)
{
    const float* ahead = f.plane[4];
    for (int i = 0; i < 5; ++i)
    {
        const float* n = f.plane[i];
        const float w = n[0] * ahead[0] + n[1] * ahead[1] + n[2] * ahead[2];
        // Defensive: cameras that are not numbers take the base mesh before any weight is made.
        lod.plane_weight[i] = std::isfinite(w) ? std::clamp(w, 0.0625f, 1.0f) : 1.0f;
    }
}

// Forgets what the last view updates knew: every decision is made again.
void resetView(Lod& lod)
{
    // The faces need nothing: this frame visits every face that exists, and a face that comes to
    // exist later is visited then. Vertices that no face decides this frame keep their old
    // decisions, stale now by their generation.
    if (++lod.generation == kStaleGeneration)
    {
        lod.generation = 0;
        std::fill(lod.vertex_kind.begin(), lod.vertex_kind.end(), uint8_t(kStaleGeneration << 2));
    }
    for (double& m : lod.motion)
        m = 0.0;
    for (size_t i = 0; i < lod.active_list.size(); ++i)
        lod.list_pos[lod.active_list[i]] = uint32_t(i);
}

} // namespace

LodStats selectByView(Lod* lod, const Camera& camera)
{
    assert(lod && "a Lod from createLod");
    const Asset& a = *lod->asset;
    // A still camera over unchanged data changes nothing: nothing to recompute.
    if (lod->has_camera && sameCamera(camera, lod->camera) && lod->revision_seen == a.revision)
    {
        LodStats stats{};
        stats.active_vertices = uint32_t(lod->active_list.size());
        stats.triangles = lod->triangles;
        return stats;
    }
    const uint32_t levels = loadedLevels(*lod);
    const float stay = stayThreshold(camera);
    const float lowest = std::min(stay, camera.tolerance); // the test's threshold for any vertex

    // The update starts from the selection in force and decides again only what the camera's
    // motion may have changed: a face's subtree is left alone while the motion since its
    // decisions stays below their slack (see Lod::Expiry). Another hysteresis, a selection made
    // otherwise, new levels, or a tolerance or scale that is not a positive number decide
    // everything again.
    ViewTest test{makeFrustum(camera), camera.tolerance, 0.0f, 0.0f, 0.0f, {1.0f, 1.0f, 1.0f, 1.0f, 1.0f}};
    test.depth_unit = camera.tolerance / test.f.scale;
    // Motion is measured only between cameras whose planes and depth unit are numbers: the bounds'
    // maxima would drop a NaN (std::max keeps its other argument) and keep stale decisions.
    const bool unit_usable = std::isfinite(test.depth_unit) && test.depth_unit > 0.0f && isFinite(test.f);
    if (!isFinite(test.f) || !std::isfinite(test.depth_unit))
    {
        // A camera that is not a number, or whose matrix or viewport overflows the tests, has no
        // frustum to test against: the base mesh, whatever came before. (With infinities, a face
        // bound's test and its vertices' tests no longer nest, so what was active before would
        // decide what is active now.)
        return selectLevel(lod, 0);
    }
    const bool same_thresholds =
        lod->has_camera && lod->revision_seen == a.revision && unit_usable &&
        stay / camera.tolerance == stayThreshold(lod->camera) / lod->camera.tolerance &&
        std::isfinite(lod->depth_unit) && lod->depth_unit > 0.0f;
    if (lod->revision_seen != a.revision)
        countPatches(*lod);
    if (same_thresholds)
        addMotion(*lod, test.f, test.depth_unit);
    // Everything decided again: every face that exists is visited, every edge vertex decided. (The
    // plane limit counts in the planes' units, up to 16 times the world distance: still far past
    // any path's motion.)
    const double depth_limit = 1e6 * double(a.sphere_radius) * double(test.depth_unit);
    const bool everything =
        lod->decide_everything || !same_thresholds ||
        !(std::max(lod->motion[kCloser], lod->motion[kFarther]) < depth_limit &&
          std::max(lod->motion[kPlaneRise], lod->motion[kPlaneFall]) < 1e6 * double(a.sphere_radius));
    if (everything)
    {
        resetView(*lod);
        planeWeights(*lod, test.f);
    }
    for (int i = 0; i < 5; ++i)
        test.plane_unit[i] = 1.0f / lod->plane_weight[i];
    lod->frustum = test.f;
    lod->depth_unit = unit_usable ? test.depth_unit : 0.0f;
    {
        const Vec3 c = a.sphere_center;
        const float extent = std::fabs(c.x) + std::fabs(c.y) + std::fabs(c.z) + a.sphere_radius + a.reach_max;
        float plane_w = 0.0f;
        for (const auto& p : test.f.plane)
            plane_w = std::max(plane_w, std::fabs(p[3]));
        const float depth_extent = std::fabs(test.f.row3[3]) + extent * test.f.row3_length;
        test.depth_margin = 1e-5f * depth_extent * (unit_usable ? test.depth_unit : 0.0f);
        test.plane_margin = 1e-5f * (extent + plane_w);
    }

    LodStats stats{};
    uint8_t* state = lod->active.data();
    for (uint32_t j = 0; j < levels; ++j)
    {
        lod->level_queue[j].clear();
        lod->level_done[j] = 0;
    }
    const uint32_t patches = a.levels[0].triangleCount();
    for (uint32_t f = 0; f < patches && levels > 0; ++f)
    {
        // Which planes the patch's sphere straddles (its vertices are tested against those),
        // with a margin: rounding leaves a region up to ~1e-7 outside its patch's sphere, and a
        // vertex must be decided the same way through either of its patches.
        const Vec3 c = a.patch_center[f];
        const float r = a.patch_radius[f] * 1.00001f + test.plane_margin;
        uint8_t view = 0;
        for (int i = 0; i < 5; ++i)
        {
            const float* plane = test.f.plane[i];
            const float d = plane[0] * c.x + plane[1] * c.y + plane[2] * c.z + plane[3];
            if (d < -r)
                view |= kOutside;
            else if (d < r)
                view |= uint8_t(1u << i);
        }
        lod->patch_view[f] = view;
        if (everything || !holds(expiryOf(*lod, 0)[f], lod->motion))
            lod->level_queue[0].push_back(f);
    }

    // Visit the faces whose decisions may have changed, level by level from the base: each
    // decides its three edge vertices (once per frame), activates the wanted ones, notes the
    // unwanted active ones, and sends on to the next level those of its children (if split) whose
    // own decisions may have changed. Activating a vertex activates what it needs first; faces
    // that this splits queue all their children, and the sweep goes back for them.
    for (bool again = true; again;)
    {
        for (uint32_t j = 0; j < levels; ++j)
        {
            const detail::Vector<uint32_t>& faces = lod->level_queue[j];
            const Asset::FaceBound* bounds = a.face_bounds.data() + detail::faceBoundOffset(patches, j);
            Lod::Expiry* expiry = expiryOf(*lod, j);
            const Lod::Expiry* child_expiry = j + 1 < levels ? expiryOf(*lod, j + 1) : nullptr;
            for (size_t& i = lod->level_done[j]; i < faces.size(); ++i)
            {
                const uint32_t f = faces[i];
                if (i + 16 < faces.size())
                    prefetchFaceRecords(*lod, j, faces[i + 16]);
                if (i + 8 < faces.size())
                    prefetchEdgeVertices(*lod, j, faces[i + 8]);
                // A patch outside the view is visited for the vertices it has active, or when a
                // refined neighbour needs its vertices; they are tested against every plane (its
                // mask holds the planes its sphere straddles, not the one it lies beyond).
                const uint32_t patch = f >> (2 * j);
                const uint8_t view = lod->patch_view[patch];
                const uint8_t planes = (view & kOutside) ? uint8_t(0x1f) : view;
                const uint32_t m[3] = {midOf(a, j, f, 0), midOf(a, j, f, 1), midOf(a, j, f, 2)};
                // Split before this frame's activations: its children are the ones to look at.
                const bool was_split = (state[m[0]] & state[m[1]] & state[m[2]] & kActive) &&
                                       !((state[m[0]] | state[m[1]] | state[m[2]]) & kNew);
                // Decide again the edge vertices whose last decision may no longer hold. Most
                // faces at the edge of the selection want none of theirs: one test on their bound
                // instead of three on the vertices (the same answer), and an inactive vertex it
                // turns away keeps no decision of its own (the face keeps the bound's slack).
                Lod::Expiry own{{INFINITY, INFINITY, INFINITY, INFINITY}};
                bool bound_tested = false, any = false;
                Slack bound_slack{};
                for (int k = 0; k < 3; ++k)
                {
                    const uint32_t v = m[k];
                    if ((state[v] & kDecided) || (!everything && vertexHolds(*lod, v)))
                    {
                        narrow(own, *lod, v);
                        continue;
                    }
                    if (!bound_tested)
                    {
                        const Asset::FaceBound& b = bounds[f];
                        any = decideRegion(test, b.center, b.reach, b.error, lowest * 0.9999f, planes,
                                           bound_slack);
                        bound_tested = true;
                    }
                    if (!any && !(state[v] & kActive))
                    {
                        narrow(own, kindBits(bound_slack), expiryFrom(*lod, bound_slack));
                        continue;
                    }
                    state[v] |= kDecided;
                    lod->decided.push_back(v);
                    const bool is_active = state[v] & kActive;
                    Slack s = bound_slack;
                    const bool want =
                        any && decideRegion(test, a.positions[v], a.radius[v] + a.errors[v], a.errors[v],
                                            is_active ? stay : camera.tolerance, planes, s);
                    if (is_active && !want)
                    {
                        lod->candidates.push_back(v);          // deactivated below, if nothing needs it,
                        s = {0.0f, 0.0f, kCloser, kPlaneRise}; // and decided again next frame
                    }
                    lod->vertex_kind[v] = uint8_t(kindBits(s) | (lod->generation << 2));
                    lod->vertex_expiry[v] = expiryFrom(*lod, s);
                    narrow(own, *lod, v);
                    if (!want || is_active)
                        continue;
                    // Most often both faces of v's edge exist already: v needs nothing else.
                    const Edge& e = a.levels[j].edges[v - a.levels[j + 1].first_vertex];
                    const uint32_t other = e.face[0] == f ? e.face[1] : e.face[0];
                    if (j == 0 || other == kNone || isSplit(a, state, j - 1, other >> 2))
                    {
                        activateInPlace(*lod, stats, v);
                        continue;
                    }
                    gather(*lod, state, v);
                    for (uint32_t x : lod->pending)
                    {
                        if (x != v)
                            lod->vertex_expiry[x] = {-INFINITY, -INFINITY}; // active, never decided so
                        activateInPlace(*lod, stats, x);
                    }
                    lod->pending.clear();
                }
                expiry[f] = own;
                if (was_split && child_expiry)
                    for (uint32_t c = 0; c < 4; ++c)
                        if (everything || !holds(child_expiry[f * 4 + c], lod->motion))
                            lod->level_queue[j + 1].push_back(f * 4 + c);
            }
        }
        again = false;
        for (uint32_t j = 0; j < levels; ++j)
            again = again || lod->level_done[j] < lod->level_queue[j].size();
    }

    // Unwanted active vertices go, finest first, unless an active vertex still needs them (one
    // that is wanted: then they were found wanted too, as regions nest).
    for (uint32_t j = levels; j >= 1; --j)
        for (uint32_t v : lod->candidates)
            if (levelOf(a, v) == j && (state[v] & kActive) && !hasActiveDependent(a, state, v, j, levels))
                deactivateInPlace(*lod, stats, v);
    lod->candidates.clear();

    // A visited face's decisions hold while its own and those of its children's subtrees hold.
    for (uint32_t j = levels - 1; levels > 0 && j-- > 0;)
    {
        Lod::Expiry* expiry = expiryOf(*lod, j);
        const Lod::Expiry* child_expiry = expiryOf(*lod, j + 1);
        for (uint32_t f : lod->level_queue[j])
        {
            if (!isSplit(a, state, j, f))
                continue;
            Lod::Expiry& e = expiry[f];
            for (uint32_t c = 0; c < 4; ++c)
            {
                const Lod::Expiry& x = child_expiry[f * 4 + c];
                for (int k = 0; k < 4; ++k)
                    e.at[k] = std::min(e.at[k], x.at[k]);
            }
        }
    }

    for (uint32_t v : lod->decided)
        state[v] = uint8_t(state[v] & ~kDecided);
    lod->decided.clear();
    for (uint32_t v : lod->next_list)
        state[v] = uint8_t(state[v] & ~kNew);
    lod->next_list.clear();
    lod->camera = camera;
    lod->has_camera = true;
    stats.active_vertices = uint32_t(lod->active_list.size());
    stats.triangles = lod->triangles;
    countAllDirty(*lod, stats);
    return stats;
}

void detail::setDecideEverything(Lod* lod, bool on)
{
    lod->decide_everything = on;
}

size_t lodTriangleBound(const Asset* asset)
{
    return asset ? size_t(asset->header.base_triangle_count) << (2 * asset->level_limit) : 0;
}

size_t lodPatchCount(const Asset* asset)
{
    return asset ? size_t(asset->header.base_triangle_count) << (2 * patchLevelOf(*asset)) : 0;
}

size_t lodPatchCapacity(const Asset* asset)
{
    return asset ? size_t(1) << (2 * (asset->level_limit - patchLevelOf(*asset))) : 0;
}

size_t emitTriangles(const Lod* lod, uint32_t* indices)
{
    assert(lod && "a Lod from createLod");
    uint32_t* out = indices;
    for (uint32_t f = 0; f < lod->asset->levels[0].triangleCount(); ++f)
        out = emitRegion(*lod, 0, f, out);
    return size_t(out - indices) / 3;
}

size_t emitPatches(Lod* lod, uint32_t* indices, uint32_t* counts, uint8_t* dirty)
{
    assert(lod && "a Lod from createLod");
    const size_t capacity = lodPatchCapacity(lod->asset) * 3;
    size_t written = 0;
    for (uint32_t p = 0, patches = uint32_t(lodPatchCount(lod->asset)); p < patches; ++p)
    {
        // A stream call since the last emission may have moved vertices: everything again.
        const bool rewrite =
            !lod->emitted || lod->patch_dirty[p] || lod->revision_emitted != lod->asset->revision;
        if (dirty)
            dirty[p] = rewrite ? 1 : 0;
        if (!rewrite)
            continue;
        uint32_t* begin = indices + p * capacity;
        counts[p] = uint32_t(emitPatch(*lod, p, begin) - begin) / 3;
        written += counts[p];
        lod->patch_dirty[p] = 0;
    }
    lod->emitted = true;
    lod->revision_emitted = lod->asset->revision;
    return written;
}

size_t lodVertexBound(const Asset* asset)
{
    return asset ? asset->total_vertex_count : 0;
}

const float* assetMorphOrigins(const Asset* asset)
{
    return asset ? &asset->morph_origin.data()->x : nullptr;
}

const float* lodMorphWeights(const Lod* lod)
{
    return lod ? lod->morph.data() : nullptr;
}

size_t advanceMorph(Lod* lod, float step, uint32_t* changed)
{
    assert(lod && "a Lod from createLod");
    size_t count = 0, kept = 0;
    for (uint32_t v : lod->morphing)
    {
        float& t = lod->morph[v];
        const float before = t;
        // A vertex that left the selection before its morph ended holds 1 until it comes back.
        t = (lod->active[v] & kActive) ? std::min(1.0f, t + std::max(step, 0.0f)) : 1.0f;
        if (t != before)
        {
            if (changed)
                changed[count] = v;
            ++count;
        }
        if (t < 1.0f)
            lod->morphing[kept++] = v;
    }
    lod->morphing.resize(kept);
    return count;
}

const float* assetNormals(const Asset* asset)
{
    return asset ? &asset->normals.data()->x : nullptr;
}

} // namespace wavelod
