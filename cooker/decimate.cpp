// Vertex decimation (Schroeder, Zarge, Lorensen 1992) with triangle cover sets (the wavelet LOD
// paper, section 2.2). See decimate.h for the outline; docs/decimation.md for the choices.
#include "decimate.h"

#include "bvh.h"
#include "error.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <queue>

namespace wavelod
{

const char* refusalName(Refusal refusal)
{
    switch (refusal)
    {
    case Refusal::Topology:
        return "topology";
    case Refusal::DuplicateEdge:
        return "duplicate_edge";
    case Refusal::NormalFlip:
        return "normal_flip";
    case Refusal::Quality:
        return "quality";
    case Refusal::NoSplit:
        return "no_split";
    case Refusal::ErrorLimit:
        return "error_limit";
    case Refusal::NotRemovable:
        return "not_removable";
    }
    return "unknown";
}

const char* stopReasonName(StopReason reason)
{
    switch (reason)
    {
    case StopReason::TargetTriangles:
        return "target_triangles";
    case StopReason::MaxError:
        return "max_error";
    case StopReason::NoCandidates:
        return "no_candidates";
    }
    return "unknown";
}

namespace
{

// Typed handles: a vertex and a face index cannot be mixed up.
struct VertexId
{
    uint32_t index;
};
struct FaceId
{
    uint32_t index;
};

// Fans larger than this are left alone (they are rare, and a removal would fill a big hole).
constexpr int kMaxRing = 48;
constexpr uint32_t kNoPoint = UINT32_MAX;

struct Fan
{
    VertexClass type = VertexClass::Complex;
    bool closed = false;
    int k = 0;                // ring vertices
    uint32_t ring[kMaxRing];  // in winding order: face i is (v, ring[i], ring[i+1])
    uint32_t faces[kMaxRing]; // faces[i]; a closed fan has k faces, an open one k-1
    int face_count = 0;
    int line_a = -1, line_b = -1; // ring positions of the boundary / feature neighbours
};

struct Triangulation
{
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<std::array<uint32_t, 2>> diagonals; // new interior edges
};

float triangleQuality(const glm::vec3& a, const glm::vec3& b, const glm::vec3& c)
{
    float area2 = glm::length(glm::cross(b - a, c - a)); // twice the area
    float sum = glm::dot(b - a, b - a) + glm::dot(c - b, c - b) + glm::dot(a - c, a - c);
    return sum > 0.0f ? 2.0f * std::sqrt(3.0f) * area2 / sum : 0.0f;
}

float distanceToLine(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b)
{
    glm::vec3 d = b - a;
    float len2 = glm::dot(d, d);
    if (len2 <= 0.0f)
        return glm::length(p - a);
    float t = glm::dot(p - a, d) / len2;
    return glm::length(p - (a + d * t));
}

float distanceToTriangles(const glm::vec3& p, const std::vector<std::array<glm::vec3, 3>>& triangles)
{
    float best = INFINITY;
    for (const auto& t : triangles)
    {
        glm::vec3 q = closestPointOnTriangle(p, t[0], t[1], t[2]);
        best = std::min(best, glm::dot(q - p, q - p));
    }
    return std::sqrt(best);
}

class Decimator
{
public:
    Decimator(const Mesh& input, const DecimateOptions& options, DecimateReport& report)
        : options_(options), report_(report), positions_(input.positions)
    {
        cleanInput(input);
        markFeatures();
        for (uint32_t v = 0; v < positions_.size(); ++v)
            if (!vertex_faces_[v].empty())
                ++report_.vertex_classes[size_t(classify(v))];
    }

    void run()
    {
        const double diagonal = report_.diagonal;
        size_t target = options_.target_triangles;
        if (options_.target_ratio > 0.0)
            target = std::max(target, size_t(std::ceil(options_.target_ratio * double(alive_faces_))));
        const double max_error = options_.max_error > 0.0 ? options_.max_error * diagonal : INFINITY;
        max_error_ = max_error;

        for (uint32_t v = 0; v < positions_.size(); ++v)
            push(VertexId{v});

        report_.stop = StopReason::NoCandidates;
        Plan plan;
        while (!queue_.empty())
        {
            if (alive_faces_ <= target)
            {
                report_.stop = StopReason::TargetTriangles;
                break;
            }
            Candidate c = queue_.top();
            queue_.pop();
            if (c.version != version_[c.vertex] || removed_[c.vertex])
                continue;
            Refusal refusal;
            if (!plan.prepare(*this, VertexId{c.vertex}, refusal))
            {
                if (refusal != Refusal::NotRemovable)
                    ++report_.refused[size_t(refusal)];
                continue;
            }
            // The queue is keyed by a cheap estimate; a vertex whose measured error is larger than
            // the next key goes back with its measured error, so removals happen in error order.
            if (!c.measured && !queue_.empty() && plan.error > queue_.top().error)
            {
                queue_.push({plan.error, c.vertex, c.version, true});
                continue;
            }
            apply(plan);
        }
        if (queue_.empty() && alive_faces_ <= target)
            report_.stop = StopReason::TargetTriangles;
        else if (queue_.empty() && report_.refused[size_t(Refusal::ErrorLimit)] > 0)
            report_.stop = StopReason::MaxError;
    }

