#include "../decimate.h"
#include "../error.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "args.h"
#include "commands.h"

#include <cstdio>

namespace wavelod::cli
{

int runBase(const std::vector<std::string>& argv)
{
    Args args(
        argv, {"json"},
        {"o", "output", "triangles", "ratio", "max-error", "feature-angle", "normal-angle", "min-quality"});
    args.expectPositional(1, "one input mesh");
    const std::string& in = args.positional()[0];
    const std::string out = meshOutputPath(args);

    DecimateOptions options;
    options.target_triangles = args.sizeOption("triangles", 0, 1, UINT32_MAX);
    options.target_ratio = args.doubleOption("ratio", 0.0, 0.0, 1.0, true);
    options.max_error = args.doubleOption("max-error", 0.0, 0.0, 1.0, true);
    options.feature_angle = args.doubleOption("feature-angle", options.feature_angle, 0.0, 180.0);
    options.max_normal_angle = args.doubleOption("normal-angle", options.max_normal_angle, 0.0, 180.0);
    options.min_triangle_quality = args.doubleOption("min-quality", options.min_triangle_quality, 0.0, 1.0);
    if (!args.has("triangles") && !args.has("ratio") && !args.has("max-error"))
        options.target_ratio = 0.01; // the default: 1% of the input's triangles

    ImportReport import;
    Mesh mesh = readMesh(in, &import);
    requireTriangles(in, mesh);
    DecimateReport report;
    BaseMesh base;
    {
        Progress progress("base mesh");
        options.progress = [&](double f)
        {
            progress(f);
        };
        base = withContext(in, [&] { return decimate(mesh, options, &report); });
    }
    writeMesh(out, base.mesh);

    if (args.flag("json"))
    {
        JsonWriter j;
        j.beginObject().field("input", in).field("output", out);
        j.field("input_vertices", report.input_vertices).field("input_triangles", report.input_triangles);
        j.field("dropped_degenerate", report.dropped_degenerate)
            .field("dropped_duplicate", report.dropped_duplicate);
        j.field("base_vertices", report.base_vertices).field("base_triangles", report.base_triangles);
        j.field("removed_vertices", report.removed_vertices);
        j.key("refused").beginObject();
        for (size_t r = 0; r < kRefusalCount; ++r)
            j.field(refusalName(Refusal(r)), report.refused[r]);
        j.endObject();
        j.key("vertex_classes").beginObject();
        const char* kClassNames[] = {"simple", "boundary", "interior_edge", "corner", "complex"};
        for (size_t c = 0; c < 5; ++c)
            j.field(kClassNames[c], report.vertex_classes[c]);
        j.endObject();
        j.field("feature_edges", report.feature_edges)
            .field("base_feature_edges", base.feature_edges.size() / 2);
        j.field("error_bound", report.error_bound);
        j.field("error_bound_relative", report.diagonal > 0 ? report.error_bound / report.diagonal : 0.0);
        j.field("cover_total", report.cover_total)
            .field("cover_ranges", report.cover_ranges)
            .field("cover_searches", report.cover_searches)
            .field("stop", stopReasonName(report.stop));
        j.field("plans", report.plans)
            .field("regional_rounds", report.regional_rounds)
            .field("regional_removed", report.regional_removed);
        j.field("seconds", report.seconds)
            .field("setup_seconds", report.setup_seconds)
            .field("removal_seconds", report.removal_seconds)
            .field("cover_seconds", report.cover_seconds);
        j.endObject();
        std::printf("%s\n", j.str().c_str());
        return 0;
    }
    printWarnings(import.warnings);
    std::printf("%s: %zu -> %zu triangles, %zu -> %zu vertices in %.2f s (stopped: %s)\n", out.c_str(),
                report.input_triangles, report.base_triangles, report.input_vertices, report.base_vertices,
                report.seconds, stopReasonName(report.stop));
    std::printf("  error bound   %g (%.3g of the diagonal)\n", report.error_bound,
                report.diagonal > 0 ? report.error_bound / report.diagonal : 0.0);
    std::printf("  features      %zu input crease edges, %zu base crease edges\n", report.feature_edges,
                base.feature_edges.size() / 2);
    std::printf("  cover sets    %zu entries (%.2f per input triangle) in %zu ranges\n", report.cover_total,
                double(report.cover_total) / double(std::max<size_t>(1, report.input_triangles)),
                report.cover_ranges);
    std::printf("  refused       ");
    for (size_t r = 0; r < kRefusalCount; ++r)
        std::printf("%s%s %zu", r ? ", " : "", refusalName(Refusal(r)), report.refused[r]);
    std::printf("\n");
    if (report.dropped_degenerate || report.dropped_duplicate)
        std::printf("  cleaned       %zu degenerate and %zu duplicate triangles dropped\n",
                    report.dropped_degenerate, report.dropped_duplicate);
    return 0;
}

} // namespace wavelod::cli
