// The cooker's threading: work split across the hardware threads (two on the project's
// machines), each part run by its own std::thread and the caller's thread taking part 0.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

#if defined(__linux__)
#include <sched.h>
#endif

namespace wavelod
{

// The CPUs this process may run on: the hardware threads, fewer under an affinity mask (taskset,
// a container's cpuset). More threads than that only take turns.
inline unsigned availableThreads()
{
    unsigned threads = std::max(1u, std::thread::hardware_concurrency());
#if defined(__linux__)
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof(set), &set) == 0)
        threads = std::min(threads, std::max(1u, unsigned(CPU_COUNT(&set))));
#endif
    return threads;
}

// `requested` threads (0: all available ones), but no more than one per `grain` items.
inline unsigned threadCount(unsigned requested, size_t items, size_t grain = 1)
{
    unsigned threads = requested ? requested : availableThreads();
    return unsigned(
        std::max<size_t>(1, std::min<size_t>(threads, (items + grain - 1) / std::max<size_t>(grain, 1))));
}

// Calls part(p, threads) for p in [0, threads), each on its own thread; returns when all are done.
// A part that throws does not end the process: the first part's exception (in part order) is
// rethrown here once every part has finished; a part whose thread cannot be started runs on the
// caller's thread.
template <typename Part> void runParts(unsigned threads, const Part& part)
{
    std::vector<std::exception_ptr> errors(threads);
    auto run = [&](unsigned p)
    {
        try
        {
            part(p, threads);
        }
        catch (...)
        {
            errors[p] = std::current_exception();
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(threads);
    std::vector<unsigned> here; // parts without a thread of their own
    for (unsigned p = 1; p < threads; ++p)
    {
        try
        {
            pool.emplace_back(run, p);
        }
        catch (const std::system_error&)
        {
            here.push_back(p);
        }
    }
    run(0);
    for (unsigned p : here)
        run(p);
    for (std::thread& t : pool)
        t.join();
    for (const std::exception_ptr& e : errors)
        if (e)
            std::rethrow_exception(e);
}
// Calls work(i) for i in [0, items), handing the items out one by one to `threads` threads.
template <typename Work> void parallelFor(size_t items, unsigned threads, const Work& work)
{
    std::atomic<size_t> next{0};
    runParts(threadCount(threads, items),
             [&](unsigned, unsigned)
             {
                 for (size_t i = next++; i < items; i = next++)
                     work(i);
             });
}

} // namespace wavelod