    BaseMesh extract() const;
    void buildCoverSets(const std::vector<uint32_t>& alive, BaseMesh& base) const;

    VertexClass classify(uint32_t v) const
    {
        Fan fan;
        buildFan(VertexId{v}, fan);
        return fan.type;
    }

private:
    struct Candidate
    {
        float error;
        uint32_t vertex;
        uint32_t version;
        bool measured; // error is the plan's measured error, not the estimate
        bool operator<(const Candidate& o) const // for a min-heap on error; ties by vertex index
        {
            return error != o.error ? error > o.error : vertex > o.vertex;
        }
    };

    // ---- set-up ----

    void cleanInput(const Mesh& input)
    {
        report_.input_vertices = input.positions.size();
        report_.input_triangles = input.triangleCount();
        leaf_count_ = uint32_t(input.triangleCount());

        // Drop repeated-corner triangles and every repeat of a triangle on the same three vertices.
        std::vector<std::pair<std::array<uint32_t, 3>, uint32_t>> sorted;
        sorted.reserve(input.triangleCount());
        for (uint32_t t = 0; t < input.triangleCount(); ++t)
        {
            std::array<uint32_t, 3> v = {input.indices[t * 3], input.indices[t * 3 + 1], input.indices[t * 3 + 2]};
            if (v[0] == v[1] || v[1] == v[2] || v[2] == v[0])
            {
                ++report_.dropped_degenerate;
                continue;
            }
            std::array<uint32_t, 3> key = v;
            std::sort(key.begin(), key.end());
            sorted.push_back({key, t});
        }
        std::sort(sorted.begin(), sorted.end());
        std::vector<uint32_t> kept;
        kept.reserve(sorted.size());
        for (size_t i = 0; i < sorted.size(); ++i)
        {
            if (i > 0 && sorted[i].first == sorted[i - 1].first)
            {
                ++report_.dropped_duplicate;
                continue;
            }
            kept.push_back(sorted[i].second);
        }
        std::sort(kept.begin(), kept.end());
        if (kept.empty())
            throw Error("the mesh has no triangles with three distinct corners");

        vertex_faces_.assign(positions_.size(), {});
        feature_neighbours_.assign(positions_.size(), {});
        version_.assign(positions_.size(), 0);
        removed_.assign(positions_.size(), 0);
        point_next_.assign(positions_.size(), kNoPoint);
        faces_.reserve(kept.size() * 2);
        input_faces_.resize(leaf_count_);
        leaf_kept_.assign(leaf_count_, 0);
        for (uint32_t t = 0; t < leaf_count_; ++t)
            input_faces_[t] = {input.indices[t * 3], input.indices[t * 3 + 1], input.indices[t * 3 + 2]};
        for (uint32_t t : kept)
        {
            addFace(input_faces_[t], 0.0f, t);
            leaf_kept_[t] = 1;
        }

        Bounds bounds;
        for (const auto& f : faces_)
            for (uint32_t v : f)
                bounds.extend(positions_[v]);
        report_.diagonal = bounds.diagonal();
    }

    // Feature edges: two-face edges whose dihedral angle exceeds the feature angle.
    void markFeatures()
    {
        const float cos_limit = float(std::cos(options_.feature_angle * M_PI / 180.0));
        struct HalfEdge
        {
            uint32_t lo, hi, face;
        };
        std::vector<HalfEdge> edges;
        edges.reserve(faces_.size() * 3);
        for (uint32_t f = 0; f < faces_.size(); ++f)
            for (int k = 0; k < 3; ++k)
            {
                uint32_t a = faces_[f][k], b = faces_[f][(k + 1) % 3];
                edges.push_back({std::min(a, b), std::max(a, b), f});
            }
        std::sort(edges.begin(), edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
            return x.lo != y.lo ? x.lo < y.lo : x.hi != y.hi ? x.hi < y.hi : x.face < y.face;
        });
        for (size_t i = 0; i < edges.size();)
        {
            size_t j = i;
            while (j < edges.size() && edges[j].lo == edges[i].lo && edges[j].hi == edges[i].hi)
                ++j;
            if (j - i == 2)
            {
                glm::vec3 n1 = faceNormal(edges[i].face), n2 = faceNormal(edges[i + 1].face);
                float l1 = glm::length(n1), l2 = glm::length(n2);
                if (l1 > 0.0f && l2 > 0.0f && glm::dot(n1, n2) < cos_limit * l1 * l2)
                {
                    addFeature(edges[i].lo, edges[i].hi);
                    ++report_.feature_edges;
                }
            }
            i = j;
        }
    }

