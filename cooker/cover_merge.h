// The cover sets' merge DAG, built while the decimation runs. Each removal adds a merge node
// whose children are the covers of the fan it replaced (input triangles, "leaves", or older merge
// nodes); a node's cover is the union of its children's (the paper's rule). The lists are kept as
// sorted ranges of positions in a Morton order of the input triangles (see CoverSets), united
// bottom-up: children are always older than their parents, so a node can be merged as soon as
// it is written, and a list is freed when the node that used it last has been merged.
//
//   removal thread:  beginNode, addChild..., endNode     (one writer)
//   merge thread:    mergeNext while hasWork, or mergeAll (one reader, possibly another thread)
#pragma once

#include "decimate.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <vector>

namespace wavelod
{

// A growing array with one writer and readers of the elements below a published count: elements
// live in fixed blocks that never move, so a reader can index them while the writer appends.
class AppendOnlyArray
{
public:
    explicit AppendOnlyArray(size_t max_size = 0) { reset(max_size); }
    void reset(size_t max_size)
    {
        max_blocks_ = max_size / kBlock + 1;
        blocks_ = std::make_unique<std::unique_ptr<uint32_t[]>[]>(max_blocks_);
        size_ = 0;
    }
    size_t size() const { return size_; } // the writer's view
    void push(uint32_t value)
    {
        if (size_ / kBlock >= max_blocks_)
            throw std::length_error("AppendOnlyArray: more elements than reserved");
        if (size_ % kBlock == 0)
            blocks_[size_ / kBlock] = std::make_unique<uint32_t[]>(kBlock);
        blocks_[size_ / kBlock][size_ % kBlock] = value;
        ++size_;
    }
    uint32_t operator[](size_t i) const { return blocks_[i / kBlock][i % kBlock]; }

private:
    static constexpr size_t kBlock = size_t(1) << 16;
    std::unique_ptr<std::unique_ptr<uint32_t[]>[]> blocks_;
    size_t max_blocks_ = 0;
    size_t size_ = 0;
};

// out = the ranges, sorted by start and coalesced (ranges is sorted in place).
void coalesceRanges(std::vector<CoverSets::Range>& ranges, std::vector<CoverSets::Range>& out);

class CoverDag
{
public:
    using Range = CoverSets::Range;
    static constexpr uint32_t kLastUse = 0x80000000u; // child flag: no later node uses this child

    // leaf_count input triangles; at most max_nodes nodes with max_children children in all.
    void reset(uint32_t leaf_count, size_t max_nodes, size_t max_children);

    // ---- the writer ----
    // Node ids follow the leaves: the first node is leaf_count.
    uint32_t beginNode();
    void addChild(uint32_t child, bool last_use);
    void endNode(); // the node becomes visible to the merger
    size_t nodeCount() const { return node_ends_.size(); }

    // ---- the merger ----
    // Needs the Morton position of each leaf and a box per leaf, read-only from then on.
    void startMerging(const std::vector<uint32_t>* position, const std::vector<Bounds>* leaf_bounds);
    bool merging() const { return position_ != nullptr; }
    bool hasWork() const
    {
        return merged_.load(std::memory_order_relaxed) < published_.load(std::memory_order_acquire);
    }
    void mergeNext(); // merges the next published node; only when hasWork()
    void mergeAll();  // merges every published node
    bool done() const
    {
        return merged_.load(std::memory_order_acquire) == published_.load(std::memory_order_acquire);
    }

    // After mergeAll: the cover of a node (leaf or merge node) and its box.
    void listOf(uint32_t node, std::vector<Range>& out) const;
    Bounds boundsOf(uint32_t node) const;

private:
    uint32_t leaf_count_ = 0;
    AppendOnlyArray node_starts_, node_ends_; // node m's children: children_[starts[m] .. ends[m])
    AppendOnlyArray children_;
    size_t current_start_ = 0;
    std::atomic<size_t> published_{0};

    const std::vector<uint32_t>* position_ = nullptr;
    const std::vector<Bounds>* leaf_bounds_ = nullptr;
    std::atomic<size_t> merged_{0};
    std::vector<std::vector<Range>> lists_; // per merge node, until its last user is merged
    std::vector<Bounds> bounds_;            // per merge node
    std::vector<Range> scratch_, merged_scratch_;
};

} // namespace wavelod
