#include "../error.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../range_image.h"
#include "../reconstruct.h"
#include "args.h"
#include "commands.h"

#include <cstdio>

namespace wavelod::cli
{

int runMeshFromScans(const std::vector<std::string>& argv)
{
    Args args(argv, {"json"}, {"o", "output", "voxel", "band", "min-weight"});
    args.expectPositional(1, "one .conf file");
    const std::string& conf = args.positional()[0];
    const std::string out = meshOutputPath(args);
    ReconstructOptions options;
    options.voxel = float(args.doubleOption("voxel", 0.0, 0.0, 1e30, true));
    options.band = float(args.doubleOption("band", options.band, 0.5, 64.0));
    options.min_weight = float(args.doubleOption("min-weight", options.min_weight, 0.0, 1e30));

    ScanSet scans = readScanConf(conf);
    ReconstructReport report;
    Mesh mesh = withContext(conf, [&] { return reconstructFromScans(scans, options, &report); });
    if (mesh.triangleCount() == 0)
        throw Error(conf +
                    ": the reconstruction has no triangles (no part of the scans reached --min-weight " +
                    formatNumber(options.min_weight) + ")");
    writeMesh(out, mesh);
    if (args.flag("json"))
    {
        JsonWriter j;
        j.beginObject().field("conf", conf).field("output", out).field("scans", scans.images.size());
        j.field("voxel", double(report.voxel))
            .field("points", report.points)
            .field("skipped_points", report.skipped_points);
        j.field("corners", report.corners).field("cubes", report.cubes).field("vertices", mesh.vertexCount());
        j.field("triangles", report.triangles).field("seconds", report.seconds).endObject();
        std::printf("%s\n", j.str().c_str());
        return 0;
    }
    std::printf("%s: %zu triangles, %zu vertices from %zu scans (%zu points) at voxel %g in %.2f s\n",
                out.c_str(), report.triangles, mesh.vertexCount(), scans.images.size(), report.points,
                double(report.voxel), report.seconds);
    return 0;
}

} // namespace wavelod::cli