    // ---- mesh state ----

    glm::vec3 faceNormal(uint32_t f) const // not normalised: twice the area
    {
        const auto& v = faces_[f];
        return glm::cross(positions_[v[1]] - positions_[v[0]], positions_[v[2]] - positions_[v[0]]);
    }

    void addFace(const std::array<uint32_t, 3>& f, float error, uint32_t cover)
    {
        uint32_t id = uint32_t(faces_.size());
        faces_.push_back(f);
        face_error_.push_back(error);
        face_cover_.push_back(cover);
        face_alive_.push_back(1);
        face_points_.push_back(kNoPoint);
        for (uint32_t v : f)
            vertex_faces_[v].push_back(id);
        ++alive_faces_;
    }

    void killFace(FaceId f)
    {
        face_alive_[f.index] = 0;
        for (uint32_t v : faces_[f.index])
        {
            auto& list = vertex_faces_[v];
            list.erase(std::find(list.begin(), list.end(), f.index));
        }
        --alive_faces_;
    }

    void addFeature(uint32_t a, uint32_t b)
    {
        feature_neighbours_[a].push_back(b);
        feature_neighbours_[b].push_back(a);
    }

    void removeFeature(uint32_t a, uint32_t b)
    {
        auto drop = [](std::vector<uint32_t>& list, uint32_t x) {
            auto it = std::find(list.begin(), list.end(), x);
            if (it != list.end())
                list.erase(it);
        };
        drop(feature_neighbours_[a], b);
        drop(feature_neighbours_[b], a);
    }

    bool isFeature(uint32_t a, uint32_t b) const
    {
        const auto& list = feature_neighbours_[a];
        return std::find(list.begin(), list.end(), b) != list.end();
    }

    // An edge (a, b) on some face other than those listed.
    bool edgeExists(uint32_t a, uint32_t b) const
    {
        for (uint32_t f : vertex_faces_[a])
        {
            const auto& v = faces_[f];
            if (v[0] == b || v[1] == b || v[2] == b)
                return true;
        }
        return false;
    }

    bool faceExists(uint32_t a, uint32_t b, uint32_t c) const
    {
        for (uint32_t f : vertex_faces_[a])
        {
            const auto& v = faces_[f];
            bool has_b = v[0] == b || v[1] == b || v[2] == b;
            bool has_c = v[0] == c || v[1] == c || v[2] == c;
            if (has_b && has_c)
                return true;
        }
        return false;
    }

    // ---- classification ----

    // Orders the faces around v into a fan and classifies v.
    void buildFan(VertexId vid, Fan& fan) const
    {
        const uint32_t v = vid.index;
        const auto& faces = vertex_faces_[v];
        fan = Fan();
        const int n = int(faces.size());
        if (n == 0 || n >= kMaxRing)
            return; // Complex: nothing to do, or too big a hole

        // Each face (v, a, b) contributes the link edge a -> b.
        uint32_t from[kMaxRing], to[kMaxRing];
        for (int i = 0; i < n; ++i)
        {
            const auto& f = faces_[faces[size_t(i)]];
            int c = f[0] == v ? 0 : f[1] == v ? 1 : 2;
            from[i] = f[(c + 1) % 3];
            to[i] = f[(c + 2) % 3];
        }
        // Manifold fans have every link vertex at most once as a start and once as an end.
        for (int i = 0; i < n; ++i)
            for (int j = i + 1; j < n; ++j)
                if (from[i] == from[j] || to[i] == to[j])
                    return;

        int start = 0;
        bool open = false;
        for (int i = 0; i < n; ++i)
        {
            bool is_end = false;
            for (int j = 0; j < n && !is_end; ++j)
                is_end = to[j] == from[i];
            if (!is_end)
            {
                if (open)
                    return; // two chains: several fans around v
                open = true;
                start = i;
            }
        }

        int current = start;
        for (int step = 0; step < n; ++step)
        {
            fan.ring[fan.k++] = from[current];
            fan.faces[fan.face_count++] = faces[size_t(current)];
            int next = -1;
            for (int j = 0; j < n; ++j)
                if (from[j] == to[current])
                    next = j;
            if (next < 0)
            {
                if (!open || step != n - 1)
                    return;
                fan.ring[fan.k++] = to[current];
                break;
            }
            if (next == start && step != n - 1)
                return; // a shorter cycle: several fans
            current = next;
        }
        if (!open && current != start)
            return;
        fan.closed = !open;

        // Feature edges around v (only to current neighbours).
        int features = 0, first = -1, second = -1;
        for (int i = 0; i < fan.k; ++i)
            if (isFeature(v, fan.ring[i]))
            {
                ++features;
                (first < 0 ? first : second) = i;
            }
        if (fan.closed)
        {
            // One feature edge is the loose end of a crease (or noise on a scan): the vertex is
            // simple, and the crease shortens when it goes.
            if (features <= 1)
                fan.type = VertexClass::Simple;
            else if (features == 2)
            {
                fan.type = VertexClass::InteriorEdge;
                fan.line_a = first;
                fan.line_b = second;
            }
            else
                fan.type = VertexClass::Corner;
        }
        else if (features == 0)
        {
            fan.type = VertexClass::Boundary;
            fan.line_a = 0;
            fan.line_b = fan.k - 1;
        }
        else
            fan.type = VertexClass::Corner;
    }

