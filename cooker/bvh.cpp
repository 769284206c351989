#include "bvh.h"

#include "huge_pages.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

namespace wavelod
{

glm::vec3 closestPointOnTriangleInDouble(const glm::vec3& p, const glm::vec3& a, const glm::vec3& b,
                                         const glm::vec3& c)
{
    const glm::dvec3 P(p), A(a), B(b), C(c);
    glm::dvec3 best = A;
    double best_d = glm::dot(P - A, P - A);
    const glm::dvec3 ends[3][2] = {{A, B}, {B, C}, {C, A}};
    for (const auto& e : ends)
    {
        const glm::dvec3 d = e[1] - e[0];
        const double len = glm::dot(d, d);
        const double t = len > 0.0 ? std::clamp(glm::dot(P - e[0], d) / len, 0.0, 1.0) : 0.0;
        const glm::dvec3 q = e[0] + d * t;
        const double dq = glm::dot(P - q, P - q);
        if (dq < best_d)
            best_d = dq, best = q;
    }
    // The plane's point, if it lies inside: a sample on a needle is on the needle, not on its edge.
    const glm::dvec3 n = glm::cross(B - A, C - A);
    const double nn = glm::dot(n, n);
    if (nn > 0.0 && std::isfinite(nn))
    {
        const glm::dvec3 q = P - n * (glm::dot(n, P - A) / nn);
        const double u = glm::dot(n, glm::cross(B - q, C - q)), v = glm::dot(n, glm::cross(C - q, A - q)),
                     w = glm::dot(n, glm::cross(A - q, B - q));
        const double dq = glm::dot(P - q, P - q);
        if (u >= 0.0 && v >= 0.0 && w >= 0.0 && dq < best_d)
            best = q;
    }
    return glm::vec3(best);
}

bool intersectRayTriangle(const glm::vec3& origin, const glm::vec3& direction, const glm::vec3& a,
                          const glm::vec3& b, const glm::vec3& c, float& t, float& u, float& v)
{
    const glm::vec3 e1 = b - a, e2 = c - a;
    const glm::vec3 p = glm::cross(direction, e2);
    const float det = glm::dot(e1, p);
    if (det == 0.0f || !std::isfinite(det))
        return false;
    const float inv = 1.0f / det;
    const glm::vec3 s = origin - a;
    u = glm::dot(s, p) * inv;
    if (u < 0.0f || u > 1.0f)
        return false;
    const glm::vec3 q = glm::cross(s, e1);
    v = glm::dot(direction, q) * inv;
    if (v < 0.0f || u + v > 1.0f)
        return false;
    t = glm::dot(e2, q) * inv;
    return true;
}

namespace
{

struct Box
{
    glm::vec3 min{std::numeric_limits<float>::infinity()};
    glm::vec3 max{-std::numeric_limits<float>::infinity()};

