// Cooking a 1-million-triangle mesh (the bunny subdivided twice with bumps, bench_meshes.h) with
// the default options, the time per stage and in all. A plain program, not a Google Benchmark: the
// goal is an absolute one (under 60 s on the 2-core development machine, both cores used).
//
//   build/bin/cook_bench
#include "bench_meshes.h"
#include "cook.h"
#include "heap.h"
#include "parallel.h"

#include "wavelod/wavelod.h"

#include <chrono>
#include <cstdio>

using namespace wavelod;

int main()
{
    keepFreedMemoryForReuse(); // as the wavelod CLI does
    const Mesh input = bench::subdividedBunny();
    CookReport report;
    const std::vector<uint8_t> bytes = cookAsset(input, CookOptions(), &report);
    std::printf(
        "cook of %zu triangles on %u threads: base mesh %.2f s (%zu triangles), regular mesh and "
        "error bounds %.2f s (%zu levels, %zu triangles, %.1f%% scalar), encode %.2f s, checks %.2f s "
        "(%s coarse steps, %zu base tries); total %.2f s, %zu bytes\n",
        input.triangleCount(), threadCount(0, SIZE_MAX, 1), report.seconds_base, report.base_triangles,
        report.seconds_regular, report.levels, report.finest_triangles, 100.0 * report.scalar_fraction,
        report.seconds_encode, report.seconds_checks, report.coarse_steps ? "with" : "without",
        report.base_tries.size(), report.seconds_total, bytes.size());
    // And back: the runtime's load (decode and rebuild every level, error bounds included).
    const auto start = std::chrono::steady_clock::now();
    Asset* asset = nullptr;
    const Status status = loadAsset(bytes.data(), bytes.size(), 0, &asset, nullptr);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("runtime load: %s, %.3f s (%.1f M finest triangles per second)\n", statusName(status),
                seconds, double(report.finest_triangles) / seconds * 1e-6);
    destroyAsset(asset);
    return status == Status::ok ? 0 : 1;
}
