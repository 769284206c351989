// Vertex decimation (Schroeder, Zarge, Lorensen 1992) with triangle cover sets (the wavelet LOD
// paper, section 2.2). See decimate.h for the outline; docs/decimation.md for the choices.
#include "decimate.h"

#include "bvh.h"
#include "cover_merge.h"
#include "error.h"
#include "huge_pages.h"
#include "mesh_report.h"
#include "nearest_triangle.h"
#include "parallel.h"
#include "patch_gap.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <memory>
#include <system_error>
#include <thread>
#include <utility>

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

uint32_t spreadBits(uint32_t x) // 10 bits -> every third bit of 30
{
    x &= 0x3ff;
    x = (x | (x << 16)) & 0x30000ff;
    x = (x | (x << 8)) & 0x300f00f;
    x = (x | (x << 4)) & 0x30c30c3;
    x = (x | (x << 2)) & 0x9249249;
    return x;
}

// 30-bit Morton code of a point in the unit cube.
uint32_t mortonCode(const glm::vec3& unit)
{
    glm::vec3 u = glm::clamp(unit, glm::vec3(0.0f), glm::vec3(1.0f)) * 1023.0f;
    return spreadBits(uint32_t(u.x)) | (spreadBits(uint32_t(u.y)) << 1) | (spreadBits(uint32_t(u.z)) << 2);
}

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

// A binary min-heap of vertices keyed by error, each vertex at most once, so that a new key moves
// the vertex instead of leaving a stale copy behind. Ties go to the lower vertex index, which
// keeps the result independent of insertion order. Keys live in the heap entries, so that sifting
// compares without chasing a vertex array (the heap holds every vertex of a million-triangle mesh).
// In flat mode (the regional removal) the keys are in a dense array instead, in no order.
class VertexHeap
{
public:
    void reset(size_t vertex_count)
    {
        heap_.clear();
        reserveHugePages(heap_, vertex_count);
        slot_.clear();
        reserveHugePages(slot_, vertex_count);
        slot_.assign(vertex_count, kAbsent);
    }

    // Of the heap: not for flat mode.
    bool empty() const { return heap_.empty(); }
    size_t size() const { return heap_.size(); }
    uint32_t top() const { return heap_[0].vertex; }
    float topKey() const { return heap_[0].key; }
    bool contains(uint32_t v) const { return slot_[v] != kAbsent; }

    // The i-th entry of the heap's array and its children's positions, for a best-first walk of
    // the smallest keys (see Decimator::unmeasuredAhead).
    uint32_t vertexAt(size_t i) const { return heap_[i].vertex; }
    float keyAt(size_t i) const { return heap_[i].key; }

    // Whether (key a, vertex va) comes before (key b, vertex b) in the heap's order.
    bool before(float a, uint32_t va, float b, uint32_t vb) const { return less({a, va}, {b, vb}); }

    // Flat mode (the regional removal, which takes keys block by block and needs no order): keys
    // in a dense array, no heap. unflatten() rebuilds the heap.
    void flatten()
    {
        flat_key_.assign(slot_.size(), 0.0f);
        for (const Entry& e : heap_)
        {
            flat_key_[e.vertex] = e.key;
            slot_[e.vertex] = kFlat;
        }
        heap_.clear();
    }
    void unflatten()
    {
        for (uint32_t v = 0; v < slot_.size(); ++v)
            if (slot_[v] == kFlat)
                heap_.push_back({flat_key_[v], v});
        std::make_heap(heap_.begin(), heap_.end(),
                       [this](const Entry& a, const Entry& b) { return less(b, a); });
        for (uint32_t i = 0; i < heap_.size(); ++i)
            slot_[heap_[i].vertex] = i;
        flat_key_ = std::vector<float>();
    }
    bool flat() const { return !flat_key_.empty(); }
    float flatKey(uint32_t v) const { return flat_key_[v]; } // of a vertex the queue contains
    // The smallest key in flat mode, INFINITY if none.
    float flatMin() const
    {
        float m = INFINITY;
        for (uint32_t v = 0; v < slot_.size(); ++v)
            if (slot_[v] == kFlat)
                m = std::min(m, flat_key_[v]);
        return m;
    }

    void set(uint32_t v, float key)
    {
        if (!flat_key_.empty())
        {
            flat_key_[v] = key;
            slot_[v] = kFlat;
            return;
        }
        if (slot_[v] == kAbsent)
        {
            slot_[v] = uint32_t(heap_.size());
            heap_.push_back({key, v});
            up(slot_[v]);
            return;
        }
        const uint32_t i = slot_[v];
        const Entry old = heap_[i];
        heap_[i].key = key;
        if (less(heap_[i], old))
            up(i);
        else
            down(i);
    }

    void erase(uint32_t v)
    {
        const uint32_t i = slot_[v];
        if (i == kAbsent)
            return;
        if (i == kFlat)
        {
            slot_[v] = kAbsent;
            return;
        }
        const Entry last = heap_.back();
        heap_.pop_back();
        slot_[v] = kAbsent;
        if (i == heap_.size())
            return;
        heap_[i] = last;
        slot_[last.vertex] = i;
        up(i);
        down(slot_[last.vertex]);
    }

private:
    static constexpr uint32_t kAbsent = UINT32_MAX;
    static constexpr uint32_t kFlat = UINT32_MAX - 1; // in flat mode: in the queue
    struct Entry
    {
        float key;
        uint32_t vertex;
    };

    bool less(const Entry& a, const Entry& b) const
    {
        return a.key != b.key ? a.key < b.key : a.vertex < b.vertex;
    }

    void up(uint32_t i)
    {
        const Entry e = heap_[i];
        while (i > 0)
        {
            const uint32_t parent = (i - 1) / 2;
            if (!less(e, heap_[parent]))
                break;
            heap_[i] = heap_[parent];
            slot_[heap_[i].vertex] = i;
            i = parent;
        }
        heap_[i] = e;
        slot_[e.vertex] = i;
    }
    void down(uint32_t i)
    {
        const Entry e = heap_[i];
        const size_t n = heap_.size();
        for (;;)
        {
            size_t child = 2 * size_t(i) + 1;
            if (child >= n)
                break;
            if (child + 1 < n && less(heap_[child + 1], heap_[child]))
                ++child;
            if (!less(heap_[child], e))
                break;
            heap_[i] = heap_[child];
            slot_[heap_[i].vertex] = i;
            i = uint32_t(child);
        }
        heap_[i] = e;
        slot_[e.vertex] = i;
    }

    std::vector<Entry> heap_;
    std::vector<uint32_t> slot_;  // vertex -> index in heap_, or kAbsent
    std::vector<float> flat_key_; // per vertex, in flat mode only
};

// A hint that *address will be read soon.
inline void prefetch(const void* address)
{
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(address);
#else
    (void)address;
#endif
}

// A removed vertex, listed on a face of the current mesh.
struct TrackedPoint
{
    glm::vec3 position;
    uint32_t vertex;
};

// A face seen from one of its corners: (v, next, prev) in winding order.
struct Corner
{
    uint32_t face, next, prev;
};

// The faces around each vertex. Most vertices keep a handful of faces all through the decimation,
// so each has a fixed slot of kInline corners in one array (vertices are in Morton order, so a
// fan's ring is near in memory); a vertex with more spills to a list of its own. The removal loop
// jumps around the mesh in error order and is bound by memory latency: a list per vertex on the
// heap costs a cache miss more per vertex visited. The spill lists are kept per half of the
// vertex order, so that the two halves' removals can run at once.
class CornerTable
{
public:
    // `split`: the first vertex of the second half (Decimator::half_).
    void reset(size_t vertex_count, uint32_t split)
    {
        split_ = split;
        count_.clear();
        reserveHugePages(count_, vertex_count);
        count_.assign(vertex_count, 0);
        inline_.clear();
        reserveHugePages(inline_, vertex_count * kInline);
        inline_.assign(vertex_count * kInline, Corner{});
        for (auto& list : spilled_)
            list.clear();
        spill_slot_.assign(vertex_count, kNone);
    }

    uint32_t size(uint32_t v) const { return count_[v]; }
    void prefetch(uint32_t v) const // v's inline corners (two cache lines)
    {
        const Corner* first = &inline_[size_t(v) * kInline];
        wavelod::prefetch(first);
        wavelod::prefetch(first + kInline - 1);
    }
    bool empty(uint32_t v) const { return count_[v] == 0; }
    const Corner* begin(uint32_t v) const
    {
        return spill_slot_[v] == kNone ? &inline_[size_t(v) * kInline] : spilledOf(v).data();
    }
    const Corner* end(uint32_t v) const { return begin(v) + count_[v]; }

    void push(uint32_t v, const Corner& c)
    {
        if (spill_slot_[v] == kNone && count_[v] == kInline)
        {
            const Corner* first = &inline_[size_t(v) * kInline];
            auto& lists = spilled_[v >= split_];
            lists.emplace_back(first, first + kInline);
            spill_slot_[v] = uint32_t(lists.size() - 1);
        }
        if (spill_slot_[v] != kNone)
            spilledOf(v).push_back(c);
        else
            inline_[size_t(v) * kInline + count_[v]] = c;
        ++count_[v];
    }

    // Removes v's corner on `face`, keeping the others in order.
    void erase(uint32_t v, uint32_t face)
    {
        Corner* first = const_cast<Corner*>(begin(v));
        Corner* last = first + count_[v];
        Corner* it = std::find_if(first, last, [&](const Corner& c) { return c.face == face; });
        if (it == last)
            return;
        std::copy(it + 1, last, it);
        --count_[v];
        if (spill_slot_[v] != kNone)
            spilledOf(v).pop_back();
    }

private:
    std::vector<Corner>& spilledOf(uint32_t v) { return spilled_[v >= split_][spill_slot_[v]]; }
    const std::vector<Corner>& spilledOf(uint32_t v) const { return spilled_[v >= split_][spill_slot_[v]]; }

    static constexpr uint32_t kInline = 8;
    static constexpr uint32_t kNone = UINT32_MAX;
    std::vector<uint32_t> count_;
    std::vector<Corner> inline_;
    std::vector<std::vector<Corner>> spilled_[2]; // rare: vertices that once had more than kInline
    std::vector<uint32_t> spill_slot_;            // into the spill lists of v's half
    uint32_t split_ = 0;
};

constexpr float kMaxCoordinate = 1e18f;

class Decimator
{
    struct Part; // what each removal thread keeps of its own (below)

public:
    // `removing`: run() will follow (else only classify(): no index for the cover sets).
    Decimator(const Mesh& input, const DecimateOptions& options, DecimateReport& report, bool removing = true)
        : options_(options), report_(report), input_positions_(input.positions)
    {
        const std::vector<uint32_t> kept = cleanInput(input);
        // The mesh and its feature edges, and beside them the input triangles' Morton order (the
        // cover merges need it from the first removal on).
        auto mesh = [&]
        {
            addInputFaces(kept);
            markFeatures();
        };
        if (removing && threadCount(options_.threads, 2) > 1)
            runParts(2, [&](unsigned part, unsigned) { part == 0 ? mesh() : indexOrder(); });
        else
            mesh();
    }