    void extend(const glm::vec3& p)
    {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    void extend(const Box& b)
    {
        min = glm::min(min, b.min);
        max = glm::max(max, b.max);
    }
    float halfArea() const
    {
        glm::vec3 d = max - min;
        return d.x < 0.0f ? 0.0f : d.x * d.y + d.y * d.z + d.z * d.x;
    }
};

constexpr int kBins = 16;
constexpr uint32_t kMaxLeafSize = 4;
// Past this depth nodes split at the median, so the depth stays below kMaxSahDepth + log2(n) and
// a query's fixed-size stack (kStackSize) cannot overflow even on adversarial input.
constexpr uint32_t kMaxSahDepth = 64;
constexpr int kStackSize = 128;

inline float boxDistanceSq(const glm::vec3& p, const glm::vec3& min, const glm::vec3& max)
{
    glm::vec3 d = glm::max(glm::max(min - p, p - max), glm::vec3(0.0f));
    return glm::dot(d, d);
}

} // namespace

TriangleBvh::TriangleBvh(const Mesh& mesh)
{
    std::vector<uint32_t> all(mesh.triangleCount());
    for (size_t t = 0; t < all.size(); ++t)
        all[t] = uint32_t(t);
    build(mesh, std::move(all));
}

TriangleBvh::TriangleBvh(const Mesh& mesh, std::vector<uint32_t> triangles)
{
    build(mesh, std::move(triangles));
}

namespace
{

// Where each group starts once the triangles are sorted by group (a counting sort): begin[g] ..
// begin[g + 1], for groups 0 .. the largest listed.
std::vector<uint32_t> groupStarts(const std::vector<uint32_t>& triangles,
                                  const std::vector<uint32_t>& group_of)
{
    uint32_t groups = 0;
    for (uint32_t t : triangles)
        groups = std::max(groups, group_of[t] + 1);
    std::vector<uint32_t> begin(size_t(groups) + 1, 0);
    for (uint32_t t : triangles)
        ++begin[group_of[t] + 1];
    for (uint32_t g = 0; g < groups; ++g)
        begin[g + 1] += begin[g];
    return begin;
}

} // namespace

TriangleBvh::TriangleBvh(const Mesh& mesh, std::vector<uint32_t> triangles,
                         const std::vector<uint32_t>& group_of)
{
    // Counting sort by group, keeping the listed order within a group.
    const std::vector<uint32_t> begin = groupStarts(triangles, group_of);
    std::vector<uint32_t> sorted(triangles.size());
    std::vector<uint32_t> next(begin.begin(), begin.end() - 1);
    for (uint32_t t : triangles)
        sorted[next[group_of[t]]++] = t;
    build(mesh, std::move(sorted), begin);
}

TriangleBvh::TriangleBvh(TriangleView mesh, std::vector<uint32_t> triangles, std::vector<uint32_t> keys,
                         const std::vector<uint32_t>& group_of)
{
    if (keys.size() != triangles.size())
        throw std::invalid_argument("TriangleBvh: one key per listed triangle");
    // Counting sort by group, keeping the key order within a group.
    std::vector<uint32_t> begin = groupStarts(triangles, group_of);
    std::vector<uint32_t> sorted, sorted_keys;
    assignHugePages(sorted, triangles.size());
    assignHugePages(sorted_keys, triangles.size());
    std::vector<uint32_t> next(begin.begin(), begin.end() - 1);
    for (size_t i = 0; i < triangles.size(); ++i)
    {
        const uint32_t at = next[group_of[triangles[i]]]++;
        sorted[at] = triangles[i];
        sorted_keys[at] = keys[i];
    }
    if (begin.size() == 1)
        begin.push_back(0);
    // The depth bound (and so the queries' fixed stack) needs each group's keys ascending: a list
    // that is not is sorted here rather than trusted.
    for (size_t g = 0; g + 1 < begin.size(); ++g)
        if (!std::is_sorted(sorted_keys.begin() + begin[g], sorted_keys.begin() + begin[g + 1]))
        {
            std::vector<std::pair<uint32_t, uint32_t>> keyed;
            for (uint32_t i = begin[g]; i < begin[g + 1]; ++i)
                keyed.push_back({sorted_keys[i], sorted[i]});
            std::stable_sort(keyed.begin(), keyed.end(),
                             [](const auto& a, const auto& b) { return a.first < b.first; });
            for (uint32_t i = begin[g]; i < begin[g + 1]; ++i)
                std::tie(sorted_keys[i], sorted[i]) = keyed[i - begin[g]];
        }
    buildSorted(mesh, std::move(sorted), sorted_keys, begin);
}

void TriangleBvh::buildSorted(TriangleView mesh, std::vector<uint32_t> order,
                              const std::vector<uint32_t>& keys, const std::vector<uint32_t>& group_begin)
{
    const size_t count = order.size();
    group_roots_.assign(group_begin.size() - 1, kNoRoot);
    if (count == 0)
        return;
    reserveHugePages(nodes_, 2 * count);
    // Top down, each node's run split where its keys' highest differing bit turns to 1 (the keys
    // share every bit above it, so the run is in two by that bit), or at the middle where all its
    // keys are equal. Each split uses up a bit or halves the run: the depth stays below 32 +
    // log2(n), within a query's stack. Children come after their parents in nodes_.
    struct Task
    {
        uint32_t node, begin, end;
    };
    std::vector<Task> stack;
    for (size_t g = 0; g < group_roots_.size(); ++g)
        if (group_begin[g + 1] > group_begin[g])
        {
            group_roots_[g] = uint32_t(nodes_.size());
            nodes_.push_back({});
            stack.push_back({group_roots_[g], group_begin[g], group_begin[g + 1]});
        }
    while (!stack.empty())
    {
        const Task task = stack.back();
        stack.pop_back();
        Node& node = nodes_[task.node];
        const uint32_t n = task.end - task.begin;
        if (n <= kMaxLeafSize)
        {
            node.first = task.begin;
            node.count = n;
            continue;
        }
        const uint32_t low = keys[task.begin], high = keys[task.end - 1];
        uint32_t mid = task.begin + n / 2;
        if (low != high)
        {
            const uint32_t bit = 0x80000000u >> __builtin_clz(low ^ high);
            mid = uint32_t(std::partition_point(keys.begin() + task.begin, keys.begin() + task.end,
                                                [bit](uint32_t k) { return (k & bit) == 0; }) -
                           keys.begin());
        }
        const uint32_t left_index = uint32_t(nodes_.size());
        node.first = left_index;
        node.count = 0;
        nodes_.push_back({});
        nodes_.push_back({});
        stack.push_back({left_index + 1, mid, task.end});
        stack.push_back({left_index, task.begin, mid});
    }
    // Boxes bottom up: a leaf's from its triangles, a parent's from its children (later in nodes_).
    for (size_t i = nodes_.size(); i-- > 0;)
    {
        Node& node = nodes_[i];
        Box box;
        if (node.count > 0)
            for (uint32_t k = node.first; k < node.first + node.count; ++k)
                for (int c = 0; c < 3; ++c)
                    box.extend(mesh.positions[mesh.indices[size_t(order[k]) * 3 + c]]);
        else
            for (uint32_t child = node.first; child < node.first + 2; ++child)
            {
                box.extend(nodes_[child].min);
                box.extend(nodes_[child].max);
            }
        node.min = box.min;
        node.max = box.max;
    }
    storeLeaves(mesh, std::move(order));
}

void TriangleBvh::build(TriangleView mesh, std::vector<uint32_t> order, std::vector<uint32_t> group_begin)
{
    const size_t count = order.size();
    if (group_begin.empty())
        group_begin = {0, uint32_t(count)};
    group_roots_.assign(group_begin.size() - 1, kNoRoot);
    if (count == 0)
        return;

    // The triangles' boxes and centroids travel with them as they are partitioned, so that every
    // pass over a node's range reads memory in order rather than through the order array. With
    // the big arrays on huge pages (first touches were a fifth of the time on this machine's
    // virtual memory), 1.1M triangles build in 0.42-0.50 s against 0.68-0.73 s before.
    struct Item
    {
        Box box;
        glm::vec3 centroid;
        uint32_t triangle;
        uint8_t bin; // in the node being split
    };
    std::vector<Item> items;
    reserveHugePages(items, count);
    items.resize(count);
    for (size_t i = 0; i < count; ++i)
    {
        Item& item = items[i];
        item.triangle = order[i];
        for (int k = 0; k < 3; ++k)
            item.box.extend(mesh.positions[mesh.indices[size_t(order[i]) * 3 + k]]);
        item.centroid = (item.box.min + item.box.max) * 0.5f;
    }

    // A binary tree over n >= 1 triangles has at most 2n - 1 nodes.
    reserveHugePages(nodes_, 2 * count);
    // A node's box and its triangles' centroid box come from its parent's bins (unions are exact,
    // so they equal what a pass over its triangles would find).
    struct Task
    {
        uint32_t node, begin, end, depth;
        Box bounds, centre_bounds;
    };
    std::vector<Task> stack;
    // Each group is a tree of its own (the first non-empty one's root is node 0).
    for (size_t g = 0; g < group_roots_.size(); ++g)
        if (group_begin[g + 1] > group_begin[g])
        {
            group_roots_[g] = uint32_t(nodes_.size());
            nodes_.push_back({});
            Task root{group_roots_[g], group_begin[g], group_begin[g + 1], 0, {}, {}};
            for (uint32_t i = root.begin; i < root.end; ++i)
            {
                root.bounds.extend(items[i].box);
                root.centre_bounds.extend(items[i].centroid);
            }
            stack.push_back(root);
        }

    while (!stack.empty())
    {
        const Task task = stack.back();
        stack.pop_back();
        Node& node = nodes_[task.node];
        node.min = task.bounds.min;
        node.max = task.bounds.max;
        const uint32_t n = task.end - task.begin;
        if (n <= kMaxLeafSize)
        {
            node.first = task.begin;
            node.count = n;
            continue;
        }

        // Binned SAH over the widest centroid axis.
        const Box& centre_bounds = task.centre_bounds;
        int axis = 0;
        const glm::vec3 extent = centre_bounds.max - centre_bounds.min;
        if (extent.y > extent[axis])
            axis = 1;
        if (extent.z > extent[axis])
            axis = 2;

        uint32_t mid = task.begin;
        Box left_bounds, right_bounds, left_centres, right_centres;
        if (extent[axis] > 0.0f && task.depth < kMaxSahDepth)
        {
            Box bin_boxes[kBins], bin_centres[kBins];
            uint32_t bin_counts[kBins] = {};
            const float scale = kBins / extent[axis];
            // Clamped before the conversion: under an extent of 16 / FLT_MAX the scale is infinite,
            // over FLT_MAX it is 0, and the product inf or NaN, whose conversion to int is
            // undefined (finite coordinates of 1e-40 or 2e38 wrote far outside the bins: a
            // review). NaN goes to the last bin.
            auto binOf = [&](const Item& item)
            {
                const float f = (item.centroid[axis] - centre_bounds.min[axis]) * scale;
                return f < float(kBins - 1) ? int(f) : kBins - 1;
            };
            for (uint32_t i = task.begin; i < task.end; ++i)
            {
                // Kept for the partition: the children's boxes come from these bins, so the
                // partition must see the same bin (recomputed, excess precision could differ).
                const int b = binOf(items[i]);
                items[i].bin = uint8_t(b);
                bin_boxes[b].extend(items[i].box);
                bin_centres[b].extend(items[i].centroid);
                ++bin_counts[b];
            }
            float right_cost[kBins];
            Box right;
            uint32_t right_count = 0;
            for (int b = kBins - 1; b > 0; --b)
            {
                right.extend(bin_boxes[b]);
                right_count += bin_counts[b];
                right_cost[b] = right.halfArea() * float(right_count);
            }
            Box left;
            uint32_t left_count = 0;
            float best_cost = std::numeric_limits<float>::infinity();
            int best_split = -1;
            for (int b = 0; b + 1 < kBins; ++b)
            {
                left.extend(bin_boxes[b]);
                left_count += bin_counts[b];
                float cost = left.halfArea() * float(left_count) + right_cost[b + 1];
                if (left_count > 0 && left_count < n && cost < best_cost)
                    best_cost = cost, best_split = b;
            }
            if (best_split >= 0)
            {
                mid = uint32_t(std::partition(items.begin() + task.begin, items.begin() + task.end,
                                              [&](const Item& item) { return item.bin <= best_split; }) -
                               items.begin());
                for (int b = 0; b < kBins; ++b)
                {
                    (b <= best_split ? left_bounds : right_bounds).extend(bin_boxes[b]);
                    (b <= best_split ? left_centres : right_centres).extend(bin_centres[b]);
                }
            }
        }
        if (mid == task.begin || mid == task.end)
        {
            // No useful SAH split (identical centroids, or too deep): split at the median centroid.
            mid = task.begin + n / 2;
            std::nth_element(items.begin() + task.begin, items.begin() + mid, items.begin() + task.end,
                             [&](const Item& a, const Item& b)
                             { return a.centroid[axis] < b.centroid[axis]; });
            left_bounds = right_bounds = left_centres = right_centres = Box();
            for (uint32_t i = task.begin; i < task.end; ++i)
            {
                (i < mid ? left_bounds : right_bounds).extend(items[i].box);
                (i < mid ? left_centres : right_centres).extend(items[i].centroid);
            }
        }

        const uint32_t left_index = uint32_t(nodes_.size());
        node.first = left_index;
        node.count = 0;
        nodes_.push_back({});
        nodes_.push_back({});
        stack.push_back({left_index + 1, mid, task.end, task.depth + 1, right_bounds, right_centres});
        stack.push_back({left_index, task.begin, mid, task.depth + 1, left_bounds, left_centres});
    }
    for (size_t i = 0; i < count; ++i)
        order[i] = items[i].triangle;
    storeLeaves(mesh, std::move(order));
}

void TriangleBvh::storeLeaves(TriangleView mesh, std::vector<uint32_t> order)
{
    const size_t count = order.size();
    reserveHugePages(triangles_, count);
    triangles_.resize(count);
    ids_ = std::move(order);
    for (size_t i = 0; i < count; ++i)
    {
        const uint32_t* v = &mesh.indices[size_t(ids_[i]) * 3];
        triangles_[i] = {mesh.positions[v[0]], mesh.positions[v[1]], mesh.positions[v[2]]};
    }
    // Thin triangles: the smallest height under 1/10 of the longest edge, where the float
    // routine's region tests cancel (identical meshes of needles measured 8e-5 of their diagonal
    // apart, a cylinder of heights 1/100 to 1/10 of their triangles' length 4e-5). In double, so
    // that tiny scales do not underflow. Comparing two bunnies took no longer (4.0-4.1 s, one
    // thread, 1M samples a side, against a marching-cubes bunny).
    in_double_.assign(count, 0);
    for (size_t i = 0; i < count; ++i)
    {
        const glm::dvec3 a(triangles_[i].a), b(triangles_[i].b), c(triangles_[i].c);
        const glm::dvec3 n = glm::cross(b - a, c - a);
        const double longest =
            std::max({glm::dot(b - a, b - a), glm::dot(c - b, c - b), glm::dot(a - c, a - c)});
        // The float routine's terms go as the fourth power of the edges: out of float's range
        // (edges under 1e-8 or over 1e8) they underflow or overflow, and it is solved in double too.
        in_double_[i] = glm::dot(n, n) <= 1e-2 * longest * longest || !(longest >= 1e-16 && longest <= 1e16);
    }
}

TriangleBvh::Closest TriangleBvh::closestPoint(const glm::vec3& p, float max_distance_sq,
                                               TriangleFilter filter, const void* context,
                                               uint32_t group) const
{
    Closest best;
    best.distance_sq = max_distance_sq;
    const uint32_t root = group < group_roots_.size() ? group_roots_[group] : kNoRoot;
    if (root == kNoRoot)
        return best;

    struct Entry
    {
        uint32_t node;
        float distance_sq;
    };
    Entry stack[kStackSize];
    int top = 0;
    stack[top++] = {root, boxDistanceSq(p, nodes_[root].min, nodes_[root].max)};

    while (top > 0)
    {
        Entry entry = stack[--top];
        if (entry.distance_sq >= best.distance_sq)
            continue;
        const Node& node = nodes_[entry.node];
        if (node.count > 0)
        {
            for (uint32_t i = node.first; i < node.first + node.count; ++i)
            {
                if (filter && !filter(ids_[i], context))
                    continue;
                const Triangle& t = triangles_[i];
                glm::vec3 q = in_double_[i] ? closestPointOnTriangleInDouble(p, t.a, t.b, t.c)
                                            : closestPointOnTriangle(p, t.a, t.b, t.c);
                glm::vec3 d = q - p;
                float dist = glm::dot(d, d);
                if (dist < best.distance_sq)
                {
                    best.distance_sq = dist;
                    best.point = q;
                    best.triangle = ids_[i];
                }
            }
            continue;
        }
        const Node& left = nodes_[node.first];
        const Node& right = nodes_[node.first + 1];
        float dl = boxDistanceSq(p, left.min, left.max);
        float dr = boxDistanceSq(p, right.min, right.max);
        // Nearer child on top of the stack so it is searched first.
        Entry near_entry{node.first, dl}, far_entry{node.first + 1, dr};
        if (dr < dl)
            std::swap(near_entry, far_entry);
        if (far_entry.distance_sq < best.distance_sq)
            stack[top++] = far_entry;
        if (near_entry.distance_sq < best.distance_sq)
            stack[top++] = near_entry;
    }
    return best;
}

} // namespace wavelod

namespace wavelod
{

// raycast and closestPoint walk the tree the same way, written out twice on purpose: one
// traversal template shared through lambdas measured 15-20% slower on distance_bench's queries.
TriangleBvh::RayHit TriangleBvh::raycast(const glm::vec3& origin, const glm::vec3& direction, float t_min,
                                         float t_max, TriangleFilter filter, const void* context,
                                         uint32_t group) const
{
    RayHit best;
    best.t = t_max;
    const uint32_t root = group < group_roots_.size() ? group_roots_[group] : kNoRoot;
    if (root == kNoRoot)
        return best;
    // Slab test; a zero direction component gives +-inf, which the min/max handle.
    const glm::vec3 inv = 1.0f / direction;
    auto enter = [&](const Node& n)
    {
        glm::vec3 t0 = (n.min - origin) * inv, t1 = (n.max - origin) * inv;
        glm::vec3 lo = glm::min(t0, t1), hi = glm::max(t0, t1);
        float near_t = std::max(std::max(lo.x, lo.y), std::max(lo.z, t_min));
        float far_t = std::min(std::min(hi.x, hi.y), std::min(hi.z, best.t));
        return near_t <= far_t ? near_t : std::numeric_limits<float>::infinity();
    };
    struct Entry
    {
        uint32_t node;
        float t;
    };
    Entry stack[kStackSize];
    int top = 0;
    float t_root = enter(nodes_[root]);
    if (t_root == std::numeric_limits<float>::infinity())
        return best;
    stack[top++] = {root, t_root};
    while (top > 0)
    {
        Entry entry = stack[--top];
        if (entry.t >= best.t)
            continue;
        const Node& node = nodes_[entry.node];
        if (node.count > 0)
        {
            for (uint32_t i = node.first; i < node.first + node.count; ++i)
            {
                if (filter && !filter(ids_[i], context))
                    continue;
                const Triangle& tri = triangles_[i];
                float t, u, v;
                if (intersectRayTriangle(origin, direction, tri.a, tri.b, tri.c, t, u, v) && t > t_min &&
                    t < best.t)
                {
                    best.t = t;
                    best.u = u;
                    best.v = v;
                    best.triangle = ids_[i];
                }
            }
            continue;
        }
        float tl = enter(nodes_[node.first]), tr = enter(nodes_[node.first + 1]);
        Entry near_entry{node.first, tl}, far_entry{node.first + 1, tr};
        if (tr < tl)
            std::swap(near_entry, far_entry);
        if (far_entry.t < best.t)
            stack[top++] = far_entry;
        if (near_entry.t < best.t)
            stack[top++] = near_entry;
    }
    if (best.triangle == UINT32_MAX)
        best.t = std::numeric_limits<float>::infinity();
    return best;
}

} // namespace wavelod
