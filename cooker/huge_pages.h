// Large arrays that are read at random (the decimation's mesh state: its loop follows the error,
// not memory) miss the TLB on most reads with 4 KiB pages. On Linux, transparent huge pages can
// be asked for per range (when the system leaves them to madvise, Debian's default); elsewhere
// this does nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace wavelod
{

// Reserves room for `count` elements and asks for huge pages over it, before anything is written
// there (a page gets its size when first touched). Call on an empty vector; a later growth past
// `count` moves the data to ordinary pages.
template <typename T> void reserveHugePages(std::vector<T>& v, size_t count)
{
    v.reserve(count);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr uintptr_t kHuge = uintptr_t(2) << 20;
    const uintptr_t begin = (reinterpret_cast<uintptr_t>(v.data()) + kHuge - 1) & ~(kHuge - 1);
    const uintptr_t end = (reinterpret_cast<uintptr_t>(v.data() + v.capacity())) & ~(kHuge - 1);
    if (end > begin)
        madvise(reinterpret_cast<void*>(begin), end - begin,
                MADV_HUGEPAGE); // advice only: failure is harmless
#endif
}

// v becomes `count` copies of `value`, on huge pages where they can be had. First touches of small
// pages cost this machine's virtual memory about 2.5 ms per MB (a tenth of a second per 40 MB),
// and the set-up's arrays are all touched at once.
template <typename T> void assignHugePages(std::vector<T>& v, size_t count, const T& value = T())
{
    std::vector<T>().swap(v); // a reused vector's capacity would keep its old pages
    reserveHugePages(v, count);
    v.assign(count, value);
}

} // namespace wavelod