    void run()
    {
        const double diagonal = diagonal_;
        size_t target = options_.target_triangles;
        if (options_.target_ratio > 0.0)
        {
            size_t by_ratio = size_t(std::ceil(options_.target_ratio * double(alive_faces_)));
            if (options_.max_ratio_triangles > 0)
                by_ratio = std::min(by_ratio, options_.max_ratio_triangles);
            target = std::max(target, by_ratio);
        }
        const double max_error = options_.max_error > 0.0 ? options_.max_error * diagonal : INFINITY;
        max_error_ = max_error;
        const size_t start_faces = alive_faces_;

        // Keys start as cheap estimates. When the vertex on top is not measured yet, it and the
        // next few unmeasured vertices in key order are measured (their removals planned, on both
        // cores) and re-keyed by the measured error; a measured vertex that comes to the top goes,
        // with the plan made for it. A vertex whose fan changes keeps its key, loses its plan and
        // is measured again when it comes up.
        report_.stop = StopReason::NoCandidates;
        progress_start_ = start_faces;
        progress_target_ = target;
        for (Part& part : parts_)
            part.plans.init(kPlanCache, positions_.size());
        // The arenas at their largest (see pointsOverfull), so that outside the regional rounds
        // they never move or grow (only what is touched is memory).
        const size_t most_points = 4 * positions_.size() + (1u << 20) + kMaxRing * kMaxRing;
        for (int a = 0; a < 2; ++a)
        {
            reserveHugePages(points_[a], most_points);
            reserveHugePages(points_spare_[a], most_points);
        }
        uint32_t batch[kBatch];
        // Region by region while the errors are small (see DecimateOptions::regional_min_vertices):
        // the first threshold is the lower quartile of the seed keys.
        const size_t regional_end =
            std::max(target > SIZE_MAX / kRegionalEndFactor ? SIZE_MAX : target * kRegionalEndFactor,
                     start_faces / 32);
        if (positions_.size() >= options_.regional_min_vertices && !queue_.empty() &&
            alive_faces_ > regional_end)
        {
            std::vector<float> keys(queue_.size());
            for (size_t i = 0; i < keys.size(); ++i)
                keys[i] = queue_.keyAt(i);
            std::nth_element(keys.begin(), keys.begin() + long(keys.size() / 4), keys.end());
            const float first = keys[keys.size() / 4];
            if (double(first) < max_error)
            {
                startMerges(); // the halves merge their covers as they go
                queue_.flatten();
                removeRegionally(first > 0.0f ? first : FLT_MIN, regional_end);
                queue_.unflatten();
                report_.regional_removed = parts_[0].removed + parts_[1].removed;
            }
        }
        search_wanted_.store(true, std::memory_order_release);
        nextEpoch();
        while (!queue_.empty())
        {
            if (aliveFaces() <= target)
            {
                report_.stop = StopReason::TargetTriangles;
                break;
            }
            const uint32_t v = queue_.top();
            if (measured_[v])
            {
                if (double(queue_.topKey()) > max_error)
                {
                    report_.stop = StopReason::MaxError;
                    break;
                }
                removeMeasured(parts_[0], v);
                continue;
            }

            measureAndKey(parts_[0], batch, unmeasuredAhead(batch, kBatch));
        }
        settleFaces();
        for (const Part& part : parts_)
        {
            report_.removed_vertices += part.removed;
            report_.plans += part.plans_made;
            for (size_t r = 0; r < kRefusalCount; ++r)
                report_.refused[r] += part.refused[r];
        }
        if (queue_.empty() && alive_faces_ <= target)
            report_.stop = StopReason::TargetTriangles;
        else if (queue_.empty() && report_.refused[size_t(Refusal::ErrorLimit)] > 0)
            report_.stop = StopReason::MaxError;
    }

    ~Decimator() { stopWorker(); }

    // Each vertex's class and first key (a cheap estimate). On both cores, before the second
    // thread starts its own work: the fans and estimates only read the mesh.
    void seed()
    {
        const uint32_t n = uint32_t(positions_.size());
        queue_.reset(n);
        measured_.assign(n, 0);
        constexpr uint8_t kNoFaces = 0xff;
        std::vector<uint8_t> classes(n, kNoFaces);
        std::vector<float> keys(n, 0.0f);
        runParts(threadCount(options_.threads, n, 1u << 16),
                 [&](unsigned part, unsigned parts)
                 {
                     const uint32_t begin = uint32_t(uint64_t(n) * part / parts);
                     const uint32_t end = uint32_t(uint64_t(n) * (part + 1) / parts);
                     for (uint32_t v = begin; v < end; ++v)
                     {
                         if (vertex_faces_.empty(v))
                             continue;
                         Fan fan;
                         buildFan(VertexId{v}, fan);
                         classes[v] = uint8_t(fan.type);
                         if (removable(fan.type) && !pinned_[v])
                             keys[v] = estimate(VertexId{v}, fan);
                     }
                 });
        for (uint32_t v = 0; v < n; ++v)
        {
            if (classes[v] == kNoFaces)
                continue;
            const VertexClass type = VertexClass(classes[v]);
            ++report_.vertex_classes[size_t(type)];
            if (removable(type) && !pinned_[v])
                queue_.set(v, keys[v]);
        }
    }

    // Starts the second thread (when there are two): it removes the second half of the mesh in
    // the regional rounds (sweepHalves), plans removals ahead elsewhere (see measure), merges
    // cover sets (see CoverDag) as the removals make them, and after the regional rounds builds
    // the closure's index (indexSearch).
    void startWorker()
    {
        dag_.reset(leaf_count_, positions_.size(), positions_.size() * kMaxRing);
        if (!input_index_.order.empty()) // worked out during set-up
            startMerges();
        reserveHugePages(node_faces_, positions_.size());
        node_faces_.assign(positions_.size(), 0);
        reserveHugePages(node_shared_, positions_.size());
        node_shared_.assign(positions_.size(), 0);
        if (threadCount(options_.threads, 2) > 1)
        {
            two_threads_ = true; // before the worker starts: it reads it too
            try
            {
                worker_ = std::thread([this] { workerLoop(); });
            }
            catch (const std::system_error&)
            {
                // No thread to be had: everything runs on this one.
                two_threads_ = false;
            }
        }
    }

    BaseMesh extract();

    VertexClass classifyInput(uint32_t input_vertex) const
    {
        return classify(input_to_internal_[input_vertex]);
    }

    VertexClass classify(uint32_t v) const
    {
        Fan fan;
        buildFan(VertexId{v}, fan);
        return fan.type;
    }

private:
    // ---- set-up ----

    // Checks the input, renumbers its vertices and finds the triangles to keep (returned, in
    // input order).
    std::vector<uint32_t> cleanInput(const Mesh& input)
    {
        report_.input_vertices = input.positions.size();
        report_.input_triangles = input.triangleCount();
        leaf_count_ = uint32_t(input.triangleCount());
        // Squared distances (and the squared areas of the quality test) must stay within float:
        // past 1e18 they overflow and every comparison of them fails.
        for (size_t v = 0; v < input.positions.size(); ++v)
        {
            const glm::vec3& p = input.positions[v];
            for (int k = 0; k < 3; ++k)
                if (!(std::fabs(p[k]) <= kMaxCoordinate))
                    throw Error("vertex " + std::to_string(v) + " lies at " +
                                (std::isfinite(p[k]) ? "a coordinate beyond 1e18"
                                                     : "a coordinate that is not a finite number") +
                                " (the decimation measures squared distances in float)");
        }

        if (input.triangleCount() == 0)
            throw Error("the mesh has no triangles with three distinct corners");
        for (size_t i = 0; i < input.triangleCount() * 3; ++i)
            if (input.indices[i] >= input.positions.size())
                throw Error("triangle " + std::to_string(i / 3) + " refers to vertex " +
                            std::to_string(input.indices[i]) + " of " +
                            std::to_string(input.positions.size()));
        // The triangles to keep (findKept) and the vertices' new order (renumber)
        // need only the input: with two threads they are worked out at once (a third of the
        // set-up's time on a million triangles).
        std::vector<uint32_t> kept;
        size_t degenerate = 0, duplicate = 0;
        auto findKept = [&]
        {
            // Drop repeated-corner triangles and every repeat of a triangle on the same three
            // vertices (the first in input order stays). The triangles are bucketed by their
            // smallest corner (a counting sort, which keeps input order) and each bucket sorted by
            // the other two, so that a repeat follows its first.
            const uint32_t triangles = uint32_t(input.triangleCount());
            std::vector<std::array<uint32_t, 3>> corners;
            assignHugePages(corners, triangles);
            std::vector<uint32_t> bucket_start;
            assignHugePages(bucket_start, input.positions.size() + 1, 0u);
            for (uint32_t t = 0; t < triangles; ++t)
            {
                std::array<uint32_t, 3> v = {input.indices[t * 3], input.indices[t * 3 + 1],
                                             input.indices[t * 3 + 2]};
                std::sort(v.begin(), v.end());
                if (v[0] == v[1] || v[1] == v[2])
                {
                    ++degenerate;
                    v[0] = UINT32_MAX;
                }
                else
                    ++bucket_start[v[0] + 1];
                corners[t] = v;
            }
            for (size_t i = 1; i < bucket_start.size(); ++i)
                bucket_start[i] += bucket_start[i - 1];
            struct Entry
            {
                uint32_t b, c, t;
                bool operator<(const Entry& o) const
                {
                    return b != o.b ? b < o.b : c != o.c ? c < o.c : t < o.t;
                }
            };
            std::vector<Entry> entries;
            assignHugePages(entries, triangles - degenerate);
            {
                std::vector<uint32_t> next(bucket_start.begin(), bucket_start.end() - 1);
                for (uint32_t t = 0; t < triangles; ++t)
                    if (corners[t][0] != UINT32_MAX)
                        entries[next[corners[t][0]]++] = {corners[t][1], corners[t][2], t};
            }
            std::vector<uint8_t> first;
            assignHugePages(first, triangles, uint8_t(0));
            for (size_t v = 0; v + 1 < bucket_start.size(); ++v)
            {
                Entry* begin = entries.data() + bucket_start[v];
                Entry* end = entries.data() + bucket_start[v + 1];
                if (end - begin > 1)
                    std::sort(begin, end);
                for (Entry* e = begin; e != end; ++e)
                {
                    if (e != begin && e->b == e[-1].b && e->c == e[-1].c)
                        ++duplicate;
                    else
                        first[e->t] = 1;
                }
            }
            reserveHugePages(kept, entries.size() - duplicate);
            for (uint32_t t = 0; t < input.triangleCount(); ++t)
                if (first[t])
                    kept.push_back(t);
        };
        // Vertices are renumbered in Morton order of their positions: removals follow the error,
        // which jumps around the mesh, and neighbours in space should be neighbours in memory.
        auto renumber = [&]
        {
            Bounds box;
            for (const glm::vec3& p : input.positions)
                box.extend(p);
            const glm::vec3 extent = glm::max(box.size(), glm::vec3(1e-30f));
            // A mesh far larger or smaller than a unit is worked on scaled by a power of two (the
            // tests of the removals have tolerances and squared terms that a diagonal of 1e10 or
            // 1e-10 overflows or underflows; scaling by 2^k changes no other rounding). Meshes
            // within 2^-8 to 2^8 are left as they are, and the output is in the input's units.
            const double size = glm::length(glm::dvec3(box.size()));
            if (size > 0.0 && std::isfinite(size))
            {
                const int k = std::ilogb(size);
                if (k > 8 || k < -8)
                    scale_ = std::ldexp(1.0f, -k);
            }
            // Scaled up, a tiny mesh far from the origin could leave the range checked above.
            const float farthest = std::max(glm::length(box.min), glm::length(box.max));
            if (!(farthest * scale_ <= kMaxCoordinate))
            {
                char what[96];
                std::snprintf(what, sizeof(what), " (%.3g across, %.3g from the origin)", size,
                              double(farthest));
                throw Error(std::string("the mesh is too small for how far it lies from the origin") + what);
            }
            std::vector<std::pair<uint32_t, uint32_t>> keyed;
            assignHugePages(keyed, input.positions.size());
            for (uint32_t v = 0; v < input.positions.size(); ++v)
                keyed[v] = {mortonCode((input.positions[v] - box.min) / extent), v};
            std::sort(keyed.begin(), keyed.end());
            assignHugePages(internal_to_input_, keyed.size());
            assignHugePages(input_to_internal_, keyed.size());
            reserveHugePages(positions_, keyed.size());
            positions_.resize(keyed.size());
            for (uint32_t i = 0; i < keyed.size(); ++i)
            {
                internal_to_input_[i] = keyed[i].second;
                input_to_internal_[keyed[i].second] = i;
                positions_[i] = input.positions[keyed[i].second] * scale_;
            }
        };
        if (threadCount(options_.threads, 2) > 1)
            runParts(2, [&](unsigned part, unsigned) { part == 0 ? renumber() : findKept(); });
        else
        {
            findKept();
            renumber();
        }
        report_.dropped_degenerate = degenerate;
        report_.dropped_duplicate = duplicate;
        if (kept.empty())
            throw Error("the mesh has no triangles with three distinct corners");
        half_ = uint32_t(positions_.size() / 2);
        vertex_faces_.reset(positions_.size(), half_);
        assignHugePages(feature_neighbours_, positions_.size());
        has_features_.assign(positions_.size(), 0);
        removed_.assign(positions_.size(), 0);
        // Removals reuse their faces' slots, so the face arrays never outgrow the input's count.
        reserveHugePages(faces_, kept.size());
        reserveHugePages(face_data_, kept.size());
        reserveHugePages(face_serial_, kept.size());
        assignHugePages(input_faces_, leaf_count_);
        assignHugePages(leaf_kept_, leaf_count_, uint8_t(0));
        for (uint32_t t = 0; t < leaf_count_; ++t)
            input_faces_[t] = {input_to_internal_[input.indices[t * 3]],
                               input_to_internal_[input.indices[t * 3 + 1]],
                               input_to_internal_[input.indices[t * 3 + 2]]};
        for (uint32_t t : kept)
            leaf_kept_[t] = 1;
        for (unsigned p = 0; p < 2; ++p)
            parts_[p].index = p;
        return kept;
    }

