// Mesh distance at the scale the foundation issue sets: one million samples against a mesh of over
// a million triangles. The baseline is meshopt_simplify halving the same 1.1M-triangle mesh in the
// same run, so the printed ratios carry over between machines; the absolute times are printed too.
//
//   build/bin/distance_bench [--benchmark_filter=...]
#include "bench_meshes.h"
#include "bench_report.h"

#include "bvh.h"
#include "distance.h"
#include "io/mesh_io.h"

#include <benchmark/benchmark.h>
#include <meshoptimizer.h>

#include <glm/geometric.hpp>

#include <cstdio>
#include <map>

using namespace wavelod;

namespace
{

struct Fixture
{
    Mesh bunny;
    Mesh fine;  // 1.1M triangles
    Mesh fine2; // another 1.1M-triangle version of the bunny
    Fixture()
    {
        bunny = readMesh(WAVELOD_BUNNY_PATH);
        fine = bench::subdividedBunny(1e-4f, 1e-4f);
        fine2 = bench::subdividedBunny(2e-4f, 0.0f);
    }
};

const Fixture& fixture()
{
    static Fixture f;
    return f;
}

void baselineMeshoptSimplify(benchmark::State& state)
{
    const Mesh& m = fixture().fine;
    std::vector<unsigned int> out(m.indices.size());
    for (auto _ : state)
    {
        size_t n = meshopt_simplify(out.data(), m.indices.data(), m.indices.size(), &m.positions[0].x,
                                    m.positions.size(), sizeof(glm::vec3), m.indices.size() / 2, 1e-2f);
        benchmark::DoNotOptimize(n);
    }
    state.counters["triangles"] = double(m.triangleCount());
}

void bvhBuild(benchmark::State& state)
{
    const Mesh& m = fixture().fine;
    for (auto _ : state)
    {
        TriangleBvh bvh(m);
        benchmark::DoNotOptimize(bvh.nodeCount());
    }
    state.counters["triangles"] = double(m.triangleCount());
}

// The figure: 1M area samples (on the 70k-triangle bunny) against the 1.1M-triangle mesh,
// BVH build included, all cores.
void samplesAgainstMillionTriangles(benchmark::State& state)
{
    const Fixture& f = fixture();
    DistanceOptions options;
    options.samples = 1000000;
    options.threads = unsigned(state.range(0));
    for (auto _ : state)
    {
        TriangleBvh bvh(f.fine);
        SideDistance d = measureDistance(f.bunny, bvh, options);
        benchmark::DoNotOptimize(d.rms);
    }
    state.counters["samples"] = double(options.samples);
    state.counters["threads"] = double(options.threads);
}

// Two-sided compare of two 1.1M-triangle meshes with 1M samples on each side (two BVH builds).
void compareTwoMillionTriangleMeshes(benchmark::State& state)
{
    const Fixture& f = fixture();
    DistanceOptions options;
    options.samples = 1000000;
    for (auto _ : state)
    {
        DistanceReport r = compareMeshes(f.fine, f.fine2, options);
        benchmark::DoNotOptimize(r.rms);
    }
}

} // namespace

BENCHMARK(baselineMeshoptSimplify)->Apply([](auto* b) { bench::medianOfThree(b); });
BENCHMARK(bvhBuild)->Apply([](auto* b) { bench::medianOfThree(b); });
BENCHMARK(samplesAgainstMillionTriangles)->Arg(1)->Arg(2)->Apply([](auto* b) { bench::medianOfThree(b); });
BENCHMARK(compareTwoMillionTriangleMeshes)->Apply([](auto* b) { bench::medianOfThree(b); });

int main(int argc, char** argv)
{
    benchmark::Initialize(&argc, argv);
    const Fixture& f = fixture();
    std::printf("bunny %zu triangles; fine meshes %zu and %zu triangles\n", f.bunny.triangleCount(),
                f.fine.triangleCount(), f.fine2.triangleCount());
    bench::MedianReporter reporter;
    benchmark::RunSpecifiedBenchmarks(&reporter);

    reporter.printRatios("baselineMeshoptSimplify");
    benchmark::Shutdown();
    return 0;
}
