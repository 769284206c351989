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

    // The leaf children, sorted, are one list; each merge child's list is another. They are united
    // in one pass, the next range always the one with the smallest start among the lists' heads
    // (a node has a handful of lists). United pairwise, the growing list was read again for every
    // child: 95 million ranges read for 23 million written on a million triangles.
    std::vector<Range>& leaves = queue.scratch;
    leaves.clear();
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = queue.children[i] & ~kLastUse;
        if (child < n)
            leaves.push_back({(*position_)[child], (*position_)[child] + 1});
    }
    std::sort(leaves.begin(), leaves.end(), [](const Range& a, const Range& b) { return a.begin < b.begin; });
    std::vector<Head>& heads = queue.heads;
    heads.clear();
    size_t total = leaves.size();
    if (!leaves.empty())
        heads.push_back({leaves.data(), leaves.data() + leaves.size()});
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = queue.children[i] & ~kLastUse;
        const Bounds child_box = boundsOf(child);
        box.extend(child_box.min);
        box.extend(child_box.max);
        // A merge node's list is never empty until its last user frees it: an empty one here
        // would be a child not yet merged (from the other queue) or already freed.
        assert(child < n || !lists_[child - n].empty());
        if (child >= n && !lists_[child - n].empty())
        {
            const std::vector<Range>& l = lists_[child - n];
            heads.push_back({l.data(), l.data() + l.size()});
            total += l.size();
        }
    }
    std::vector<Range>& united = queue.merged_scratch;
    united.clear();
    united.reserve(total);
    size_t live = heads.size();
    while (live > 1)
    {
        size_t best = 0;
        for (size_t h = 1; h < live; ++h)
            if (heads[h].at->begin < heads[best].at->begin)
                best = h;
        append(united, *heads[best].at);
        if (++heads[best].at == heads[best].end)
            heads[best] = heads[--live];
    }
    if (live == 1)
        for (const Range* r = heads[0].at; r != heads[0].end; ++r)
            append(united, *r);
    list.assign(united.begin(), united.end());
    for (uint32_t i = first; i < last; ++i)
        if (queue.children[i] & kLastUse)
        {
            const uint32_t child = queue.children[i] & ~kLastUse;
            if (child >= n)
                std::vector<Range>().swap(lists_[child - n]);
        }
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
