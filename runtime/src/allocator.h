// Every allocation of the runtime goes through the hook set by wavelod::setAllocator: containers
// use this allocator, which throws std::bad_alloc when the hook returns null; the API functions
// catch it and return Status::out_of_memory, so no exception leaves the library.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace wavelod::detail
{

void* allocate(size_t bytes);
void deallocate(void* pointer);

template <typename T> struct Allocator
{
    using value_type = T;

    Allocator() = default;
    template <typename U> Allocator(const Allocator<U>&) {}

    T* allocate(size_t n)
    {
        if (n > size_t(-1) / sizeof(T))
            throw std::bad_alloc();
        void* p = detail::allocate(n * sizeof(T));
        if (!p)
            throw std::bad_alloc();
        return static_cast<T*>(p);
    }
    void deallocate(T* p, size_t) { detail::deallocate(p); }

    template <typename U> bool operator==(const Allocator<U>&) const { return true; }
    template <typename U> bool operator!=(const Allocator<U>&) const { return false; }
};

template <typename T> using Vector = std::vector<T, Allocator<T>>;

} // namespace wavelod::detail
