#include "heap_count.h"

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

// The replacements: malloc and free underneath, counted while a HeapCount lives on this thread.
// The aligned forms are left to the library, which pairs them with its own aligned delete.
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
