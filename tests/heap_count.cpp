#include "heap_count.h"

#include <algorithm>
#include <cstdlib>
#include <new>

namespace
{
thread_local size_t* t_calls = nullptr;

void* allocate(std::size_t n)
{
    if (t_calls)
        ++*t_calls;
    return std::malloc(n ? n : 1);
}

void* allocateAligned(std::size_t n, std::align_val_t alignment)
{
    if (t_calls)
        ++*t_calls;
    const std::size_t a = std::max(std::size_t(alignment), sizeof(void*));
    void* p = nullptr;
    return posix_memalign(&p, a, n ? n : 1) == 0 ? p : nullptr;
}
} // namespace

namespace wavelod::test
{
HeapCount::HeapCount() : outer_(t_calls)
{
    t_calls = &calls_;
}
HeapCount::~HeapCount()
{
    t_calls = outer_;
}
} // namespace wavelod::test

// The replacements: malloc (posix_memalign for the aligned forms) and free underneath, counted
// while a HeapCount lives on this thread.
void* operator new(std::size_t n)
{
    if (void* p = allocate(n))
        return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n)
{
    if (void* p = allocate(n))
        return p;
    throw std::bad_alloc();
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept
{
    return allocate(n);
}
void* operator new[](std::size_t n, const std::nothrow_t&) noexcept
{
    return allocate(n);
}
void operator delete(void* p) noexcept
{
    std::free(p);
}
void operator delete[](void* p) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept
{
    std::free(p);
}
void operator delete(void* p, const std::nothrow_t&) noexcept
{
    std::free(p);
}
void operator delete[](void* p, const std::nothrow_t&) noexcept
{
    std::free(p);
}
void* operator new(std::size_t n, std::align_val_t a)
{
    if (void* p = allocateAligned(n, a))
        return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a)
{
    if (void* p = allocateAligned(n, a))
        return p;
    throw std::bad_alloc();
}
void* operator new(std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept
{
    return allocateAligned(n, a);
}
void* operator new[](std::size_t n, std::align_val_t a, const std::nothrow_t&) noexcept
{
    return allocateAligned(n, a);
}
void operator delete(void* p, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept
{
    std::free(p);
}
void operator delete(void* p, std::align_val_t, const std::nothrow_t&) noexcept
{
    std::free(p);
}
void operator delete[](void* p, std::align_val_t, const std::nothrow_t&) noexcept
{
    std::free(p);
}
