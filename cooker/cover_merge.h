// The cover sets' merge DAG, built while the decimation runs. Each removal adds a merge node
// whose children are the covers of the fan it replaced (input triangles, "leaves", or older merge
// nodes); a node's cover is the union of its children's (the paper's rule). The lists are kept as
// sorted ranges of positions in a Morton order of the input triangles (see CoverSets), united
// bottom-up. Nodes are written to one of two queues, each with one writer and one merger (the
// removals of two halves of the mesh go on at once, docs/decimation.md); within a queue children
// are older than their parents, and a child in the other queue must be merged before a parent
// that names it is written. A list is freed when the node that used it last has been merged.
//
//   writer of queue q:  beginNode(q, id), addChild(q, ...)..., endNode(q)
//   merger of queue q:  mergeNext(q) while hasWork(q), or mergeAll(q) (possibly another thread)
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
    static constexpr unsigned kQueues = 2;

    // leaf_count input triangles; node ids leaf_count .. leaf_count + max_nodes, each written
    // once; at most max_children children in all per queue.
    void reset(uint32_t leaf_count, size_t max_nodes, size_t max_children);

    // ---- the writer of queue q ----
    void beginNode(unsigned q, uint32_t id);
    void addChild(unsigned q, uint32_t child, bool last_use);
    void endNode(unsigned q); // the node becomes visible to the queue's merger

    // ---- the merger of queue q ----
    // Needs the Morton position of each leaf and a box per leaf, read-only from then on.
    void startMerging(const std::vector<uint32_t>* position, const std::vector<Bounds>* leaf_bounds);
    bool merging() const { return position_ != nullptr; }
    bool hasWork(unsigned q) const
    {
        return queues_[q].merged.load(std::memory_order_relaxed) <
               queues_[q].published.load(std::memory_order_acquire);
    }
    void mergeNext(unsigned q); // merges the queue's next published node; only when hasWork(q)
    void mergeAll(unsigned q);  // merges every node the queue has published
    bool done(unsigned q) const
    {
        return queues_[q].merged.load(std::memory_order_acquire) ==
               queues_[q].published.load(std::memory_order_acquire);
    }

    // After mergeAll: the cover of a node (leaf or merge node) and its box.
    void listOf(uint32_t node, std::vector<Range>& out) const;
    Bounds boundsOf(uint32_t node) const;
    size_t listSize(uint32_t node) const
    {
        return node < leaf_count_ ? 1 : lists_[node - leaf_count_].size();
    }

private:
    struct Head // of a list being united: its next range and its end
    {
        const Range* at;
        const Range* end;
    };
    struct Queue
    {
        AppendOnlyArray children; // node m's children: children[start[m] .. end[m])
        AppendOnlyArray order;    // node ids as written
        size_t current_start = 0;
        uint32_t current_id = 0;
        std::atomic<size_t> published{0};
        std::atomic<size_t> merged{0};
        std::vector<Range> scratch, merged_scratch; // the merger's
        std::vector<Head> heads;                    // the merger's: the lists being united
    };
    uint32_t leaf_count_ = 0;
    std::vector<uint32_t> start_, end_; // per node (id - leaf_count), into its queue's children
    Queue queues_[kQueues];

    const std::vector<uint32_t>* position_ = nullptr;
    const std::vector<Bounds>* leaf_bounds_ = nullptr;
    std::vector<std::vector<Range>> lists_; // per node, until its last user is merged
    std::vector<Bounds> bounds_;            // per node
};

} // namespace wavelod
