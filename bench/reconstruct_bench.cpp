// The initial mesh from range images at the size the range-image issue sets: 8 views of
// 512 x 512 of the bunny and of fandisk, at a voxel of 1/256 of the diagonal, both cores. The
// baseline is meshopt_simplify halving the reconstructed mesh in the same run (a yardstick of the
// machine's speed, as in the other benchmarks).
//
//   build/bin/reconstruct_bench
#include "distance.h"
#include "io/mesh_io.h"
#include "range_image.h"
#include "reconstruct.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

using namespace wavelod;

namespace
{

template <typename F> double medianSeconds(F&& f, int runs = 3)
{
    std::vector<double> times;
    for (int i = 0; i < runs; ++i)
    {
        auto start = std::chrono::steady_clock::now();
        f();
        times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
    std::sort(times.begin(), times.end());
    return times[times.size() / 2];
}

} // namespace

int main()
{
    std::printf("%-10s %8s %10s %12s %10s %10s %12s %12s\n", "mesh", "points", "triangles", "reconstruct",
                "scan", "meshopt", "x meshopt", "rms/voxel");
    for (const std::string& path : {std::string(WAVELOD_BUNNY_PATH), std::string(WAVELOD_FANDISK_PATH)})
    {
        Mesh original = readMesh(path);
        const float voxel = float(computeBounds(original).diagonal()) / 256.0f;
        ScanSet scans;
        double scan_s = medianSeconds([&] { scans = scanMesh(original, ringViews(8), ScanOptions{}); });
        ReconstructOptions options;
        options.voxel = voxel;
        ReconstructReport report;
        Mesh mesh;
        double reconstruct_s = medianSeconds([&] { mesh = reconstructFromScans(scans, options, &report); });
        std::vector<unsigned int> out(mesh.indices.size());
        double meshopt_s = medianSeconds(
            [&]
            {
                meshopt_simplify(out.data(), mesh.indices.data(), mesh.indices.size(), &mesh.positions[0].x,
                                 mesh.positions.size(), sizeof(glm::vec3), mesh.indices.size() / 2, 1e-2f);
            });
        DistanceOptions d;
        d.samples = 300000;
        DistanceReport r = compareMeshes(original, mesh, d);
        std::string name = path.substr(path.find_last_of('/') + 1);
        std::printf("%-10s %8zu %10zu %11.3fs %9.3fs %9.3fs %12.2f %12.3f\n", name.c_str(), report.points,
                    mesh.triangleCount(), reconstruct_s, scan_s, meshopt_s, reconstruct_s / meshopt_s,
                    r.backward.rms / voxel);
    }
    return 0;
}