    static bool removable(VertexClass c)
    {
        return c == VertexClass::Simple || c == VertexClass::Boundary || c == VertexClass::InteriorEdge;
    }

    // Area-weighted normal (unnormalised) and centroid of the fan.
    void fanPlane(VertexId v, const Fan& fan, glm::vec3& normal, glm::vec3& centroid) const
    {
        normal = glm::vec3(0.0f);
        centroid = glm::vec3(0.0f);
        float area = 0.0f;
        for (int i = 0; i < fan.face_count; ++i)
        {
            glm::vec3 n = faceNormal(fan.faces[i]);
            float a = glm::length(n);
            const auto& f = faces_[fan.faces[i]];
            normal += n;
            centroid += (positions_[f[0]] + positions_[f[1]] + positions_[f[2]]) * (a / 3.0f);
            area += a;
        }
        centroid = area > 0.0f ? centroid / area : positions_[v.index];
    }

    // The cheap error estimate that first orders the queue: distance to the fan's plane or line.
    float estimate(VertexId v, const Fan& fan) const
    {
        const glm::vec3& p = positions_[v.index];
        float d;
        if (fan.type == VertexClass::Simple)
        {
            glm::vec3 n, c;
            fanPlane(v, fan, n, c);
            float len = glm::length(n);
            d = len > 0.0f ? std::fabs(glm::dot(p - c, n)) / len : 0.0f;
        }
        else
            d = distanceToLine(p, positions_[fan.ring[fan.line_a]], positions_[fan.ring[fan.line_b]]);
        return d;
    }

    void push(VertexId v)
    {
        uint32_t i = v.index;
        ++version_[i];
        if (removed_[i] || vertex_faces_[i].empty())
            return;
        Fan fan;
        buildFan(v, fan);
        if (!removable(fan.type))
            return;
        queue_.push({estimate(v, fan), i, version_[i], false});
    }

    // ---- hole filling by recursive loop splitting ----

    // Splits loop (vertex ids in winding order) by the plane through a split line and `normal`;
    // picks the split with the best aspect ratio (smallest distance of a loop vertex to the
    // plane over the split length), recursing on both halves.
    bool splitLoop(const std::vector<uint32_t>& loop, const glm::vec3& normal, Triangulation& out,
                   int forced_a = -1, int forced_b = -1) const
    {
        const int n = int(loop.size());
        if (n == 3)
        {
            out.triangles.push_back({loop[0], loop[1], loop[2]});
            return true;
        }
        int best_i = -1, best_j = -1;
        float best_aspect = 0.0f;
        for (int i = 0; i < n; ++i)
            for (int j = i + 2; j < n; ++j)
            {
                if (i == 0 && j == n - 1)
                    continue; // adjacent around the loop
                if (forced_a >= 0 && !(i == std::min(forced_a, forced_b) && j == std::max(forced_a, forced_b)))
                    continue;
                const glm::vec3 pi = positions_[loop[size_t(i)]], pj = positions_[loop[size_t(j)]];
                glm::vec3 split_normal = glm::cross(pj - pi, normal);
                float len = glm::length(split_normal), split_length = glm::length(pj - pi);
                if (len <= 0.0f || split_length <= 0.0f)
                    continue;
                split_normal /= len;
                // Vertices strictly between i and j on one side, the others on the other side.
                float min_distance = INFINITY;
                bool ok = true;
                for (int m = 0; m < n && ok; ++m)
                {
                    if (m == i || m == j)
                        continue;
                    float s = glm::dot(positions_[loop[size_t(m)]] - pi, split_normal);
                    bool inside = m > i && m < j;
                    ok = inside ? s > 0.0f : s < 0.0f;
                    min_distance = std::min(min_distance, std::fabs(s));
                }
                if (!ok)
                    continue;
                float aspect = min_distance / split_length;
                if (aspect > best_aspect)
                    best_aspect = aspect, best_i = i, best_j = j;
            }
        if (best_i < 0)
            return false;
        std::vector<uint32_t> first(loop.begin() + best_i, loop.begin() + best_j + 1);
        std::vector<uint32_t> second(loop.begin() + best_j, loop.end());
        second.insert(second.end(), loop.begin(), loop.begin() + best_i + 1);
        out.diagonals.push_back({loop[size_t(best_i)], loop[size_t(best_j)]});
        return splitLoop(first, normal, out) && splitLoop(second, normal, out);
    }

