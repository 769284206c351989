#include "cover_merge.h"

#include "error.h"
#include "huge_pages.h"

#include <algorithm>
#include <cassert>

namespace wavelod
{

namespace
{

using Range = CoverSets::Range;

// Appends r to a sorted, coalesced list.
void append(std::vector<Range>& out, const Range& r)
{
    if (!out.empty() && r.begin <= out.back().end)
        out.back().end = std::max(out.back().end, r.end);
    else
        out.push_back(r);
}

// out = a | b, both sorted and coalesced: linear in their lengths.
void unite(const std::vector<Range>& a, const std::vector<Range>& b, std::vector<Range>& out)
{
    out.clear();
    out.reserve(a.size() + b.size());
    size_t i = 0, j = 0;
    while (i < a.size() || j < b.size())
        append(out, j == b.size() || (i < a.size() && a[i].begin < b[j].begin) ? a[i++] : b[j++]);
}

} // namespace

void coalesceRanges(std::vector<Range>& ranges, std::vector<Range>& out)
{
    std::sort(ranges.begin(), ranges.end(), [](const Range& a, const Range& b) { return a.begin < b.begin; });
    out.clear();
    for (const Range& r : ranges)
        append(out, r);
}

void CoverDag::reset(uint32_t leaf_count, size_t max_nodes, size_t max_children)
{
    // Node ids share 32 bits with the last-use flag.
    if (uint64_t(leaf_count) + max_nodes >= kLastUse)
        throw Error("the mesh has too many triangles and vertices for the cover sets' node ids");
    leaf_count_ = leaf_count;
    // Per node, so that a node's id can be its removed vertex: on huge pages, as the first
    // touches of tens of megabytes on small pages cost a tenth of a second on this machine.
    auto fresh = [max_nodes](auto& v, auto value)
    {
        v = {};
        reserveHugePages(v, max_nodes);
        v.assign(max_nodes, value);
    };
    fresh(start_, 0u);
    fresh(end_, 0u);
    for (Queue& q : queues_)
    {
        q.children.reset(max_children);
        q.order.reset(max_nodes);
        q.current_start = 0;
        q.published.store(0, std::memory_order_relaxed);
        q.merged.store(0, std::memory_order_relaxed);
    }
    position_ = nullptr;
    leaf_bounds_ = nullptr;
    fresh(lists_, std::vector<Range>());
    fresh(bounds_, Bounds());
}

void CoverDag::beginNode(unsigned q, uint32_t id)
{
    Queue& queue = queues_[q];
    queue.current_start = queue.children.size();
    queue.current_id = id;
}

void CoverDag::addChild(unsigned q, uint32_t child, bool last_use)
{
    queues_[q].children.push(child | (last_use ? kLastUse : 0u));
}

void CoverDag::endNode(unsigned q)
{
    Queue& queue = queues_[q];
    const uint32_t m = queue.current_id - leaf_count_;
    start_[m] = uint32_t(queue.current_start);
    end_[m] = uint32_t(queue.children.size());
    queue.order.push(queue.current_id);
    queue.published.store(queue.order.size(), std::memory_order_release);
}

void CoverDag::startMerging(const std::vector<uint32_t>* position, const std::vector<Bounds>* leaf_bounds)
{
    position_ = position;
    leaf_bounds_ = leaf_bounds;
}

void CoverDag::mergeNext(unsigned q)
{
    Queue& queue = queues_[q];
    const size_t k = queue.merged.load(std::memory_order_relaxed);
    assert(k < queue.published.load(std::memory_order_acquire) && "mergeNext without hasWork");
    const uint32_t m = queue.order[k] - leaf_count_;
    const uint32_t first = start_[m], last = end_[m];
    const uint32_t n = leaf_count_;
    std::vector<Range>& list = lists_[m];
    Bounds& box = bounds_[m];

    // The leaf children, sorted, are one list; each merge child's list is another. Most nodes
    // have a handful of children, so the lists are united pairwise, each step linear.
    std::vector<Range>& scratch = queue.scratch;
    scratch.clear();
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = queue.children[i] & ~kLastUse;
        if (child < n)
            scratch.push_back({(*position_)[child], (*position_)[child] + 1});
    }
    std::sort(scratch.begin(), scratch.end(),
              [](const Range& a, const Range& b) { return a.begin < b.begin; });
    for (const Range& r : scratch)
        append(list, r);
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = queue.children[i] & ~kLastUse;
        const Bounds child_box = boundsOf(child);
        box.extend(child_box.min);
        box.extend(child_box.max);
        if (child < n)
            continue;
        unite(list, lists_[child - n], queue.merged_scratch);
        list.swap(queue.merged_scratch);
        if (queue.children[i] & kLastUse)
            std::vector<Range>().swap(lists_[child - n]);
    }
    list.shrink_to_fit();
    queue.merged.store(k + 1, std::memory_order_release);
}

void CoverDag::mergeAll(unsigned q)
{
    while (hasWork(q))
        mergeNext(q);
}

void CoverDag::listOf(uint32_t node, std::vector<Range>& out) const
{
    if (node < leaf_count_)
        out.assign(1, Range{(*position_)[node], (*position_)[node] + 1});
    else
        out = lists_[node - leaf_count_];
}

Bounds CoverDag::boundsOf(uint32_t node) const
{
    return node < leaf_count_ ? (*leaf_bounds_)[node] : bounds_[node - leaf_count_];
}

} // namespace wavelod
