#include "../decimate.h"
#include "../distance.h"
#include "../error.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../regular_mesh.h"
#include "args.h"
#include "commands.h"

#include <cstdio>

namespace wavelod::cli
{

int runRemesh(const std::vector<std::string>& argv)
{
    Args args(argv, {"json", "measure"},
              {"o", "output", "levels", "base-triangles", "base-ratio", "feature-angle", "prediction"});
    args.expectPositional(1, "one input mesh");
    const std::string& in = args.positional()[0];
    const std::string out = meshOutputPath(args);

    DecimateOptions decimate_options;
    readBaseTarget(args, UINT32_MAX, decimate_options);
    decimate_options.feature_angle =
        args.doubleOption("feature-angle", decimate_options.feature_angle, 0.0, 180.0);
    RegularMeshOptions options;
    options.levels = int(args.sizeOption("levels", 0, 0, 12));
    const std::string prediction = args.option("prediction", "butterfly");
    if (prediction == "midpoint")
        options.prediction = Prediction::Midpoint;
    else if (prediction != "butterfly")
        throw UsageError("--prediction must be midpoint or butterfly, not '" + prediction + "'");

    ImportReport import;
    const Mesh mesh = readMesh(in, &import);
    requireTriangles(in, mesh);
    DecimateReport decimate_report;
    BaseMesh base;
    {
        Progress progress("base mesh");
        decimate_options.progress = [&](double f)
        {
            progress(f);
        };
        base = withContext(in, [&] { return decimate(mesh, decimate_options, &decimate_report); });
    }
    RegularMeshReport report;
    const RegularMesh regular =
        withContext(in, [&] { return buildRegularMesh(mesh, base, options, &report); });
    writeMesh(out, regular.mesh(report.levels));
    noteLevelsCut(report.levels, options.levels, options.max_triangles);
    noteLevelsAwayFromInput(report);

    // Per level: triangles, scalar coefficients and, with --measure, the distance to the input of
    // the level as drawn (interpolating: coarse vertices on the surface) and of the lifted
    // variant's truncation at that level.
    const std::vector<std::vector<glm::vec3>> lifted =
        args.flag("measure") ? liftedLevels(regular) : std::vector<std::vector<glm::vec3>>();
    JsonWriter j;
    j.beginObject().field("input", in).field("output", out).field("input_triangles", mesh.triangleCount());
    j.field("base_triangles", base.mesh.triangleCount()).field("base_seconds", decimate_report.seconds);
    j.field("levels", report.levels)
        .field("scalar_fraction", report.scalarFraction())
        .field("seconds", report.seconds);
    j.field("prediction", prediction).field("coefficient_energy", report.coefficient_energy);
    levelCheckJson(j, report);
    j.key("per_level").beginArray();
    if (!args.flag("json"))
    {
        printWarnings(import.warnings);
        std::printf("%s: %zu input triangles -> base %zu (%.2f s) -> %zu levels, %zu triangles (%.2f s)\n",
                    out.c_str(), mesh.triangleCount(), base.mesh.triangleCount(), decimate_report.seconds,
                    report.levels, report.triangles, report.seconds);
        std::printf("  %-6s %10s %10s %14s %12s %14s\n", "level", "triangles", "scalar %", "rms/diagonal",
                    "psnr dB", args.flag("measure") ? "lifted rms" : "");
    }
    for (size_t level = 0; level <= report.levels; ++level)
    {
        const Mesh m = regular.mesh(level);
        const double scalar = level == 0
                                  ? 100.0
                                  : 100.0 * double(regular.levels[level - 1].scalar_count) /
                                        double(std::max<size_t>(1, regular.levels[level - 1].edges.size()));
        DistanceReport d, l;
        if (args.flag("measure"))
        {
            d = compareMeshes(mesh, m, DistanceOptions{200000});
            Mesh lifted_mesh = m;
            lifted_mesh.positions = lifted[level];
            l = compareMeshes(mesh, lifted_mesh, DistanceOptions{200000});
        }
        j.beginObject()
            .field("level", level)
            .field("triangles", m.triangleCount())
            .field("scalar_percent", scalar);
        if (args.flag("measure"))
            j.field("rms_relative", d.relative(d.rms))
                .field("hausdorff_relative", d.relative(d.hausdorff))
                .field("psnr", d.psnr())
                .field("lifted_rms_relative", l.relative(l.rms));
        j.endObject();
        if (!args.flag("json"))
        {
            if (args.flag("measure"))
                std::printf("  %-6zu %10zu %10.1f %14.3g %12.1f %14.3g\n", level, m.triangleCount(), scalar,
                            d.relative(d.rms), d.psnr(), l.relative(l.rms));
            else
                std::printf("  %-6zu %10zu %10.1f\n", level, m.triangleCount(), scalar);
        }
    }
    j.endArray().endObject();
    if (args.flag("json"))
        std::printf("%s\n", j.str().c_str());
    return 0;
}

} // namespace wavelod::cli