    // ---- removal ----

    Bounds nodeBounds(uint32_t node) const
    {
        if (node >= leaf_count_)
            return node_bounds_[node - leaf_count_];
        Bounds box;
        for (uint32_t v : input_faces_[node])
            box.extend(positions_[v]);
        return box;
    }

    // A removal worked out but not applied: the fan, the hole's triangulation, the measured error
    // and the bound the new triangles will carry.
    struct Plan
    {
        VertexId vertex{0};
        Fan fan;
        Triangulation tri;
        bool feature_split = false;
        float error = 0.0f; // largest distance of the original vertices over the fan to the new patch
        float bound = 0.0f; // conservative bound of the new triangles' distance to the input
        std::vector<std::pair<uint32_t, uint32_t>> assignment; // original vertex -> new triangle
        std::vector<std::array<glm::vec3, 3>> old_fan, new_patch; // scratch

        bool prepare(const Decimator& d, VertexId v, Refusal& refusal);
    };

    void apply(const Plan& plan)
    {
        const uint32_t v = plan.vertex.index;
        const Fan& fan = plan.fan;

        // The new triangles share one cover node holding the fan's covers (the paper's union rule).
        uint32_t cover = uint32_t(leaf_count_ + node_begin_.size());
        node_begin_.push_back(uint32_t(node_children_.size()));
        for (int i = 0; i < fan.face_count; ++i)
        {
            uint32_t child = face_cover_[fan.faces[i]];
            if (std::find(node_children_.begin() + node_begin_.back(), node_children_.end(), child) ==
                node_children_.end())
                node_children_.push_back(child);
        }
        Bounds box;
        for (uint32_t c = node_begin_.back(); c < node_children_.size(); ++c)
        {
            Bounds child = nodeBounds(node_children_[c]);
            box.extend(child.min);
            box.extend(child.max);
        }
        node_bounds_.push_back(box);
        for (int i = 0; i < fan.face_count; ++i)
            killFace(FaceId{fan.faces[i]});
        const uint32_t first_new = uint32_t(faces_.size());
        for (const auto& t : plan.tri.triangles)
            addFace(t, plan.bound, cover);
        for (const auto& [point, triangle] : plan.assignment)
        {
            uint32_t f = first_new + triangle;
            point_next_[point] = face_points_[f];
            face_points_[f] = point;
        }

        while (!feature_neighbours_[v].empty())
            removeFeature(v, feature_neighbours_[v].back());
        if (plan.feature_split)
        {
            uint32_t a = fan.ring[fan.line_a], b = fan.ring[fan.line_b];
            if (!isFeature(a, b))
                addFeature(a, b);
        }
        removed_[v] = 1;
        ++report_.removed_vertices;
        ++version_[v];
        for (int i = 0; i < fan.k; ++i)
            push(VertexId{fan.ring[i]});
    }

    const DecimateOptions& options_;
    DecimateReport& report_;
    double max_error_ = INFINITY;

    std::vector<glm::vec3> positions_;
    std::vector<std::array<uint32_t, 3>> faces_;
    std::vector<uint8_t> face_alive_;
    std::vector<float> face_error_;
    std::vector<uint32_t> face_cover_; // cover node: < leaf_count_ an input triangle, else a merge node
    std::vector<std::vector<uint32_t>> vertex_faces_;
    std::vector<std::vector<uint32_t>> feature_neighbours_;
    std::vector<uint32_t> version_;
    std::vector<uint8_t> removed_;
    size_t alive_faces_ = 0;
    // Removed original vertices, each listed on the current face nearest to it.
    std::vector<uint32_t> face_points_; // per face: first listed vertex, or kNoPoint
    std::vector<uint32_t> point_next_;  // per vertex: the next vertex on the same face's list