    void addInputFaces(const std::vector<uint32_t>& kept)
    {
        for (uint32_t t : kept)
            addFace(parts_[0], input_faces_[t], 0.0f, t);
        settleFaces();

        Bounds bounds;
        for (const auto& f : faces_)
            for (uint32_t v : f)
                bounds.extend(positions_[v]);
        diagonal_ = bounds.diagonal();
        report_.diagonal = diagonal_ / double(scale_);
    }

    // Feature edges: two-face edges whose dihedral angle exceeds the feature angle. Each edge
    // (a, b), a < b, is found from a's corners: its faces are those whose corner at a has b as
    // next or previous vertex. Found in (a, b) order.
    void markFeatures()
    {
        const float cos_limit = float(std::cos(options_.feature_angle * M_PI / 180.0));
        std::vector<std::pair<uint32_t, uint32_t>> around; // (b, face) for the edges (a, b > a)
        std::vector<uint32_t> on_shared_edges;             // faces of edges with three or more
        for (uint32_t a = 0; a < positions_.size(); ++a)
        {
            around.clear();
            for (const Corner* c = vertex_faces_.begin(a); c != vertex_faces_.end(a); ++c)
            {
                if (c->next > a)
                    around.push_back({c->next, c->face});
                if (c->prev > a)
                    around.push_back({c->prev, c->face});
            }
            std::sort(around.begin(), around.end());
            for (size_t i = 0; i < around.size();)
            {
                size_t j = i;
                while (j < around.size() && around[j].first == around[i].first)
                    ++j;
                if (j - i > 2)
                    for (size_t k = i; k < j; ++k)
                        on_shared_edges.push_back(around[k].second);
                if (j - i == 2)
                {
                    const glm::vec3 n1 = faceNormal(around[i].second), n2 = faceNormal(around[i + 1].second);
                    const float l1 = glm::length(n1), l2 = glm::length(n2);
                    if (l1 > 0.0f && l2 > 0.0f && glm::dot(n1, n2) < cos_limit * l1 * l2)
                    {
                        const uint32_t b = around[i].first;
                        addFeature(a, b);
                        input_features_.insert(input_features_.end(),
                                               {internal_to_input_[a], internal_to_input_[b]});
                        ++report_.feature_edges;
                    }
                }
                i = j;
            }
        }
        // The triangles on an edge of three or more stay input triangles, and so do their
        // neighbours: the runtime never refines them (a vertex on such an edge would open the
        // sheets against each other), nor, at the first level, the halves of the triangles next to
        // them. So the vertices of those triangles and their neighbours are never removed.
        pinned_.assign(positions_.size(), 0);
        for (uint32_t f : on_shared_edges)
            for (uint32_t x : faces_[f])
            {
                pinned_[x] = 1;
                for (const Corner* c = vertex_faces_.begin(x); c != vertex_faces_.end(x); ++c)
                    pinned_[c->next] = pinned_[c->prev] = 1;
            }
    }

    // ---- mesh state ----

    glm::vec3 faceNormal(uint32_t f) const // not normalised: twice the area
    {
        const auto& v = faces_[f];
        return glm::cross(positions_[v[1]] - positions_[v[0]], positions_[v[2]] - positions_[v[0]]);
    }

    // Adds a face in the slot of a face the part's removal killed (so that a fan's faces stay
    // near each other in memory) or at the end; returns its id.
    uint32_t addFace(Part& part, const std::array<uint32_t, 3>& f, float error, uint32_t cover)
    {
        uint32_t id;
        const FaceData data = {error, cover, 0, 0, 1, uint16_t(faceHalf(f))};
        if (!part.free_faces.empty())
        {
            id = part.free_faces.back();
            part.free_faces.pop_back();
            faces_[id] = f;
            face_data_[id] = data;
            face_serial_[id] = part.serial++;
        }
        else
        {
            id = uint32_t(faces_.size());
            faces_.push_back(f);
            face_data_.push_back(data);
            face_serial_.push_back(part.serial++);
        }
        for (int k = 0; k < 3; ++k)
            vertex_faces_.push(f[k], {id, f[(k + 1) % 3], f[(k + 2) % 3]});
        ++part.faces;
        return id;
    }

    void killFace(Part& part, FaceId f)
    {
        face_data_[f.index].alive = 0;
        for (uint32_t v : faces_[f.index])
            vertex_faces_.erase(v, f.index);
        part.free_faces.push_back(f.index);
        --part.faces;
    }

    // A new phase of the removal: the parts' serials start again after every serial so far.
    void nextEpoch()
    {
        ++epoch_;
        for (unsigned p = 0; p < 2; ++p)
            parts_[p].serial = (epoch_ << 33) | (uint64_t(p) << 32);
    }

    // The parts' face counts go into alive_faces_ (when no part is removing).
    void settleFaces()
    {
        for (Part& part : parts_)
        {
            alive_faces_ = size_t(int64_t(alive_faces_) + part.faces);
            part.faces = 0;
        }
    }

    void addFeature(uint32_t a, uint32_t b)
    {
        feature_neighbours_[a].push_back(b);
        feature_neighbours_[b].push_back(a);
        has_features_[a] = has_features_[b] = 1;
    }

    void removeFeature(uint32_t a, uint32_t b)
    {
        auto drop = [](std::vector<uint32_t>& list, uint32_t x)
        {
            auto it = std::find(list.begin(), list.end(), x);
            if (it != list.end())
                list.erase(it);
        };
        drop(feature_neighbours_[a], b);
        drop(feature_neighbours_[b], a);
        has_features_[a] = !feature_neighbours_[a].empty();
        has_features_[b] = !feature_neighbours_[b].empty();
    }

    bool isFeature(uint32_t a, uint32_t b) const
    {
        if (!has_features_[a])
            return false;
        const auto& list = feature_neighbours_[a];
        return std::find(list.begin(), list.end(), b) != list.end();
    }

    // An edge (a, b) on some face other than those listed.
    bool edgeExists(uint32_t a, uint32_t b) const
    {
        for (const Corner* c = vertex_faces_.begin(a); c != vertex_faces_.end(a); ++c)
            if (c->next == b || c->prev == b)
                return true;
        return false;
    }

    bool faceExists(uint32_t a, uint32_t b, uint32_t c) const
    {
        for (const Corner* k = vertex_faces_.begin(a); k != vertex_faces_.end(a); ++k)
            if ((k->next == b && k->prev == c) || (k->next == c && k->prev == b))
                return true;
        return false;
    }

    // ---- classification ----

