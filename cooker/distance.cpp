#include "distance.h"

#include "error.h"
#include "parallel.h"
#include "random.h"

#include <glm/geometric.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <memory>
#include <thread>

namespace wavelod
{

namespace
{

constexpr size_t kChunk = 8192; // samples per work item; the reduction runs over chunks in order

struct ChunkResult
{
    double sum = 0.0, sum_sq = 0.0, max = 0.0;
    glm::vec3 max_at{0.0f};
};

} // namespace

double DistanceReport::psnr() const
{
    if (rms <= 0.0)
        return std::numeric_limits<double>::infinity();
    return 20.0 * std::log10(diagonal / rms);
}

SideDistance measureDistance(const Mesh& from, const TriangleBvh& to, const DistanceOptions& options)
{
    SideDistance result;
    const size_t triangles = from.triangleCount();

    // Systematic sampling along the cumulative area: sample k sits at (k + u) / N of the total,
    // so every triangle gets its share (a triangle of area A/N gets one sample) and the result
    // does not depend on how the work is split between threads.
    std::vector<double> cumulative(triangles + 1, 0.0);
    for (size_t t = 0; t < triangles; ++t)
    {
        glm::dvec3 a = from.positions[from.indices[t * 3]];
        glm::dvec3 b = from.positions[from.indices[t * 3 + 1]];
        glm::dvec3 c = from.positions[from.indices[t * 3 + 2]];
        cumulative[t + 1] = cumulative[t] + 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    const double total = cumulative[triangles];
    const size_t samples = total > 0.0 ? options.samples : 0;
    const double offset = unitDouble(splitmix64(options.seed));

    const size_t chunks = (samples + kChunk - 1) / kChunk;
    std::vector<ChunkResult> chunk_results(chunks);
    parallelFor(chunks, options.threads,
                [&](size_t chunk)
                {
                    ChunkResult r;
                    size_t begin = chunk * kChunk, end = std::min(samples, begin + kChunk);
                    double position = (double(begin) + offset) / double(samples) * total;
                    size_t t = size_t(std::upper_bound(cumulative.begin(), cumulative.end(), position) -
                                      cumulative.begin());
                    t = std::min(std::max<size_t>(t, 1), triangles) - 1;
                    for (size_t k = begin; k < end; ++k)
                    {
                        position = (double(k) + offset) / double(samples) * total;
                        while (t + 1 < triangles && cumulative[t + 1] <= position)
                            ++t;
                        uint64_t h = splitmix64(options.seed ^ (uint64_t(k) * 0xd1b54a32d192ed03ull));
                        double r1 = std::sqrt(unitDouble(h)), r2 = unitDouble(splitmix64(h));
                        glm::dvec3 a = from.positions[from.indices[t * 3]];
                        glm::dvec3 b = from.positions[from.indices[t * 3 + 1]];
                        glm::dvec3 c = from.positions[from.indices[t * 3 + 2]];
                        glm::vec3 p = glm::vec3(a * (1.0 - r1) + b * (r1 * (1.0 - r2)) + c * (r1 * r2));
                        double d = std::sqrt(double(to.closestPoint(p).distance_sq));
                        r.sum += d;
                        r.sum_sq += d * d;
                        if (d > r.max)
                            r.max = d, r.max_at = p;
                    }
                    chunk_results[chunk] = r;
                });

    double sum = 0.0, sum_sq = 0.0;
    for (const ChunkResult& r : chunk_results)
    {
        sum += r.sum;
        sum_sq += r.sum_sq;
        if (r.max > result.max)
            result.max = r.max, result.max_at = r.max_at;
    }
    result.samples = samples;
    if (samples > 0)
    {
        result.mean = sum / double(samples);
        result.rms = std::sqrt(sum_sq / double(samples));
    }

    if (options.sample_vertices)
    {
        std::vector<bool> used(from.positions.size(), false);
        for (uint32_t i : from.indices)
            used[i] = true;
        const size_t vertex_chunks = (from.positions.size() + kChunk - 1) / kChunk;
        std::vector<ChunkResult> vertex_results(vertex_chunks);
        parallelFor(vertex_chunks, options.threads,
                    [&](size_t chunk)
                    {
                        ChunkResult r;
                        size_t begin = chunk * kChunk, end = std::min(from.positions.size(), begin + kChunk);
                        for (size_t v = begin; v < end; ++v)
                        {
                            if (!used[v])
                                continue;
                            double d = std::sqrt(double(to.closestPoint(from.positions[v]).distance_sq));
                            if (d > r.max)
                                r.max = d, r.max_at = from.positions[v];
                        }
                        vertex_results[chunk] = r;
                    });
        for (const ChunkResult& r : vertex_results)
            if (r.max > result.max)
                result.max = r.max, result.max_at = r.max_at;
    }
    return result;
}

DistanceReport compareMeshes(const Mesh& reference, const Mesh& candidate, const DistanceOptions& options)
{
    if (reference.triangleCount() == 0)
        throw Error("the reference mesh has no triangles");
    if (candidate.triangleCount() == 0)
        throw Error("the candidate mesh has no triangles");
    // Samples are spread by area: a mesh of only degenerate triangles has none to give.
    if (!(surfaceArea(reference) > 0.0))
        throw Error("the reference mesh has no area (every triangle is degenerate)");
    if (!(surfaceArea(candidate) > 0.0))
        throw Error("the candidate mesh has no area (every triangle is degenerate)");

    DistanceReport report;
    report.diagonal = computeBounds(reference).diagonal();

    // The two trees are independent: build them on two threads when there are two.
    std::unique_ptr<TriangleBvh> reference_bvh, candidate_bvh;
    if (options.threads != 1 && availableThreads() > 1)
    {
        std::thread builder([&] { candidate_bvh = std::make_unique<TriangleBvh>(candidate); });
        reference_bvh = std::make_unique<TriangleBvh>(reference);
        builder.join();
    }
    else
    {
        reference_bvh = std::make_unique<TriangleBvh>(reference);
        candidate_bvh = std::make_unique<TriangleBvh>(candidate);
    }
    report.forward = measureDistance(reference, *candidate_bvh, options);
    report.backward = measureDistance(candidate, *reference_bvh, options);

    report.hausdorff = std::max(report.forward.max, report.backward.max);
    const double n_f = double(report.forward.samples), n_b = double(report.backward.samples);
    if (n_f + n_b > 0.0)
    {
        report.mean = (report.forward.mean * n_f + report.backward.mean * n_b) / (n_f + n_b);
        report.rms = std::sqrt((report.forward.rms * report.forward.rms * n_f +
                                report.backward.rms * report.backward.rms * n_b) /
                               (n_f + n_b));
    }
    return report;
}

} // namespace wavelod