    uint32_t leaf_count_ = 0;
    std::vector<std::array<uint32_t, 3>> input_faces_; // per leaf (input triangle)
    std::vector<uint8_t> leaf_kept_;                   // survived the clean-up
    std::vector<Bounds> node_bounds_;                  // per merge node: the box of its leaves
    std::vector<uint32_t> node_begin_;    // merge node m's children start at node_children_[node_begin_[m]]
    std::vector<uint32_t> node_children_; // ... and end where the next node's start

    std::priority_queue<Candidate> queue_;

};

bool Decimator::Plan::prepare(const Decimator& d, VertexId v, Refusal& refusal)
{
    vertex = v;
    tri.triangles.clear();
    tri.diagonals.clear();
    assignment.clear();
    d.buildFan(v, fan);
    refusal = Refusal::NotRemovable;
    if (!removable(fan.type))
        return false;
    refusal = Refusal::Topology;
    if (fan.k < 3)
        return false;

    glm::vec3 normal, centroid;
    d.fanPlane(v, fan, normal, centroid);
    float normal_length = glm::length(normal);
    refusal = Refusal::NoSplit;
    if (normal_length <= 0.0f)
        return false;
    normal /= normal_length;

    // The hole's loop: the ring (closed), or the chain a0..am closed by a new boundary edge, which
    // must not exist already.
    std::vector<uint32_t> loop(fan.ring, fan.ring + fan.k);
    refusal = Refusal::Topology;
    if (!fan.closed && d.edgeExists(fan.ring[0], fan.ring[fan.k - 1]))
        return false;

    feature_split = fan.type == VertexClass::InteriorEdge;
    const int fa = fan.line_a, fb = fan.line_b;
    const bool adjacent = feature_split && (std::abs(fa - fb) == 1 || std::abs(fa - fb) == fan.k - 1);
    const bool split = feature_split && !adjacent ? d.splitLoop(loop, normal, tri, fa, fb) : d.splitLoop(loop, normal, tri);
    refusal = Refusal::NoSplit;
    if (!split)
        return false;

    // Each new triangle is compared with the old triangle nearest to its centroid (the one it
    // replaces there): it may turn by at most max_normal_angle, and never face away from the fan.
    old_fan.clear();
    for (int i = 0; i < fan.face_count; ++i)
    {
        const auto& f = d.faces_[fan.faces[i]];
        old_fan.push_back({d.positions_[f[0]], d.positions_[f[1]], d.positions_[f[2]]});
    }
    const float cos_limit = float(std::cos(d.options_.max_normal_angle * M_PI / 180.0));
    for (const auto& t : tri.triangles)
    {
        const glm::vec3 &a = d.positions_[t[0]], &b = d.positions_[t[1]], &c = d.positions_[t[2]];
        glm::vec3 n = glm::cross(b - a, c - a);
        float len = glm::length(n);
        refusal = Refusal::NormalFlip;
        if (len <= 0.0f || glm::dot(n, normal) <= 0.0f)
            return false;
        const glm::vec3 centre = (a + b + c) / 3.0f;
        float nearest = INFINITY;
        glm::vec3 old_normal(0.0f);
        for (const auto& o : old_fan)
        {
            glm::vec3 q = closestPointOnTriangle(centre, o[0], o[1], o[2]);
            float dist = glm::dot(q - centre, q - centre);
            if (dist < nearest)
                nearest = dist, old_normal = glm::cross(o[1] - o[0], o[2] - o[0]);
        }
        if (glm::dot(n, old_normal) < cos_limit * len * glm::length(old_normal))
            return false;
        refusal = Refusal::Quality;
        if (triangleQuality(a, b, c) < float(d.options_.min_triangle_quality))
            return false;
    }
    refusal = Refusal::DuplicateEdge;
    for (const auto& e : tri.diagonals)
        if (d.edgeExists(e[0], e[1]))
            return false;
    if (fan.closed && fan.k == 3 && d.faceExists(fan.ring[0], fan.ring[1], fan.ring[2]))
        return false; // the last face of a tetrahedron-like closed piece

    new_patch.clear();
    float carried = 0.0f;
    for (int i = 0; i < fan.face_count; ++i)
        carried = std::max(carried, d.face_error_[fan.faces[i]]);
    for (const auto& t : tri.triangles)
        new_patch.push_back({d.positions_[t[0]], d.positions_[t[1]], d.positions_[t[2]]});

    // Measured error: every original vertex removed so far over the fan, and v itself, against
    // the new patch; each goes to the new triangle nearest to it.
    error = 0.0f;
    auto track = [&](uint32_t point) {
        const glm::vec3& p = d.positions_[point];
        float best = INFINITY;
        uint32_t best_t = 0;
        for (uint32_t t = 0; t < new_patch.size(); ++t)
        {
            glm::vec3 q = closestPointOnTriangle(p, new_patch[t][0], new_patch[t][1], new_patch[t][2]);
            float dist = glm::dot(q - p, q - p);
            if (dist < best)
                best = dist, best_t = t;
        }
        assignment.push_back({point, best_t});
        error = std::max(error, best);
    };
    track(v.index);
    for (int i = 0; i < fan.face_count; ++i)
        for (uint32_t p = d.face_points_[fan.faces[i]]; p != kNoPoint; p = d.point_next_[p])
            track(p);
    error = std::sqrt(error);

    // The bound: how far the new patch strays from the old fan (at the new triangles' centroids
    // and edge midpoints, and at v), plus what the fan already carried.
    float local = distanceToTriangles(d.positions_[v.index], new_patch);
    for (const auto& t : new_patch)
    {
        local = std::max(local, distanceToTriangles((t[0] + t[1] + t[2]) / 3.0f, old_fan));
        for (int e = 0; e < 3; ++e)
            local = std::max(local, distanceToTriangles((t[e] + t[(e + 1) % 3]) * 0.5f, old_fan));
    }
    bound = std::max(carried + local, error);
    error = std::max(error, local);
    refusal = Refusal::ErrorLimit;
    if (double(bound) > d.max_error_)
        return false;
    return true;
}

namespace
{

uint32_t spreadBits(uint32_t x) // 10 bits -> every third bit of 30
{
    x &= 0x3ff;
    x = (x | (x << 16)) & 0x30000ff;
    x = (x | (x << 8)) & 0x300f00f;
    x = (x | (x << 4)) & 0x30c30c3;
    x = (x | (x << 2)) & 0x9249249;
    return x;
}

} // namespace

void Decimator::buildCoverSets(const std::vector<uint32_t>& alive, BaseMesh& base) const
{
    CoverSets& covers = base.covers;
    const uint32_t n = leaf_count_;

    // Morton order of the kept input triangles' centroids.
    Bounds box;
    std::vector<glm::vec3> centroid(n);
    const std::vector<uint8_t>& kept = leaf_kept_;
    for (uint32_t t = 0; t < n; ++t)
        if (kept[t])
        {
            const auto& v = input_faces_[t];
            centroid[t] = (positions_[v[0]] + positions_[v[1]] + positions_[v[2]]) / 3.0f;
            box.extend(centroid[t]);
        }
    glm::vec3 extent = glm::max(box.size(), glm::vec3(1e-30f));
    std::vector<std::pair<uint32_t, uint32_t>> keyed;
    keyed.reserve(n);
    for (uint32_t t = 0; t < n; ++t)
        if (kept[t])
        {
            glm::vec3 u = (centroid[t] - box.min) / extent * 1023.0f;
            uint32_t code = spreadBits(uint32_t(u.x)) | (spreadBits(uint32_t(u.y)) << 1) | (spreadBits(uint32_t(u.z)) << 2);
            keyed.push_back({code, t});
        }
    std::sort(keyed.begin(), keyed.end());
    covers.order.resize(keyed.size());
    covers.position.assign(n, UINT32_MAX);
    for (uint32_t p = 0; p < keyed.size(); ++p)
    {
        covers.order[p] = keyed[p].second;
        covers.position[keyed[p].second] = p;
    }

    // Each base triangle's cover: the leaves under its node, marked in a bit set over positions,
    // then read back as ranges. Nodes shared below are visited once per base triangle.
    const uint32_t merge_nodes = uint32_t(node_begin_.size());
    std::vector<uint32_t> node_stamp(merge_nodes, UINT32_MAX);
    std::vector<uint64_t> bits((keyed.size() + 63) / 64, 0);
    std::vector<uint32_t> stack;
    covers.range_offsets.push_back(0);
    for (uint32_t t = 0; t < alive.size(); ++t)
    {
        uint32_t lo_word = UINT32_MAX, hi_word = 0;
        stack.assign(1, face_cover_[alive[t]]);
        while (!stack.empty())
        {
            uint32_t node = stack.back();
            stack.pop_back();
            if (node < n)
            {
                uint32_t p = covers.position[node];
                bits[p >> 6] |= uint64_t(1) << (p & 63);
                lo_word = std::min(lo_word, p >> 6);
                hi_word = std::max(hi_word, p >> 6);
                continue;
            }
            uint32_t m = node - n;
            if (node_stamp[m] == t)
                continue;
            node_stamp[m] = t;
            uint32_t end = m + 1 < merge_nodes ? node_begin_[m + 1] : uint32_t(node_children_.size());
            for (uint32_t c = node_begin_[m]; c < end; ++c)
                stack.push_back(node_children_[c]);
        }
        // Runs of set bits -> ranges; the words are cleared on the way.
        bool open = false;
        uint32_t begin = 0;
        for (uint32_t w = lo_word; w <= hi_word && lo_word != UINT32_MAX; ++w)
        {
            uint64_t word = bits[w];
            bits[w] = 0;
            for (uint32_t b = 0; b < 64; ++b)
            {
                bool set = (word >> b) & 1;
                if (set != open)
                {
                    if (set)
                        begin = w * 64 + b;
                    else
                        covers.ranges.push_back({begin, w * 64 + b});
                    open = set;
                }
                if (!open && (word >> b) == 0)
                    break; // no more set bits in this word
            }
        }
        if (open)
            covers.ranges.push_back({begin, (hi_word + 1) * 64});
        covers.range_offsets.push_back(uint32_t(covers.ranges.size()));
        covers.bounds.push_back(nodeBounds(face_cover_[alive[t]]));
    }
}

BaseMesh Decimator::extract() const
{
    BaseMesh base;
    std::vector<uint32_t> remap(positions_.size(), UINT32_MAX);
    std::vector<uint32_t> alive;
    for (uint32_t f = 0; f < faces_.size(); ++f)
        if (face_alive_[f])
            alive.push_back(f);

    for (uint32_t f : alive)
        for (uint32_t v : faces_[f])
        {
            if (remap[v] == UINT32_MAX)
            {
                remap[v] = uint32_t(base.mesh.positions.size());
                base.mesh.positions.push_back(positions_[v]);
                base.source_vertex.push_back(v);
            }
            base.mesh.indices.push_back(remap[v]);
        }
    for (uint32_t v = 0; v < positions_.size(); ++v)
        if (remap[v] != UINT32_MAX)
            for (uint32_t w : feature_neighbours_[v])
                if (v < w && remap[w] != UINT32_MAX)
                    base.feature_edges.insert(base.feature_edges.end(), {remap[v], remap[w]});

    buildCoverSets(alive, base);
    for (uint32_t f : alive)
        base.triangle_error.push_back(face_error_[f]);
    return base;
}

} // namespace

