#include "cover_merge.h"

#include "error.h"

#include <algorithm>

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
    node_starts_.reset(max_nodes);
    node_ends_.reset(max_nodes);
    children_.reset(max_children);
    current_start_ = 0;
    published_.store(0, std::memory_order_relaxed);
    position_ = nullptr;
    leaf_bounds_ = nullptr;
    merged_.store(0, std::memory_order_relaxed);
    lists_.clear();
    bounds_.clear();
}

uint32_t CoverDag::beginNode()
{
    current_start_ = children_.size();
    return leaf_count_ + uint32_t(node_ends_.size());
}

void CoverDag::addChild(uint32_t child, bool last_use)
{
    children_.push(child | (last_use ? kLastUse : 0u));
}

void CoverDag::endNode()
{
    node_starts_.push(uint32_t(current_start_));
    node_ends_.push(uint32_t(children_.size()));
    published_.store(node_ends_.size(), std::memory_order_release);
}

void CoverDag::startMerging(const std::vector<uint32_t>* position, const std::vector<Bounds>* leaf_bounds)
{
    position_ = position;
    leaf_bounds_ = leaf_bounds;
}

void CoverDag::mergeNext()
{
    const size_t m = merged_.load(std::memory_order_relaxed);
    const uint32_t first = node_starts_[m], last = node_ends_[m];
    const uint32_t n = leaf_count_;
    lists_.emplace_back();
    bounds_.emplace_back();
    std::vector<Range>& list = lists_.back();
    Bounds& box = bounds_.back();

    // The leaf children, sorted, are one list; each merge child's list is another. Most nodes
    // have a handful of children, so the lists are united pairwise, each step linear.
    scratch_.clear();
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = children_[i] & ~kLastUse;
        if (child < n)
            scratch_.push_back({(*position_)[child], (*position_)[child] + 1});
    }
    std::sort(scratch_.begin(), scratch_.end(),
              [](const Range& a, const Range& b) { return a.begin < b.begin; });
    for (const Range& r : scratch_)
        append(list, r);
    for (uint32_t i = first; i < last; ++i)
    {
        const uint32_t child = children_[i] & ~kLastUse;
        const Bounds child_box = boundsOf(child);
        box.extend(child_box.min);
        box.extend(child_box.max);
        if (child < n)
            continue;
        unite(list, lists_[child - n], merged_scratch_);
        list.swap(merged_scratch_);
        if (children_[i] & kLastUse)
            std::vector<Range>().swap(lists_[child - n]);
    }
    list.shrink_to_fit();
    merged_.store(m + 1, std::memory_order_release);
}

void CoverDag::mergeAll()
{
    while (hasWork())
        mergeNext();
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
