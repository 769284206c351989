#include "../distance.h"
#include "../error.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "args.h"
#include "commands.h"

#include <chrono>
#include <cstdio>

namespace wavelod::cli
{

namespace
{

void sideJson(JsonWriter& j, const char* name, const SideDistance& s, const DistanceReport& r)
{
    j.key(name).beginObject();
    j.field("samples", s.samples).field("max", s.max).field("mean", s.mean).field("rms", s.rms);
    j.field("max_relative", r.relative(s.max)).field("rms_relative", r.relative(s.rms));
    j.key("max_at").triple(s.max_at);
    j.endObject();
}

} // namespace

int runCompare(const std::vector<std::string>& argv)
{
    Args args(argv, {"json", "no-vertices"}, {"samples", "seed", "threads"});
    args.expectPositional(2, "a reference and a candidate mesh");
    DistanceOptions options;
    options.samples = args.sizeOption("samples", options.samples, 1, size_t(1) << 32);
    options.seed = args.sizeOption("seed", options.seed, 0, SIZE_MAX);
    options.threads = unsigned(args.sizeOption("threads", 0, 0, 256));
    options.sample_vertices = !args.flag("no-vertices");

    const std::string& reference_path = args.positional()[0];
    const std::string& candidate_path = args.positional()[1];
    ImportReport reference_import, candidate_import;
    Mesh reference = readMesh(reference_path, &reference_import);
    Mesh candidate = readMesh(candidate_path, &candidate_import);

    auto start = std::chrono::steady_clock::now();
    DistanceReport r = withContext(reference_path + " vs " + candidate_path,
                                   [&] { return compareMeshes(reference, candidate, options); });
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

    if (args.flag("json"))
    {
        JsonWriter j;
        j.beginObject().field("reference", reference_path).field("candidate", candidate_path);
        j.field("diagonal", r.diagonal);
        j.field("hausdorff", r.hausdorff).field("mean", r.mean).field("rms", r.rms);
        j.field("hausdorff_relative", r.relative(r.hausdorff)).field("mean_relative", r.relative(r.mean));
        j.field("rms_relative", r.relative(r.rms)).field("psnr", r.psnr());
        sideJson(j, "forward", r.forward, r);
        sideJson(j, "backward", r.backward, r);
        j.field("seed", options.seed).field("seconds", seconds);
        j.endObject();
        std::printf("%s\n", j.str().c_str());
        return 0;
    }
    printWarnings(reference_import.warnings);
    printWarnings(candidate_import.warnings);
    std::printf("reference  %s (%zu triangles, diagonal %g)\n", reference_path.c_str(),
                reference.triangleCount(), r.diagonal);
    std::printf("candidate  %s (%zu triangles)\n", candidate_path.c_str(), candidate.triangleCount());
    std::printf("             %-13s %-13s %-13s\n", "hausdorff", "mean", "rms");
    std::printf("  ref->cand  %-13.6g %-13.6g %-13.6g\n", r.forward.max, r.forward.mean, r.forward.rms);
    std::printf("  cand->ref  %-13.6g %-13.6g %-13.6g\n", r.backward.max, r.backward.mean, r.backward.rms);
    std::printf("  both       %-13.6g %-13.6g %-13.6g\n", r.hausdorff, r.mean, r.rms);
    std::printf("  / diagonal %-13.6g %-13.6g %-13.6g\n", r.relative(r.hausdorff), r.relative(r.mean),
                r.relative(r.rms));
    std::printf("psnr       %.2f dB (%zu + %zu samples, seed %llu, %.2f s)\n", r.psnr(), r.forward.samples,
                r.backward.samples, (unsigned long long)options.seed, seconds);
    return 0;
}

} // namespace wavelod::cli