BaseMesh decimate(const Mesh& input, const DecimateOptions& options, DecimateReport* report_out)
{
    auto start = std::chrono::steady_clock::now();
    DecimateReport report;
    Decimator decimator(input, options, report);
    decimator.run();
    BaseMesh base = decimator.extract();

    report.base_vertices = base.mesh.vertexCount();
    report.base_triangles = base.mesh.triangleCount();
    report.cover_total = base.covers.total();
    report.cover_ranges = base.covers.ranges.size();
    for (float e : base.triangle_error)
        report.error_bound = std::max(report.error_bound, double(e));
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (report_out)
        *report_out = report;
    return base;
}

size_t CoverSets::size(size_t t) const
{
    size_t count = 0;
    for (uint32_t r = range_offsets[t]; r < range_offsets[t + 1]; ++r)
        count += ranges[r].end - ranges[r].begin;
    return count;
}

size_t CoverSets::total() const
{
    size_t count = 0;
    for (const Range& r : ranges)
        count += r.end - r.begin;
    return count;
}

bool CoverSets::contains(size_t t, uint32_t input_triangle) const
{
    if (input_triangle >= position.size() || position[input_triangle] == UINT32_MAX)
        return false;
    const uint32_t p = position[input_triangle];
    const Range* first = ranges.data() + range_offsets[t];
    const Range* last = ranges.data() + range_offsets[t + 1];
    const Range* it = std::upper_bound(first, last, p, [](uint32_t x, const Range& r) { return x < r.end; });
    return it != last && it->begin <= p;
}

std::vector<VertexClass> classifyVertices(const Mesh& mesh, double feature_angle)
{
    DecimateOptions options;
    options.feature_angle = feature_angle;
    DecimateReport report;
    Decimator decimator(mesh, options, report);
    std::vector<VertexClass> classes(mesh.positions.size(), VertexClass::Complex);
    for (uint32_t v = 0; v < mesh.positions.size(); ++v)
        classes[v] = decimator.classify(v);
    return classes;
}

} // namespace wavelod