    // Orders the faces around v into a fan and classifies v.
    void buildFan(VertexId vid, Fan& fan) const
    {
        const uint32_t v = vid.index;
        const Corner* faces = vertex_faces_.begin(v);
        fan = Fan();
        const int n = int(vertex_faces_.size(v));
        if (n == 0 || n >= kMaxRing)
            return; // Complex: nothing to do, or too big a hole

        // Each face (v, a, b) contributes the link edge a -> b.
        uint32_t from[kMaxRing], to[kMaxRing];
        for (int i = 0; i < n; ++i)
        {
            from[i] = faces[size_t(i)].next;
            to[i] = faces[size_t(i)].prev;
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
            fan.faces[fan.face_count++] = faces[size_t(current)].face;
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
        const glm::vec3& p = positions_[v.index];
        for (int i = 0; i < fan.face_count; ++i) // face i is (v, ring[i], ring[i + 1 mod k])
        {
            const glm::vec3& a = positions_[fan.ring[i]];
            const glm::vec3& b = positions_[fan.ring[(i + 1) % fan.k]];
            glm::vec3 n = glm::cross(a - p, b - p);
            float w = glm::length(n);
            normal += n;
            centroid += (p + a + b) * (w / 3.0f);
            area += w;
        }
        centroid = area > 0.0f ? centroid / area : p;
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

    // The fan of v changed: its key is stale. A vertex out of the queue (refused, or not removable
    // before) comes back at the current error level, to be measured soon.
    void touch(Part& part, uint32_t v)
    {
        if (removed_[v] || vertex_faces_.empty(v) || pinned_[v])
            return;
        measured_[v] = 0;
        planCache(v).release(v);
        if (!queue_.contains(v))
        {
            queue_.set(v, part.level);
            if (queue_.flat())
                part.joined.push_back(v);
        }
    }

    // ---- hole filling by recursive loop splitting ----

    // Splits loop (vertex ids in winding order) by the plane through a split line and `normal`;
    // picks the split with the best aspect ratio (smallest distance of a loop vertex to the
    // plane over the split length), recursing on both halves.
    bool splitLoop(const uint32_t* loop, int n, const glm::vec3& normal, Triangulation& out,
                   int forced_a = -1, int forced_b = -1) const
    {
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
                if (forced_a >= 0 &&
                    !(i == std::min(forced_a, forced_b) && j == std::max(forced_a, forced_b)))
                    continue;
                const glm::vec3 pi = positions_[loop[i]], pj = positions_[loop[j]];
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
                    float s = glm::dot(positions_[loop[m]] - pi, split_normal);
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
        // loop[i..j] and loop[j..n) + loop[0..i], both keeping the winding.
        uint32_t second[kMaxRing];
        int second_n = 0;
        for (int m = best_j; m < n; ++m)
            second[second_n++] = loop[m];
        for (int m = 0; m <= best_i; ++m)
            second[second_n++] = loop[m];
        out.diagonals.push_back({loop[best_i], loop[best_j]});
        return splitLoop(loop + best_i, best_j - best_i + 1, normal, out) &&
               splitLoop(second, second_n, normal, out);
    }

    // ---- removal ----

    // A proven bound of how far the new triangles stray from the fan they replace, both ways
    // (patch_gap.h). A crease vertex's fan is also measured side by side: each side is an open
    // piece closed by the new crease edge.
    double removalGap(VertexId v, const Fan& fan, const Triangulation& tri) const
    {
        const int k = fan.k;
        auto ringIndex = [&](uint32_t id)
        {
            for (int i = 0; i < k; ++i)
                if (fan.ring[i] == id)
                    return i;
            return -1;
        };
        // The new triangles and diagonals as ring positions.
        const int triangle_count = int(tri.triangles.size()), diagonal_count = int(tri.diagonals.size());
        int new_triangles[kMaxRing][3], diagonals[kMaxRing][2];
        for (int t = 0; t < triangle_count; ++t)
            for (int c = 0; c < 3; ++c)
                new_triangles[t][c] = ringIndex(tri.triangles[t][c]);
        for (int e = 0; e < diagonal_count; ++e)
            for (int c = 0; c < 2; ++c)
                diagonals[e][c] = ringIndex(tri.diagonals[e][c]);

        // The piece of ring positions first, first + 1, ... (around the ring), count of them.
        auto piece = [&](int first, int count, bool closed)
        {
            int local[kMaxRing];
            std::fill(local, local + k, -1);
            glm::vec3 chain[kMaxRing];
            for (int j = 0; j < count; ++j)
            {
                local[(first + j) % k] = j;
                chain[j] = positions_[fan.ring[(first + j) % k]];
            }
            auto at = [&](int ring_position)
            {
                return ring_position >= 0 ? local[ring_position] : -1;
            };
            std::array<uint8_t, 3> triangles[kMaxRing];
            std::array<uint8_t, 2> edges[kMaxRing];
            FanPiece fp;
            fp.centre = positions_[v.index];
            fp.chain = chain;
            fp.count = count;
            fp.closed = closed;
            fp.triangles = triangles;
            fp.edges = edges;
            for (int t = 0; t < triangle_count; ++t)
            {
                const int a = at(new_triangles[t][0]), b = at(new_triangles[t][1]),
                          c = at(new_triangles[t][2]);
                if (a >= 0 && b >= 0 && c >= 0)
                    triangles[fp.triangle_count++] = {uint8_t(a), uint8_t(b), uint8_t(c)};
            }
            for (int e = 0; e < diagonal_count; ++e)
            {
                const int a = at(diagonals[e][0]), b = at(diagonals[e][1]);
                if (a < 0 || b < 0)
                    continue;
                if (!closed && std::min(a, b) == 0 && std::max(a, b) == count - 1)
                    continue; // the closing edge
                edges[fp.edge_count++] = {uint8_t(a), uint8_t(b)};
            }
            return patchGap(fp);
        };

        const double whole = piece(0, k, fan.closed);
        if (fan.type != VertexClass::InteriorEdge)
            return whole;
        // A crease sharp enough to fold over the fan's plane is better measured side by side. Both
        // are bounds, so the smaller one holds (the whole fan has no closing strip to pay).
        const int lo = std::min(fan.line_a, fan.line_b), hi = std::max(fan.line_a, fan.line_b);
        double a, b;
        if (hi == lo + 1) // one old triangle on one side
            a = piece(lo, 2, false), b = piece(hi, k, false);
        else if (lo == 0 && hi == k - 1)
            a = piece(k - 1, 2, false), b = piece(0, k, false);
        else
            a = piece(lo, hi - lo + 1, false), b = piece(hi, k - hi + lo + 1, false);
        const double sides = a >= 0.0 && b >= 0.0 ? std::max(a, b) : -1.0;
        if (whole >= 0.0 && sides >= 0.0)
            return std::min(whole, sides);
        return std::max(whole, sides);
    }

    Bounds leafBounds(uint32_t leaf) const
    {
        Bounds box;
        for (uint32_t v : input_faces_[leaf])
            box.extend(positions_[v]);
        return box;
    }

    // What planning a removal works in, one per thread: a plan made on one core and applied on
    // the other should carry only its results across.
    struct PlanScratch
    {
        std::vector<std::array<glm::vec3, 3>> old_fan, new_patch;
        NearestTriangle old_near, new_near; // the same, set up for queries
    };

    // A removal worked out but not applied: the fan, the hole's triangulation, the measured error
    // and the bound the new triangles will carry.
    struct Plan
    {
        VertexId vertex{0};
        Fan fan;
        Triangulation tri;
        bool feature_split = false;
        float error = 0.0f;         // largest distance of the original vertices over the fan to the new patch
        float bound = 0.0f;         // conservative bound of the new triangles' distance to the input
        float measured = 0.0f;      // the largest distance of the tracked points to the new patch
        float carried = 0.0f;       // the largest bound of the fan's triangles
        bool bound_pending = false; // `bound` is yet to be worked out (finishBound)
        bool prepared = false;      // the last prepare() succeeded
        Refusal why_not = Refusal::NotRemovable;                   // else why not
        std::vector<std::pair<TrackedPoint, uint32_t>> assignment; // original vertex -> new triangle

        bool prepare(const Decimator& d, VertexId v, Refusal& refusal, PlanScratch& scratch);
        // Works out `bound` for a prepared plan whose fan is as it was; false refuses the removal.
        bool finishBound(const Decimator& d, Refusal& refusal);
        // The checks that look beyond the fan: the hole's new edges must not exist elsewhere.
        // A removal away from the fan can change their outcome without touching the fan's
        // vertices, so a kept plan is checked again before it is applied.
        bool connectivityAllows(const Decimator& d, Refusal& refusal) const;
    };

    // ---- measuring ahead ----

    static constexpr int kBatch = 8;                 // vertices measured together
    static constexpr uint32_t kRegionShift = 10;     // regions of 1,024 vertices (regional_min_vertices)
    static constexpr size_t kRegionalEndFactor = 16; // regional removal down to 16 times the target
    static constexpr size_t kPlanCache = 256; // plans kept per half for measured vertices (in key order)
    // From the regional phase on: a block's measuring takes at most a block's worth of slots.
    static constexpr size_t kRegionalPlanCache = 2 << kRegionShift;
    static_assert(kRegionalPlanCache < (1u << 16), "a job's count is packed in 16 bits (claim)");

    // Plans of measured vertices, kept until the vertex goes or its fan changes. Slots are taken
    // round robin, so the oldest plan gives way (its vertex is planned again when it comes up).
    class PlanCache
    {
    public:
        void init(size_t slots, size_t vertex_count)
        {
            plans_.assign(slots, Plan());
            owner_.assign(slots, kNoPoint);
            slot_of_.assign(vertex_count, kNoPoint);
            next_ = 0;
        }
        Plan* find(uint32_t v) { return slot_of_[v] == kNoPoint ? nullptr : &plans_[slot_of_[v]]; }
        Plan* acquire(uint32_t v)
        {
            release(v);
            const uint32_t s = next_;
            next_ = uint32_t((next_ + 1) % plans_.size());
            if (owner_[s] != kNoPoint)
                slot_of_[owner_[s]] = kNoPoint;
            owner_[s] = v;
            slot_of_[v] = s;
            return &plans_[s];
        }
        void release(uint32_t v)
        {
            if (slot_of_.empty() || slot_of_[v] == kNoPoint)
                return;
            owner_[slot_of_[v]] = kNoPoint;
            slot_of_[v] = kNoPoint;
        }

    private:
        std::vector<Plan> plans_;
        std::vector<uint32_t> owner_;   // slot -> vertex
        std::vector<uint32_t> slot_of_; // vertex -> slot
        uint32_t next_ = 0;
    };

    // Up to `limit` unmeasured vertices among the smallest keys, in key order, the top first: a
    // best-first walk of the heap's tree that leaves the heap alone.
    int unmeasuredAhead(uint32_t* out, int limit) const
    {
        struct Candidate
        {
            float key;
            uint32_t vertex;
            size_t index;
        };
        constexpr int kVisits = 4 * kBatch;
        // A min-heap of the walk's frontier by (key, vertex), the heap's own order.
        auto after = [this](const Candidate& a, const Candidate& b)
        {
            return queue_.before(b.key, b.vertex, a.key, a.vertex);
        };
        Candidate open[2 * kVisits + 1];
        int open_count = 0, count = 0;
        open[open_count++] = {queue_.keyAt(0), queue_.vertexAt(0), 0};
        for (int visit = 0; visit < kVisits && open_count > 0 && count < limit; ++visit)
        {
            std::pop_heap(open, open + open_count, after);
            const Candidate c = open[--open_count];
            if (!measured_[c.vertex])
                out[count++] = c.vertex;
            for (size_t child = 2 * c.index + 1; child <= 2 * c.index + 2; ++child)
                if (child < queue_.size())
                {
                    open[open_count++] = {queue_.keyAt(child), queue_.vertexAt(child), child};
                    std::push_heap(open, open + open_count, after);
                }
        }
        return count;
    }

    // Plans the removals of batch[0..count) into slots[0..count), on this thread and, when it is
    // free, the other (part p's plans are posted as jobs_[p]; the other thread takes some when it
    // has no work of its own: the measuring thread outside the halves' turns, and whichever
    // thread is done with its half during them). prepare() only reads the mesh, and each plan is
    // written by one thread, so the result does not depend on how the work was shared.
    void measure(const Part& part, const uint32_t* batch, Plan* const* slots, int count)
    {
        PlanScratch& scratch = scratch_[part.index];
        if (!two_threads_ || count < 2)
        {
            for (int i = 0; i < count; ++i)
                slots[i]->prepared = slots[i]->prepare(*this, VertexId{batch[i]}, slots[i]->why_not, scratch);
            return;
        }
        Jobs& jobs = jobs_[part.index];
        std::copy(batch, batch + count, jobs.batch.begin());
        std::copy(slots, slots + count, jobs.slots.begin());
        jobs.done.store(0, std::memory_order_relaxed);
        const uint32_t job = ++jobs.posted;
        jobs.state.store((uint64_t(job) << 32) | (uint64_t(count) << 16), std::memory_order_release);
        takeItems(jobs, job, scratch);
        waitOn(part.index, [&] { return jobs.done.load(std::memory_order_acquire) == count; });
    }

    // Waits on thread `self` (0 the main thread, 1 the worker) until done() holds. The main thread
    // rethrows what ended the worker, if anything did (it may have died holding a claimed item or a
    // merge turn, so done() would never hold); the worker leaves (Stopped) if the main thread
    // stopped it, having left by an exception perhaps without finishing items of the worker's
    // jobs it took during the halves' turns.
    struct Stopped
    {
    };
    template <typename Done> void waitOn(unsigned self, const Done& done)
    {
        for (int spins = 0; !done(); ++spins)
        {
            if (self == 0 && worker_failed_.load(std::memory_order_acquire))
            {
                worker_.join();
                std::rethrow_exception(worker_error_);
            }
            if (self == 1 && stop_worker_.load(std::memory_order_relaxed))
                throw Stopped();
            if (spins < 4096)
                spinPause();
            else
                std::this_thread::yield();
        }
    }
    template <typename Done> void waitForWorker(const Done& done) { waitOn(0, done); }

    static void spinPause()
    {
#if defined(__x86_64__) || defined(__i386__)
        __builtin_ia32_pause();
#endif
    }

    struct Jobs;
    void measureOne(Jobs& jobs, int i, PlanScratch& scratch)
    {
        Plan& plan = *jobs.slots[i];
        plan.prepared = plan.prepare(*this, VertexId{jobs.batch[i]}, plan.why_not, scratch);
    }

    // Makes the plans of job `job` that no thread has taken yet; returns whether it made any.
    bool takeItems(Jobs& jobs, uint32_t job, PlanScratch& scratch)
    {
        int index;
        bool any = false;
        while (claim(jobs, job, index))
        {
            measureOne(jobs, index, scratch);
            jobs.done.fetch_add(1, std::memory_order_release);
            any = true;
        }
        return any;
    }

    // Takes the next item of job `job`: the state packs (job, count, next) so that a claim made
    // for a finished job fails.
    static bool claim(Jobs& jobs, uint32_t job, int& index)
    {
        uint64_t state = jobs.state.load(std::memory_order_acquire);
        while ((state >> 32) == job && (state & 0xffff) < ((state >> 16) & 0xffff))
            if (jobs.state.compare_exchange_weak(state, state + 1, std::memory_order_acq_rel))
            {
                index = int(state & 0xffff);
                return true;
            }
        return false;
    }

    // Work of part p that another thread may do: the items of its latest job (if `seen`, the
    // last job this thread found taken, is not it), else the merge of one node of queue p, under
    // the queue's turn. Returns whether it did any.
    bool help(unsigned p, uint32_t& seen, PlanScratch& scratch)
    {
        Jobs& jobs = jobs_[p];
        const uint32_t job = uint32_t(jobs.state.load(std::memory_order_acquire) >> 32);
        if (job != seen && takeItems(jobs, job, scratch))
        {
            seen = job;
            return true;
        }
        return mergeTurn(p);
    }

    // Merges the next node of queue q if it has one and no other thread holds its turn.
    bool mergeTurn(unsigned q)
    {
        if (!dag_.hasWork(q) || merge_turn_[q].exchange(true, std::memory_order_acquire))
            return false;
        // Asked again with the turn held: the other thread may have merged it in between.
        const bool work = dag_.hasWork(q);
        if (work)
            dag_.mergeNext(q);
        merge_turn_[q].store(false, std::memory_order_release);
        return work;
    }

    // Merges what queue q's writer (done writing) has left, turn by turn with a thread that may
    // be helping. With two threads the writer of queue q is thread q.
    void drain(unsigned q)
    {
        if (!two_threads_)
            return dag_.mergeAll(q);
        waitOn(q,
               [&]
               {
                   while (mergeTurn(q))
                   {
                   }
                   return dag_.done(q);
               });
    }

    // Removes measured vertex v with its plan (made again if the cache let it go), unless the
    // connectivity around it changed since: then it leaves the queue until its fan changes.
    // Returns whether it was removed.
    bool removeMeasured(Part& part, uint32_t v)
    {
        PlanCache& plans = planCache(v);
        Plan* plan = plans.find(v);
        Refusal refusal;
        bool ok;
        if (plan)
            ok = plan->connectivityAllows(*this, refusal);
        else
        {
            // The fan is as it was when measured, so this is the same plan again (unless the
            // connectivity around it changed, as above).
            ++part.plans_made;
            ok = part.fallback.prepare(*this, VertexId{v}, refusal, scratch_[part.index]);
            plan = &part.fallback;
        }
        if (ok && plan->bound_pending)
            ok = plan->finishBound(*this, refusal);
        if (!ok)
        {
            ++part.refused[size_t(refusal)];
            queue_.erase(v); // back when a neighbour's removal changes its fan
            plans.release(v);
            measured_[v] = 0;
            return false;
        }
        part.level = plan->error;
        queue_.erase(v);
        apply(part, *plan);
        plans.release(v);
        // Progress from the main thread only; beside the second half, its own half counts double.
        if (part.index == 0 && options_.progress && (part.removed & 4095) == 0)
        {
            const double faces =
                part.alone ? double(alive_faces_) + 2.0 * double(part.faces) : double(aliveFaces());
            options_.progress(std::min(
                1.0, std::max(0.0, (double(progress_start_) - faces) /
                                       double(std::max<size_t>(1, progress_start_ - progress_target_)))));
        }
        return true;
    }

    // Asks the memory for what the plans of batch[0..count) will read first: their faces' records,
    // their rings' positions and corners, and the first of each face's points. A plan stalls on
    // these one after another, the fetches here overlap (1.5-3 % of the decimation's time on a
    // million triangles, docs/decimation.md).
    void prefetchFans(const uint32_t* batch, int count) const
    {
        for (int i = 0; i < count; ++i)
            for (const Corner* c = vertex_faces_.begin(batch[i]); c != vertex_faces_.end(batch[i]); ++c)
            {
                prefetch(&face_data_[c->face]);
                prefetch(&positions_[c->next]);
            }
        for (int i = 0; i < count; ++i)
            for (const Corner* c = vertex_faces_.begin(batch[i]); c != vertex_faces_.end(batch[i]); ++c)
            {
                const FaceData& f = face_data_[c->face];
                if (f.point_count)
                    prefetch(&points_[f.arena][f.point_begin]);
                vertex_faces_.prefetch(c->next);
            }
    }

    // Measures the vertices batch[0..count) (plans on both cores) and re-keys them by their
    // measured error; those that cannot go leave the queue until their fan changes.
    void measureAndKey(Part& part, const uint32_t* batch, int count)
    {
        for (int i = 0; i < count; ++i)
            part.slots[size_t(i)] = planCache(batch[i]).acquire(batch[i]);
        prefetchFans(batch, count);
        measure(part, batch, part.slots.data(), count);
        part.plans_made += size_t(count);
        for (int i = 0; i < count; ++i)
        {
            const uint32_t u = batch[i];
            const Plan& plan = *part.slots[size_t(i)];
            if (!plan.prepared)
            {
                if (plan.why_not != Refusal::NotRemovable)
                    ++part.refused[size_t(plan.why_not)];
                queue_.erase(u); // back when a neighbour's removal changes its fan
                planCache(u).release(u);
                continue;
            }
            measured_[u] = 1;
            queue_.set(u, plan.error);
        }
    }

    // The regional removal (DecimateOptions::regional_min_vertices), in rounds of rising
    // threshold. Within a round, blocks of 2^kRegionShift vertices (Morton order: a patch of the
    // mesh) are taken in turn. In a block, the candidates are the vertices whose key is below the
    // threshold; each one whose key is the smallest among its candidate neighbours (ties to the
    // lower index, as in the queue) is measured, and goes if its measured error still is. They are
    // never neighbours, so no removal changes another's fan, error or points (only, perhaps, the
    // connectivity its plan was checked against, which removeMeasured checks again). Then only the
    // vertices around those taken can have become the smallest of their neighbourhood, and so on
    // until no candidate is left in the block. The blocks are swept again until no key is below
    // the threshold (a removal near a block's edge brings vertices of other blocks back to the
    // queue at the current level); then it grows by sqrt(2), or to sqrt(2) times the smallest key.
    // The queue is flat meanwhile.
    //
    // Each round first sweeps the two halves of the vertex order at once, one per thread, each
    // taking only its vertices whose ring lies in it: such a removal reads and writes nothing the
    // other half's can (its fan, ring and points are its half's, and the faces it makes lie in it),
    // so each half's result depends on its own data alone, whether the halves run side by side or
    // one after the other. Then one thread (the second measuring) sweeps the whole mesh for what
    // is left below the threshold: the vertices along the cut, and any their removals brought
    // back. In a round each half may remove its share (by its vertices) of the faces left to
    // remove, so that the halves cannot pass regional_end together; a half that has stops, and the
    // sweep along the cut goes on with what it left. The phase stops when the mesh is down to
    // regional_end faces (at least the target).
    void removeRegionally(float threshold, size_t regional_end)
    {
        const uint32_t n = uint32_t(positions_.size());
        for (Part& part : parts_)
        {
            part.plans.init(kRegionalPlanCache, n);
            part.regional.flag.assign(n, 0);
            part.joined.clear();
        }
        report_.regional_rounds = 1;
        for (;;)
        {
            if (aliveFaces() <= regional_end)
                return;
            const double left = double(aliveFaces() - regional_end);
            const size_t budget[2] = {std::max<size_t>(1, size_t(left * double(half_) / double(n))),
                                      std::max<size_t>(1, size_t(left * double(n - half_) / double(n)))};
            sweepHalves(threshold, budget);
            RegionalState& st = parts_[0].regional;
            st.threshold = threshold;
            st.regional_end = regional_end;
            nodes_shared_ = true;
            const bool more = sweep(parts_[0], 0, n);
            nodes_shared_ = false;
            if (!more)
                return;
            // The round is over: every key left is above the threshold.
            const double next = std::max(double(threshold), double(queue_.flatMin())) * M_SQRT2;
            if (!(next < max_error_) || !(next < double(FLT_MAX)))
                return;
            ++report_.regional_rounds;
            threshold = float(next);
        }
    }

    // The two halves' sweep of a round, side by side when there is a second thread, each until
    // it has removed `budget[half]` faces.
    void sweepHalves(float threshold, const size_t* budget)
    {
        // The second half may read covers made by the sweeps along the cut: merged first.
        drain(0);
        if (pointsOverfull(0))
            compactPoints();
        settleFaces(); // from here each part's `faces` counts its own removals
        nextEpoch();
        for (unsigned p = 0; p < 2; ++p)
        {
            RegionalState& st = parts_[p].regional;
            st.threshold = threshold;
            st.budget = budget[p];
            parts_[p].alone = true;
        }
        if (two_threads_)
        {
            const uint32_t request = ++sweeps_posted_;
            sweep_request_.store(request, std::memory_order_release);
            waitForWorker([&] { return sweep_taken_.load(std::memory_order_acquire) == request; });
            sweepHalf(parts_[0]);
            // Done first, this thread plans and merges for the second half (the cores may run at
            // different speeds: one of this machine's ran a third slower at times).
            waitForWorker(
                [&]
                {
                    while (sweep_done_.load(std::memory_order_acquire) != request)
                        if (!help(1, main_seen_, scratch_[0]))
                            return false;
                    return true;
                });
            sweep_closed_.store(request, std::memory_order_release);
        }
        else
        {
            sweepHalf(parts_[0]);
            sweepHalf(parts_[1]);
        }
        for (Part& part : parts_)
            part.alone = false;
        settleFaces();
        nextEpoch();
    }

    // One half's sweep, then the merges of the covers it made (as one pass: merged block by block
    // between the removals, they took 0.4 s more on a million triangles).
    void sweepHalf(Part& part)
    {
        const uint32_t n = uint32_t(positions_.size());
        if (part.index == 0)
            sweep(part, 0, half_);
        else
            sweep(part, half_, n);
        drain(part.index);
    }

    // Sweeps the blocks of [begin, end) until none has a candidate; false once the part may
    // remove no more (see removeInBlock).
    bool sweep(Part& part, uint32_t begin, uint32_t end)
    {
        for (bool any = true; any;)
        {
            any = false;
            for (uint32_t lo = begin; lo < end; lo += 1u << kRegionShift)
                if (!removeInBlock(part, lo, std::min(end, lo + (1u << kRegionShift)), any))
                    return false;
        }
        return true;
    }

    // What a part's sweeps keep from block to block.
    struct RegionalState
    {
        float threshold = 0.0f;
        size_t budget = 0;       // beside the other half (Part::alone): the faces it may remove this round
        size_t regional_end = 0; // else: the faces the phase stops at
        std::vector<uint32_t> candidates, dirty, chosen, stale;
        std::vector<uint8_t> flag; // per vertex: 1 a candidate of the block, 2 also listed as dirty
    };

    bool belowThreshold(const RegionalState& st, uint32_t v) const
    {
        return queue_.contains(v) && queue_.flatKey(v) < st.threshold;
    }

    // Whether v has a neighbour in the other half.
    bool onCut(uint32_t v) const
    {
        const uint32_t h = half(v);
        for (const Corner* c = vertex_faces_.begin(v); c != vertex_faces_.end(v); ++c)
            if (half(c->next) != h || half(c->prev) != h)
                return true;
        return false;
    }

    // A vertex below the threshold, and beside the other half one whose ring lies in its own.
    bool isCandidate(const Part& part, uint32_t v) const
    {
        return belowThreshold(part.regional, v) && !(part.alone && onCut(v));
    }

    // Whether v's key is the smallest among the block's candidates around it.
    bool smallestAround(const RegionalState& st, uint32_t v) const
    {
        const float key = queue_.flatKey(v);
        for (const Corner* c = vertex_faces_.begin(v); c != vertex_faces_.end(v); ++c)
            for (uint32_t u : {c->next, c->prev})
                if (st.flag[u] && queue_.before(queue_.flatKey(u), u, key, v))
                    return false;
        return true;
    }

    static void markDirty(RegionalState& st, uint32_t v)
    {
        if (st.flag[v] == 1)
        {
            st.flag[v] = 2;
            st.dirty.push_back(v);
        }
    }

    // Whether the part may remove more: beside the other half, within its budget for the round;
    // else while the mesh has more than regional_end faces.
    bool mayRemove(const Part& part) const
    {
        const RegionalState& st = part.regional;
        return part.alone ? size_t(-part.faces) < st.budget : aliveFaces() > st.regional_end;
    }

    // One block's turn in a sweep (see removeRegionally): sets `any` if it had candidates, and
    // returns false once the part may remove no more.
    bool removeInBlock(Part& part, uint32_t lo, uint32_t hi, bool& any)
    {
        RegionalState& st = part.regional;
        std::vector<uint32_t>& candidates = st.candidates;
        std::vector<uint32_t>& dirty = st.dirty;
        std::vector<uint32_t>& chosen = st.chosen;
        std::vector<uint32_t>& stale = st.stale;
        std::vector<uint8_t>& flag = st.flag;
        candidates.clear();
        dirty.clear();
        for (uint32_t v = lo; v < hi; ++v)
            if (isCandidate(part, v))
            {
                candidates.push_back(v);
                dirty.push_back(v);
                flag[v] = 2;
            }
        any = any || !candidates.empty();
        while (!dirty.empty())
        {
            // The smallest of their neighbourhoods among the vertices whose neighbourhood
            // changed (all at first), measured if they are not yet.
            std::sort(dirty.begin(), dirty.end());
            chosen.clear();
            stale.clear();
            for (uint32_t v : dirty)
            {
                flag[v] = 1;
                if (smallestAround(st, v))
                {
                    chosen.push_back(v);
                    if (!measured_[v] || !planCache(v).find(v))
                        stale.push_back(v);
                }
            }
            dirty.clear();
            measureAndKey(part, stale.data(), int(stale.size()));
            for (uint32_t v : chosen)
                if (!belowThreshold(st, v))
                    flag[v] = 0;
            size_t kept = 0;
            for (uint32_t v : chosen)
            {
                // Its neighbours may now be the smallest of theirs; so may it.
                for (const Corner* c = vertex_faces_.begin(v); c != vertex_faces_.end(v); ++c)
                {
                    markDirty(st, c->next);
                    markDirty(st, c->prev);
                }
                if (flag[v] && planCache(v).find(v) && smallestAround(st, v))
                    chosen[kept++] = v;
                else
                    markDirty(st, v);
            }
            chosen.resize(kept);
            for (uint32_t v : chosen)
            {
                flag[v] = 0;
                removeMeasured(part, v);
                if (!mayRemove(part))
                {
                    for (uint32_t u : candidates)
                        flag[u] = 0;
                    part.joined.clear();
                    return false;
                }
            }
            // Vertices that came back to the queue (their fans changed) join in.
            for (uint32_t u : part.joined)
                if (u >= lo && u < hi && !flag[u] && isCandidate(part, u))
                {
                    candidates.push_back(u);
                    flag[u] = 2;
                    dirty.push_back(u);
                }
            part.joined.clear();
        }
        for (uint32_t u : candidates)
            flag[u] = 0;
        return true;
    }

    void workerLoop()
    {
        try
        {
            work();
        }
        catch (const Stopped&)
        {
            // The main thread has left (by an exception) and stopped this one mid-wait.
        }
        catch (...)
        {
            worker_error_ = std::current_exception();
            worker_failed_.store(true, std::memory_order_release);
        }
    }

    void work()
    {
        uint32_t seen = 0, sweeps = 0;
        int idle = 0;
        while (!stop_worker_.load(std::memory_order_relaxed))
        {
            const uint32_t request = sweep_request_.load(std::memory_order_acquire);
            if (request != sweeps)
            {
                sweeps = request;
                sweep_taken_.store(request, std::memory_order_release);
                sweepHalf(parts_[1]);
                sweep_done_.store(request, std::memory_order_release);
                // Done first, this thread plans and merges for the first half until it is done too.
                for (int spins = 0; sweep_closed_.load(std::memory_order_acquire) != request &&
                                    !stop_worker_.load(std::memory_order_relaxed);
                     ++spins)
                    if (help(0, seen, scratch_[1]))
                        spins = 0;
                    else
                        spins < 4096 ? spinPause() : std::this_thread::yield();
                idle = 0;
                continue;
            }
            // The closure's index first once wanted: the key-order tail plans on one thread meanwhile.
            if (!index_ready_.load(std::memory_order_relaxed) &&
                search_wanted_.load(std::memory_order_acquire))
            {
                indexSearch();
                index_ready_.store(true, std::memory_order_release);
                continue;
            }
            if (help(0, seen, scratch_[1]))
            {
                idle = 0;
                continue;
            }
            // Idle: spin while jobs come every few microseconds (the removal loop), then let the
            // core go (the main thread's serial stretches, a caller running several cooks).
            if (++idle < 20000)
                spinPause();
            else if (idle < 40000)
                std::this_thread::yield();
            else
                std::this_thread::sleep_for(std::chrono::microseconds(50));
        }
    }

    void stopWorker()
    {
        if (!worker_.joinable())
            return;
        stop_worker_.store(true, std::memory_order_relaxed);
        worker_.join();
    }

    void apply(Part& part, const Plan& plan)
    {
        const uint32_t v = plan.vertex.index;
        const Fan& fan = plan.fan;

        // The new triangles share one cover node holding the fan's covers (the paper's union rule),
        // numbered by v. A child whose last face dies here is used by no later node: the merger
        // frees its list (a shared node's faces are not counted, and its list is kept).
        auto counted = [&](uint32_t child)
        {
            return child >= leaf_count_ && !node_shared_[child - leaf_count_];
        };
        uint32_t children[kMaxRing];
        int child_count = 0;
        for (int i = 0; i < fan.face_count; ++i)
        {
            const uint32_t child = face_data_[fan.faces[i]].cover;
            if (counted(child))
                --node_faces_[child - leaf_count_];
            if (std::find(children, children + child_count, child) == children + child_count)
                children[child_count++] = child;
        }
        const uint32_t cover = leaf_count_ + v;
        dag_.beginNode(part.index, cover);
        for (int i = 0; i < child_count; ++i)
            dag_.addChild(part.index, children[i],
                          counted(children[i]) && node_faces_[children[i] - leaf_count_] == 0);
        node_faces_[v] = uint32_t(plan.tri.triangles.size());
        node_shared_[v] = nodes_shared_;
        dag_.endNode(part.index);
        part.free_faces.clear();
        for (int i = 0; i < fan.face_count; ++i)
            killFace(part, FaceId{fan.faces[i]});
        uint32_t new_faces[kMaxRing];
        for (size_t t = 0; t < plan.tri.triangles.size(); ++t)
            new_faces[t] = addFace(part, plan.tri.triangles[t], plan.bound, cover);
        placePoints(part, plan, new_faces);

        while (!feature_neighbours_[v].empty())
            removeFeature(v, feature_neighbours_[v].back());
        if (plan.feature_split)
        {
            uint32_t a = fan.ring[fan.line_a], b = fan.ring[fan.line_b];
            if (!isFeature(a, b))
                addFeature(a, b);
        }
        removed_[v] = 1;
        ++part.removed;
        for (int i = 0; i < fan.k; ++i)
            touch(part, fan.ring[i]);
    }

    // Gives each new face of an applied plan its run of points (the fan's points and the removed
    // vertex, each on the new triangle nearest to it), in the arena of the face's half.
    void placePoints(const Part& part, const Plan& plan, const uint32_t* new_faces)
    {
        const size_t triangles = plan.tri.triangles.size();
        uint32_t count[kMaxRing] = {}, next[kMaxRing];
        for (const auto& a : plan.assignment)
            ++count[a.second];
        // Not while the halves run at once (each arena then only grows): after their turn.
        if (!part.alone && pointsOverfull(plan.assignment.size()))
            compactPoints();
        uint16_t arena[kMaxRing];
        for (size_t t = 0; t < triangles; ++t)
        {
            FaceData& face = face_data_[new_faces[t]];
            arena[t] = face.arena;
            std::vector<TrackedPoint>& points = points_[face.arena];
            face.point_begin = next[t] = uint32_t(points.size());
            face.point_count = count[t];
            points.resize(points.size() + count[t]);
        }
        for (const auto& a : plan.assignment)
            points_[arena[a.second]][next[a.second]++] = a.first;
    }

    // Whether the arenas, given `more` points, would hold mostly runs of dead faces (every
    // removed vertex is one live point).
    bool pointsOverfull(size_t more) const
    {
        return points_[0].size() + points_[1].size() + more >
               4 * (parts_[0].removed + parts_[1].removed) + (1u << 20);
    }

    void compactPoints()
    {
        for (std::vector<TrackedPoint>& spare : points_spare_)
            spare.clear();
        for (FaceData& face : face_data_)
        {
            if (!face.alive)
                continue;
            std::vector<TrackedPoint>& compact = points_spare_[face.arena];
            const std::vector<TrackedPoint>& points = points_[face.arena];
            const uint32_t begin = uint32_t(compact.size());
            compact.insert(compact.end(), points.begin() + face.point_begin,
                           points.begin() + face.point_begin + face.point_count);
            face.point_begin = begin;
        }
        for (int a = 0; a < 2; ++a)
            points_[a].swap(points_spare_[a]);
    }

    const DecimateOptions& options_;
    DecimateReport& report_;
    const std::vector<glm::vec3>& input_positions_; // the output's positions are copies of these
    double max_error_ = INFINITY;                   // internal units
    float scale_ = 1.0f;    // internal units per input unit: a power of two (see cleanInput)
    double diagonal_ = 0.0; // of the cleaned input, internal units

    std::vector<glm::vec3> positions_;        // internal vertex order, input positions * scale_
    std::vector<uint32_t> internal_to_input_; // vertex renumbering (Morton order)
    std::vector<uint32_t> input_features_;    // the input's feature edges, pairs of input vertices
    std::vector<uint32_t> input_to_internal_;
    std::vector<std::array<uint32_t, 3>> faces_;
    // What a removal reads of each fan face, packed so that one cache line holds it.
    struct FaceData
    {
        float error;                       // bound of the face's distance to the input
        uint32_t cover;                    // cover node: < leaf_count_ an input triangle, else a merge node
        uint32_t point_begin, point_count; // the face's run of points_[arena]
        uint16_t alive, arena;
    };
    std::vector<FaceData> face_data_;
    std::vector<uint64_t> face_serial_; // per slot: when its face was made (the base mesh's order)
    uint64_t epoch_ = 0;                // phases of the removal, for the serials (see Part)
    CornerTable vertex_faces_;
    std::vector<std::vector<uint32_t>> feature_neighbours_;
    std::vector<uint8_t> has_features_; // dense: most vertices have no feature edge
    std::vector<uint8_t> removed_;
    size_t alive_faces_ = 0; // without what the parts' `faces` hold (see aliveFaces)
    // Removed original vertices, each listed on the current face nearest to it: a face's points
    // are one run of an arena, so that a plan reads them in a row (a removal hands all the fan's
    // points to the new triangles, whose runs go at the end; the arenas are compacted when they
    // hold mostly runs of dead faces). A face's run is in the arena of its half (faceHalf): each
    // half's removals read and write only their own while the two run at once.
    std::vector<TrackedPoint> points_[2], points_spare_[2]; // the spares are the compaction's targets

    uint32_t leaf_count_ = 0;
    std::vector<std::array<uint32_t, 3>> input_faces_; // per leaf (input triangle)
    std::vector<uint8_t> leaf_kept_;                   // survived the clean-up

    CoverDag dag_;
    std::vector<uint32_t> node_faces_; // per merge node (numbered by its removed vertex): faces alive
    // Per merge node: made by a serial sweep of the regional rounds, where its faces can fall in
    // both halves; such a node's faces are not counted (both halves would) and its list is kept.
    std::vector<uint8_t> node_shared_;

    // The input's triangles in Morton order and their boxes (for the merges: built in the set-up),
    // and their components and BVH (for the closure: built on the second thread after the regional
    // rounds). They read only the cleaned input.
    struct InputIndex
    {
        std::vector<uint32_t> order, position; // as CoverSets
        std::vector<uint32_t> code;            // per position: the Morton code it was sorted by
        std::vector<Bounds> leaf_bounds;       // per input triangle
        std::vector<uint32_t> component;       // per input triangle: its connected component
        std::unique_ptr<TriangleBvh> bvh;      // a tree per component (the BVH's groups)
    };
    void indexOrder(); // order, position, leaf_bounds: what the merges need
    // Lets the cover merges begin, with the input's Morton order (worked out here if not yet).
    void startMerges()
    {
        if (dag_.merging())
            return;
        if (input_index_.order.empty())
            indexOrder();
        dag_.startMerging(&input_index_.position, &input_index_.leaf_bounds);
    }
    void indexSearch(); // component, bvh: what the closure needs
    void buildCoverSets(const std::vector<uint32_t>& alive, BaseMesh& base);
    InputIndex input_index_;
    std::atomic<bool> index_ready_{false};   // indexSearch() has finished on the second thread
    std::atomic<bool> search_wanted_{false}; // the regional rounds are over: indexSearch() may run

    // What a removal thread keeps of its own. The regional rounds remove the two halves of the
    // vertex order at once (see removeRegionally), part p on thread p; elsewhere part 0 is the
    // only one. A part's faces get serials (epoch, part, count), so that the base mesh's order
    // does not depend on how the threads ran.
    struct Part
    {
        unsigned index = 0;
        PlanCache plans; // of this half's vertices (planCache)
        Plan fallback;   // for a measured vertex whose plan the cache let go
        std::vector<Plan*> slots = std::vector<Plan*>(kRegionalPlanCache); // measureAndKey's
        RegionalState regional;
        std::vector<uint32_t> free_faces; // slots of the faces the current removal killed
        std::vector<uint32_t> joined;     // vertices that came back to the flat queue (touch)
        float level = 0.0f;               // error of the latest removal
        int64_t faces = 0;                // faces made less faces killed, not yet in alive_faces_
        uint64_t serial = 0;              // the next face's serial
        size_t removed = 0, plans_made = 0;
        size_t refused[kRefusalCount] = {};
        bool alone = false; // in the halves' turn: removing its own half only (sweepHalves)
    };
    Part parts_[2];
    uint32_t half_ = 0; // the first vertex of the second half (CornerTable's split)
    uint32_t half(uint32_t v) const
    {
        return v >= half_ ? 1u : 0u;
    }
    // A face's half: its first vertex's (while the halves run at once, a face they may touch lies
    // in one half entirely).
    uint32_t faceHalf(const std::array<uint32_t, 3>& f) const
    {
        return half(std::min(f[0], std::min(f[1], f[2])));
    }
    PlanCache& planCache(uint32_t v)
    {
        return parts_[half(v)].plans;
    }
    size_t aliveFaces() const
    {
        return size_t(int64_t(alive_faces_) + parts_[0].faces + parts_[1].faces);
    }

    // The second half's turn beside the first: the main thread posts a request, the worker
    // answers that it has taken it (from then on it merges queue 0 and plans for part 0 only once
    // its own half is done), that it is done, and waits for the main thread to close the turn
    // (helping the first half meanwhile); the main thread, done first, helps the second.
    std::atomic<uint32_t> sweep_request_{0}, sweep_taken_{0}, sweep_done_{0}, sweep_closed_{0};
    uint32_t sweeps_posted_ = 0;
    bool nodes_shared_ = false; // the removals now make shared merge nodes (node_shared_)
    // Queue q is merged by whichever thread holds merge_turn_[q] (mergeTurn): its writer, and
    // the other thread when it is free.
    std::atomic<bool> merge_turn_[2] = {false, false};

    // Part p's plans to be made, for either thread to take (measure).
    struct Jobs
    {
        std::atomic<uint64_t> state{0}; // (job << 32) | (count << 16) | next item
        std::atomic<int> done{0};       // items made
        uint32_t posted = 0;            // the latest job; wraps with the 32 bits state keeps
        std::vector<uint32_t> batch = std::vector<uint32_t>(kRegionalPlanCache);
        std::vector<Plan*> slots = std::vector<Plan*>(kRegionalPlanCache);
    };
    Jobs jobs_[2];
    uint32_t main_seen_ = 0; // the latest of part 1's jobs the main thread found all taken

    PlanScratch scratch_[2];   // the main thread's, the worker's
    std::thread worker_;       // the second thread
    bool two_threads_ = false; // the worker was started (read by both threads; set before it starts)
    std::atomic<bool> stop_worker_{false};
    std::atomic<bool> worker_failed_{false};
    std::exception_ptr worker_error_;                 // written before worker_failed_ is set
    size_t progress_start_ = 0, progress_target_ = 0; // faces, for progress

    VertexHeap queue_;
    std::vector<uint8_t> measured_; // the vertex's key is the measured error of its current fan
    std::vector<uint8_t> pinned_;   // never removed: near an edge of three or more triangles
};

bool Decimator::Plan::connectivityAllows(const Decimator& d, Refusal& refusal) const
{
    refusal = Refusal::Topology;
    if (!fan.closed && d.edgeExists(fan.ring[0], fan.ring[fan.k - 1]))
        return false;
    refusal = Refusal::DuplicateEdge;
    for (const auto& e : tri.diagonals)
        if (d.edgeExists(e[0], e[1]))
            return false;
    if (fan.closed && fan.k == 3 && d.faceExists(fan.ring[0], fan.ring[1], fan.ring[2]))
        return false; // the last face of a tetrahedron-like closed piece
    return true;
}

bool Decimator::Plan::prepare(const Decimator& d, VertexId v, Refusal& refusal, PlanScratch& scratch)
{
    auto& old_fan = scratch.old_fan;
    auto& new_patch = scratch.new_patch;
    NearestTriangle &old_near = scratch.old_near, &new_near = scratch.new_near;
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
    refusal = Refusal::Topology;
    if (!fan.closed && d.edgeExists(fan.ring[0], fan.ring[fan.k - 1]))
        return false;

    feature_split = fan.type == VertexClass::InteriorEdge;
    const int fa = fan.line_a, fb = fan.line_b;
    const bool adjacent = feature_split && (std::abs(fa - fb) == 1 || std::abs(fa - fb) == fan.k - 1);
    const bool split = feature_split && !adjacent ? d.splitLoop(fan.ring, fan.k, normal, tri, fa, fb)
                                                  : d.splitLoop(fan.ring, fan.k, normal, tri);
    refusal = Refusal::NoSplit;
    if (!split)
        return false;

    // Cheap checks first: sliver quality, facing the fan, and edges that would be duplicated.
    for (const auto& t : tri.triangles)
    {
        const glm::vec3 &a = d.positions_[t[0]], &b = d.positions_[t[1]], &c = d.positions_[t[2]];
        refusal = Refusal::NormalFlip;
        if (glm::dot(glm::cross(b - a, c - a), normal) <= 0.0f)
            return false;
        refusal = Refusal::Quality;
        if (triangleQuality(a, b, c) < float(d.options_.min_triangle_quality))
            return false;
    }
    if (!connectivityAllows(d, refusal))
        return false;

    // Each new triangle against the old triangle nearest to its centroid (the one it replaces
    // there): it may turn by at most max_normal_angle. The centroid's distance to the old fan is
    // part of the removal's key below.
    old_fan.clear();
    for (int i = 0; i < fan.face_count; ++i)
        old_fan.push_back(
            {d.positions_[v.index], d.positions_[fan.ring[i]], d.positions_[fan.ring[(i + 1) % fan.k]]});
    old_near.assign(old_fan.data(), old_fan.size());
    const float cos_limit = float(std::cos(d.options_.max_normal_angle * M_PI / 180.0));
    float centroid_gap = 0.0f;
    for (const auto& t : tri.triangles)
    {
        const glm::vec3 &a = d.positions_[t[0]], &b = d.positions_[t[1]], &c = d.positions_[t[2]];
        const glm::vec3 n = glm::cross(b - a, c - a);
        const glm::vec3 centre = (a + b + c) / 3.0f;
        uint32_t replaced;
        const float nearest = old_near.nearest(centre, replaced);
        const auto& o = old_fan[replaced];
        const glm::vec3 old_normal = glm::cross(o[1] - o[0], o[2] - o[0]);
        refusal = Refusal::NormalFlip;
        if (glm::dot(n, old_normal) < cos_limit * glm::length(n) * glm::length(old_normal))
            return false;
        centroid_gap = std::max(centroid_gap, nearest);
    }
    // The key also samples how far the patch strays from the old fan: at the new diagonals'
    // midpoints (edges of the ring lie on the old fan) and, on a boundary, by v's distance to the
    // line through the ends of the new boundary edge. The bound takes the exact gap instead.
    if (!fan.closed)
    {
        const float h = distanceToLine(d.positions_[v.index], d.positions_[fan.ring[0]],
                                       d.positions_[fan.ring[fan.k - 1]]);
        centroid_gap = std::max(centroid_gap, h * h);
    }
    for (const auto& e : tri.diagonals)
    {
        const glm::vec3 mid = (d.positions_[e[0]] + d.positions_[e[1]]) * 0.5f;
        centroid_gap = std::max(centroid_gap, old_near.nearest(mid));
    }
    centroid_gap = std::sqrt(centroid_gap);
    new_patch.clear();
    carried = 0.0f;
    for (int i = 0; i < fan.face_count; ++i)
        carried = std::max(carried, d.face_data_[fan.faces[i]].error);
    for (const auto& t : tri.triangles)
        new_patch.push_back({d.positions_[t[0]], d.positions_[t[1]], d.positions_[t[2]]});
    new_near.assign(new_patch.data(), new_patch.size());

    // Measured error: every original vertex removed so far over the fan, and v itself, against
    // the new patch; each goes to the new triangle nearest to it.
    error = 0.0f;
    auto track = [&](const TrackedPoint& point)
    {
        uint32_t best_t;
        const float best = new_near.nearest(point.position, best_t);
        assignment.push_back({point, best_t});
        error = std::max(error, best);
    };
    track({d.positions_[v.index], v.index});
    const float v_distance_sq = error;
    for (int i = 0; i < fan.face_count; ++i)
    {
        const FaceData& face = d.face_data_[fan.faces[i]];
        const TrackedPoint* points = d.points_[face.arena].data();
        for (uint32_t p = face.point_begin; p < face.point_begin + face.point_count; ++p)
            track(points[p]);
    }
    error = std::sqrt(error);

    // The key: the measured error, and the sampled gap, which orders removals better than the
    // proven one (docs/decimation.md, "The error bound").
    measured = error;
    const float local = std::max(std::sqrt(v_distance_sq), centroid_gap);
    error = std::max(error, local);
    // The bound is wanted now only to test it against max_error; else when the plan is applied
    // (two plans in five are).
    bound_pending = true;
    if (!std::isfinite(d.max_error_))
        return true;
    if (!finishBound(d, refusal))
        return false;
    refusal = Refusal::ErrorLimit;
    return double(bound) <= d.max_error_;
}

bool Decimator::Plan::finishBound(const Decimator& d, Refusal& refusal)
{
    // What the fan carried plus how far the new patch can stray from it, both ways (patch_gap.h),
    // so that every new triangle is within it of the input and the input under the fan within it
    // of the new patch (by induction from the input's triangles, which carry 0). Negative only
    // for a malformed piece, which a fan's pieces never are: refused rather than trusted.
    bound_pending = false;
    const double proven_gap = d.removalGap(vertex, fan, tri);
    refusal = Refusal::NoSplit;
    if (!(proven_gap >= 0.0))
        return false;
    // Rounded up: the bound must not lose to float rounding.
    float gap = float(proven_gap);
    if (double(gap) < proven_gap)
        gap = std::nextafter(gap, INFINITY);
    // Rounded down, the sum lost part of the smaller term: of the two differences below, the one
    // that takes the larger term away is exact (Sterbenz: sum is within twice it) and shows it. A
    // test in float would miss it (sum - gap rounds back up when gap is under half an ulp).
    float sum = carried + gap;
    if (double(sum) - double(carried) < double(gap) || double(sum) - double(gap) < double(carried))
        sum = std::nextafter(sum, INFINITY);
    bound = std::max(sum, measured);
    return true;
}

void Decimator::indexOrder()
{
    const uint32_t n = leaf_count_;
    // Morton order of the kept input triangles' centroids.
    Bounds centroid_box;
    std::vector<glm::vec3> centroid;
    assignHugePages(centroid, n);
    for (uint32_t t = 0; t < n; ++t)
        if (leaf_kept_[t])
        {
            const auto& v = input_faces_[t];
            centroid[t] = (positions_[v[0]] + positions_[v[1]] + positions_[v[2]]) / 3.0f;
            centroid_box.extend(centroid[t]);
        }
    const glm::vec3 extent = glm::max(centroid_box.size(), glm::vec3(1e-30f));
    std::vector<std::pair<uint32_t, uint32_t>> keyed;
    reserveHugePages(keyed, n);
    for (uint32_t t = 0; t < n; ++t)
        if (leaf_kept_[t])
            keyed.push_back({mortonCode((centroid[t] - centroid_box.min) / extent), t});
    // By (code, triangle): a radix sort of the 30-bit codes in two stable passes of 15 bits (the
    // triangles are in order already), a tenth of std::sort's time on a million triangles.
    {
        std::vector<std::pair<uint32_t, uint32_t>> sorted;
        assignHugePages(sorted, keyed.size());
        std::vector<uint32_t> start(size_t(1) << 15);
        for (int shift = 0; shift < 30; shift += 15)
        {
            std::fill(start.begin(), start.end(), 0u);
            for (const auto& k : keyed)
                ++start[(k.first >> shift) & 0x7fff];
            uint32_t sum = 0;
            for (uint32_t& c : start)
                sum += std::exchange(c, sum);
            for (const auto& k : keyed)
                sorted[start[(k.first >> shift) & 0x7fff]++] = k;
            keyed.swap(sorted);
        }
    }
    assignHugePages(input_index_.order, keyed.size());
    assignHugePages(input_index_.code, keyed.size());
    assignHugePages(input_index_.position, n, UINT32_MAX);
    for (uint32_t p = 0; p < keyed.size(); ++p)
    {
        input_index_.order[p] = keyed[p].second;
        input_index_.code[p] = keyed[p].first;
        input_index_.position[keyed[p].second] = p;
    }
    assignHugePages(input_index_.leaf_bounds, n);
    for (uint32_t t = 0; t < n; ++t)
        input_index_.leaf_bounds[t] = leafBounds(t);
}

void Decimator::indexSearch()
{
    const uint32_t n = leaf_count_;
    static_assert(sizeof(input_faces_[0]) == 3 * sizeof(uint32_t), "the input faces as an index array");
    const TriangleView input(positions_.data(), input_faces_[0].data());
    std::vector<uint32_t> kept;
    reserveHugePages(kept, input_index_.order.size());
    for (uint32_t t = 0; t < n; ++t)
        if (leaf_kept_[t])
            kept.push_back(t);
    // A base triangle's cover closes over its own component: overlapping sheets (400 copies of
    // one grid) would otherwise make every search visit every copy, and pull covers across
    // separate parts that come close.
    assignHugePages(input_index_.component, n, 0u);
    triangleComponents(positions_.size(), input.indices, kept, input_index_.component);
    // A linear BVH over the Morton order the merges use, on the decimation's own arrays: 0.1-0.2 s
    // where the SAH tree over a copy of the kept triangles took 0.35-0.6 s on 1.1M triangles. It is
    // built on the second thread during the key-order tail, where it held up the tail's plans and
    // left the cover merges to catch up at the end (docs/decimation.md).
    input_index_.bvh = std::make_unique<TriangleBvh>(input, input_index_.order, std::move(input_index_.code),
                                                     input_index_.component);
}

void Decimator::buildCoverSets(const std::vector<uint32_t>& alive, BaseMesh& base)
{
    using Range = CoverSets::Range;
    CoverSets& covers = base.covers;
    if (worker_.joinable())
    {
        // The second thread has merged as it went; what is left this thread merges too, turn by turn
        // with it (the second may still be building the index).
        waitForWorker(
            [&]
            {
                while (mergeTurn(0))
                {
                }
                return index_ready_.load(std::memory_order_acquire) && dag_.done(0) && dag_.done(1);
            });
        stopWorker();
    }
    else
    {
        startMerges();
        indexSearch();
        dag_.mergeAll(0);
        dag_.mergeAll(1);
    }
    const TriangleBvh& input_bvh = *input_index_.bvh;

    // The union rule alone does not promise that the input surface nearest to every point of a
    // base triangle is in its cover (near concave folds it can belong to a neighbour's history).
    // The points the regular mesh will be built from matter most, so each base triangle's cover
    // is closed over its barycentric grid of step 1/4 (the vertices of two 1->4 subdivisions):
    // the input triangle nearest to each grid point joins the cover.
    constexpr int kGrid = 4;
    constexpr size_t kGridPoints = (kGrid + 1) * (kGrid + 2) / 2;
    constexpr size_t kSmallCover = 16;

    // Each base triangle's cover is closed on its own: the triangles are split between the threads
    // in order, and their lists joined in that order.
    struct Closure
    {
        std::vector<Range> ranges;
        std::vector<uint32_t> counts; // ranges per triangle
        std::vector<Bounds> bounds;
        size_t searches = 0, added = 0;
    };
    const unsigned threads = threadCount(options_.threads, alive.size(), 64);
    std::vector<Closure> parts(threads);
    runParts(threads,
             [&](unsigned part_index, unsigned part_count)
             {
                 Closure& part = parts[part_index];
                 std::vector<Range> gathered, own;
                 const size_t begin = alive.size() * part_index / part_count;
                 const size_t end = alive.size() * (part_index + 1) / part_count;
                 // At most each cover's ranges and one per grid point: reserved at once, so that
                 // the list (17 MB for the 1.1M bunny at 2,000) is neither moved nor touched twice.
                 size_t most = 0;
                 for (size_t i = begin; i < end; ++i)
                     most += dag_.listSize(face_data_[alive[i]].cover) + kGridPoints;
                 reserveHugePages(part.ranges, most);
                 part.counts.reserve(end - begin);
                 part.bounds.reserve(end - begin);
                 for (size_t i = begin; i < end; ++i)
                 {
                     const uint32_t f = alive[i];
                     const uint32_t node = face_data_[f].cover;
                     dag_.listOf(node, gathered);
                     Bounds box = dag_.boundsOf(node);
                     const uint32_t group =
                         gathered.empty()
                             ? 0
                             : input_index_.component[input_index_.order[gathered.front().begin]];

                     const glm::vec3 a = positions_[faces_[f][0]], b = positions_[faces_[f][1]],
                                     c = positions_[faces_[f][2]];
                     // A grid point on a triangle of a small cover (a base triangle that is still an input
                     // triangle, or nearly) has its nearest input surface there already: no search. Near a
                     // vertex of high valence the search visits every triangle around it (a 20,000-gon fan
                     // took 40 s).
                     size_t cover_size = 0;
                     for (const Range& r : gathered)
                         cover_size += r.end - r.begin;
                     const float on_cover = 1e-10f * (glm::dot(b - a, b - a) + glm::dot(c - a, c - a));
                     auto onOwnCover = [&](const glm::vec3& q)
                     {
                         if (cover_size > kSmallCover)
                             return false;
                         for (const Range& r : gathered)
                             for (uint32_t p = r.begin; p < r.end; ++p)
                             {
                                 const auto& t = input_faces_[input_index_.order[p]];
                                 // In double: a small cover near a high-valence vertex is made of slivers,
                                 // which the float routine gets wrong.
                                 const glm::vec3 x = closestPointOnTriangleInDouble(
                                     q, positions_[t[0]], positions_[t[1]], positions_[t[2]]);
                                 if (glm::dot(x - q, x - q) <= on_cover)
                                     return true;
                             }
                         return false;
                     };
                     for (int gi = 0; gi <= kGrid; ++gi)
                         for (int gj = 0; gi + gj <= kGrid; ++gj)
                         {
                             const float u = float(gi) / kGrid, w = float(gj) / kGrid;
                             const glm::vec3 q = a * (1.0f - u - w) + b * u + c * w;
                             if (onOwnCover(q))
                                 continue;
                             ++part.searches;
                             const uint32_t leaf =
                                 input_bvh.closestPoint(q, INFINITY, nullptr, nullptr, group).triangle;
                             const uint32_t p = input_index_.position[leaf];
                             auto it = std::upper_bound(gathered.begin(), gathered.end(), p,
                                                        [](uint32_t x, const Range& r) { return x < r.end; });
                             if (it != gathered.end() && it->begin <= p)
                                 continue;
                             gathered.insert(it, {p, p + 1});
                             for (uint32_t v : input_faces_[leaf])
                                 box.extend(positions_[v]);
                             ++part.added;
                         }
                     coalesceRanges(gathered, own);
                     part.ranges.insert(part.ranges.end(), own.begin(), own.end());
                     part.counts.push_back(uint32_t(own.size()));
                     part.bounds.push_back(box);
                 }
             });
    size_t total = 0;
    for (const Closure& part : parts)
        total += part.ranges.size();
    reserveHugePages(covers.ranges, total);
    covers.range_offsets.reserve(alive.size() + 1);
    covers.range_offsets.push_back(0);
    for (const Closure& part : parts)
    {
        report_.cover_searches += part.searches;
        report_.cover_closure_added += part.added;
        covers.ranges.insert(covers.ranges.end(), part.ranges.begin(), part.ranges.end());
        for (uint32_t count : part.counts)
            covers.range_offsets.push_back(covers.range_offsets.back() + count);
        covers.bounds.insert(covers.bounds.end(), part.bounds.begin(), part.bounds.end());
    }
    covers.order = std::move(input_index_.order);
    covers.position = std::move(input_index_.position);
}

BaseMesh Decimator::extract()
{
    BaseMesh base;
    std::vector<uint32_t> remap(positions_.size(), UINT32_MAX);
    std::vector<uint32_t> alive;
    for (uint32_t f = 0; f < faces_.size(); ++f)
        if (face_data_[f].alive)
            alive.push_back(f);
    // In the order the faces were made, not the order of the slots they reuse: the cooker's
    // later stages and the runtime measured faster on it (a removal's faces come together).
    std::sort(alive.begin(), alive.end(),
              [&](uint32_t a, uint32_t b) { return face_serial_[a] < face_serial_[b]; });

    for (uint32_t f : alive)
        for (uint32_t v : faces_[f])
        {
            if (remap[v] == UINT32_MAX)
            {
                remap[v] = uint32_t(base.mesh.positions.size());
                base.mesh.positions.push_back(input_positions_[internal_to_input_[v]]);
                base.source_vertex.push_back(internal_to_input_[v]);
            }
            base.mesh.indices.push_back(remap[v]);
        }
    for (uint32_t v = 0; v < positions_.size(); ++v)
        if (remap[v] != UINT32_MAX)
            for (uint32_t w : feature_neighbours_[v])
                if (v < w && remap[w] != UINT32_MAX)
                    base.feature_edges.insert(base.feature_edges.end(), {remap[v], remap[w]});
    base.input_feature_edges = input_features_;

    buildCoverSets(alive, base);
    // Back to the input's units (exactly: scale_ is a power of two).
    for (uint32_t f : alive)
        base.triangle_error.push_back(face_data_[f].error / scale_);
    if (scale_ != 1.0f)
        for (Bounds& b : base.covers.bounds)
            b = {b.min / scale_, b.max / scale_, b.empty};
    return base;
}

} // namespace

BaseMesh decimate(const Mesh& input, const DecimateOptions& options, DecimateReport* report_out)
{
    auto start = std::chrono::steady_clock::now();
    DecimateReport report;
    auto since = [](std::chrono::steady_clock::time_point t)
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
    };
    Decimator decimator(input, options, report);
    decimator.seed();
    decimator.startWorker();
    report.setup_seconds = since(start);
    auto stage = std::chrono::steady_clock::now();
    decimator.run();
    report.removal_seconds = since(stage);
    stage = std::chrono::steady_clock::now();
    BaseMesh base = decimator.extract();
    report.cover_seconds = since(stage);

    report.base_vertices = base.mesh.vertexCount();
    report.base_triangles = base.mesh.triangleCount();
    report.cover_total = base.covers.total();
    report.cover_ranges = base.covers.ranges.size();
    for (float e : base.triangle_error)
        report.error_bound = std::max(report.error_bound, double(e));
    report.seconds = since(start);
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
    Decimator decimator(mesh, options, report, false);
    std::vector<VertexClass> classes(mesh.positions.size(), VertexClass::Complex);
    for (uint32_t v = 0; v < mesh.positions.size(); ++v)
        classes[v] = decimator.classifyInput(v);
    return classes;
}

} // namespace wavelod
