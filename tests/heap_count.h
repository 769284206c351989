// Counts the global operator new calls of this thread (every form, aligned too), for the tests that the runtime allocates
// only through its hook (wavelod::setAllocator) and never per frame: a plain std::vector or new in
// the runtime bypasses the hook, so counting the hook's calls alone cannot see it. The test binary
// replaces the global operator new and delete (heap_count.cpp); other threads are not counted.
#pragma once

#include <cstddef>

namespace wavelod::test
{

class HeapCount
{
public:
    HeapCount();
    ~HeapCount();
    HeapCount(const HeapCount&) = delete;
    HeapCount& operator=(const HeapCount&) = delete;

    // operator new calls on this thread since construction (nested counts see their own).
    size_t calls() const { return calls_; }

private:
    size_t calls_ = 0;
    size_t* outer_ = nullptr;
};

} // namespace wavelod::test
