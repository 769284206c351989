// Process-wide allocator policy for cooking programs (the CLI, the cook benchmark).
#pragma once

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace wavelod
{

// A cook allocates and frees arrays of hundreds of megabytes stage after stage. glibc maps each
// large one on its own and unmaps it when freed, so the next stage faults the same amount of
// memory in again: about 0.5 s of an 8 s cook of a million triangles (the regular-mesh stage took
// 1.84 s instead of 1.32 s). Keeping freed memory in the heap lets the next stage reuse it; the
// peak stays about the same (595 -> 608 MB there). Call once, early in main. Elsewhere: nothing.
inline void keepFreedMemoryForReuse()
{
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 1 << 30);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
#endif
}

} // namespace wavelod
