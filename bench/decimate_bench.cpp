// Base-mesh decimation against meshopt_simplify on the same input and target, in the same run:
// 1.1M triangles (the bunny, subdivided twice with small normal offsets) down to 2,000, with the
// cover sets built; and quality (two-sided Hausdorff) at equal triangle counts on fandisk and the
// bunny.
//
//   build/bin/decimate_bench [--benchmark_filter=...]
#include "bench_meshes.h"
#include "bench_report.h"

#include "decimate.h"
#include "heap.h"
#include "distance.h"
#include "io/mesh_io.h"
#include "regular_mesh.h"

#include <benchmark/benchmark.h>
#include <meshoptimizer.h>

#include <cstdio>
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
    reporter.printRatios("baselineMeshoptSimplify");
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
