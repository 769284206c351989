// Base-mesh decimation against meshopt_simplify on the same input and target, in the same run:
// 1.1M triangles (the bunny, subdivided twice with small normal offsets) down to 2,000, with the
// cover sets built; and quality (two-sided Hausdorff) at equal triangle counts on fandisk and the
// bunny.
//
//   build/bin/decimate_bench [--benchmark_filter=...]
#include "bench_meshes.h"
#include "bench_report.h"

#include "decimate.h"
#include "distance.h"
#include "heap.h"
#include "io/mesh_io.h"
#include "regular_mesh.h"

#include <benchmark/benchmark.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>

using namespace wavelod;

namespace
{

constexpr size_t kTarget = 2000;

const Mesh& millionTriangles()
{
    static Mesh m = bench::subdividedBunny();
    return m;
}

size_t simplifyWithMeshopt(const Mesh& m, size_t target, std::vector<unsigned int>& out)
{
    out.resize(m.indices.size());
    return meshopt_simplify(out.data(), m.indices.data(), m.indices.size(), &m.positions[0].x,
                            m.positions.size(), sizeof(glm::vec3), target * 3, 1.0f) /
           3;
}

void baselineMeshoptSimplify(benchmark::State& state)
{
    const Mesh& m = millionTriangles();
    std::vector<unsigned int> out;
    size_t triangles = 0;
    for (auto _ : state)
        triangles = simplifyWithMeshopt(m, kTarget, out);
    state.counters["out_triangles"] = double(triangles);
}

void decimateWithCoverSets(benchmark::State& state)
{
    const Mesh& m = millionTriangles();
    DecimateOptions options;
    options.target_triangles = kTarget;
    DecimateReport report;
    for (auto _ : state)
    {
        BaseMesh base = decimate(m, options, &report);
        benchmark::DoNotOptimize(base.covers.ranges.data());
    }
    state.counters["out_triangles"] = double(report.base_triangles);
    state.counters["cover_total"] = double(report.cover_total);
}

// The two sides timed in rounds, each round one run of each back to back (the order alternating
// from round to round), and the ratio taken round by round: this machine's speed wanders by a
// fifth over minutes, which moves the ratio of medians measured minutes apart (Google Benchmark
// runs every repetition of one benchmark before the next) by as much; a ratio of two runs made
// seconds apart moves much less. Prints each round and the median ratio.
void pairedRounds(int rounds)
{
    const Mesh& m = millionTriangles();
    auto seconds = [](auto&& f)
    {
        const auto start = std::chrono::steady_clock::now();
        f();
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    std::vector<unsigned int> out(m.indices.size()); // allocated once, as the baseline benchmark's is
    auto meshopt = [&]
    {
        benchmark::DoNotOptimize(simplifyWithMeshopt(m, kTarget, out));
    };
    auto wavelod = [&]
    {
        DecimateOptions options;
        options.target_triangles = kTarget;
        BaseMesh base = decimate(m, options);
        benchmark::DoNotOptimize(base.covers.ranges.data());
    };
    std::printf("\npaired rounds (one run of each, back to back, alternating which goes first)\n");
    std::printf("%6s %12s %12s %8s\n", "round", "meshopt s", "wavelod s", "ratio");
    std::vector<double> ratios;
    for (int r = 0; r < rounds; ++r)
    {
        double baseline, ours;
        if (r % 2 == 0)
            baseline = seconds(meshopt), ours = seconds(wavelod);
        else
            ours = seconds(wavelod), baseline = seconds(meshopt);
        ratios.push_back(ours / baseline);
        std::printf("%6d %12.3f %12.3f %8.2f\n", r + 1, baseline, ours, ours / baseline);
    }
    std::sort(ratios.begin(), ratios.end());
    const size_t half = ratios.size() / 2;
    const double median = ratios.size() % 2 ? ratios[half] : 0.5 * (ratios[half - 1] + ratios[half]);
    std::printf("median ratio over %d rounds: %.2f (range %.2f-%.2f)\n", rounds, median, ratios.front(),
                ratios.back());
}

void qualityTable(const std::string& path, std::initializer_list<size_t> targets)
{
    Mesh m = readMesh(path);
    std::printf("\n%s (%zu triangles): two-sided Hausdorff / diagonal at equal triangle counts\n",
                path.c_str(), m.triangleCount());
    std::printf("%10s %12s %12s %8s %14s\n", "triangles", "meshopt", "wavelod", "ratio", "wavelod bound");
    for (size_t target : targets)
    {
        std::vector<unsigned int> out;
        Mesh simplified;
        simplified.positions = m.positions;
        size_t n = simplifyWithMeshopt(m, target, out);
        simplified.indices.assign(out.begin(), out.begin() + long(n * 3));
        DecimateOptions options;
        options.target_triangles = n;
        DecimateReport report;
        BaseMesh base = decimate(m, options, &report);
        DistanceOptions d;
        d.samples = 500000;
        DistanceReport ours = compareMeshes(m, base.mesh, d), theirs = compareMeshes(m, simplified, d);
        std::printf("%10zu %12.5f %12.5f %8.2f %14.5f\n", n, theirs.relative(theirs.hausdorff),
                    ours.relative(ours.hausdorff), ours.hausdorff / theirs.hausdorff,
                    report.error_bound / report.diagonal);
    }
}

} // namespace

BENCHMARK(baselineMeshoptSimplify)->Apply([](auto* b) { bench::medianOfThree(b); });
BENCHMARK(decimateWithCoverSets)->Apply([](auto* b) { bench::medianOfThree(b); });

int main(int argc, char** argv)
{
    keepFreedMemoryForReuse(); // as the wavelod CLI does; the same for both sides
    benchmark::Initialize(&argc, argv);
    std::printf("input: %zu triangles, target %zu\n", millionTriangles().triangleCount(), kTarget);
    bench::MedianReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);
    const bool timed = reporter.printRatios("baselineMeshoptSimplify");
    // WAVELOD_BENCH_ROUNDS=0 skips the paired rounds.
    const char* rounds = std::getenv("WAVELOD_BENCH_ROUNDS");
    if (timed && (!rounds || std::atoi(rounds) > 0))
        pairedRounds(rounds ? std::atoi(rounds) : 5);
    {
        // The cooker's stages so far on the same 1.1M triangles: the base mesh at 1% and the
        // regular mesh on it (until the finest level reaches the input's triangle count).
        DecimateOptions options;
        options.target_ratio = 0.01;
        DecimateReport decimate_report;
        BaseMesh base_mesh = decimate(millionTriangles(), options, &decimate_report);
        RegularMeshReport regular_report;
        buildRegularMesh(millionTriangles(), base_mesh, {}, &regular_report);
        std::printf("\ncooker stages on %zu triangles: base mesh at 1%% (%zu triangles) %.3f s, regular mesh "
                    "(%zu levels, %zu triangles, %.1f%% scalar coefficients) %.3f s\n",
                    millionTriangles().triangleCount(), base_mesh.mesh.triangleCount(),
                    decimate_report.seconds, regular_report.levels, regular_report.triangles,
                    100.0 * regular_report.scalarFraction(), regular_report.seconds);
    }
    qualityTable(WAVELOD_FANDISK_PATH, {130, 300, 1000, 3000});
    qualityTable(WAVELOD_BUNNY_PATH, {700, 2000, 7000});
    benchmark::Shutdown();
    return 0;
}
