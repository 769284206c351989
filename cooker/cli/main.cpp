// wavelod: the cooker's command-line tool. `wavelod help` lists the commands.
#include "../cook.h"
#include "../error.h"
#include "../heap.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../regular_mesh.h"
#include "args.h"
#include "commands.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <new>
#include <string>
#include <unistd.h>

namespace wavelod::cli
{

const Command kCommands[] = {
    {"info", "print a mesh's size, topology and bounds",
     "usage: wavelod info FILE [--json]\n"
     "\n"
     "Reads a mesh (.gltf, .glb, .obj, .ply, .off), welds it by position and reports vertices,\n"
     "triangles, bounds, connected components, boundary loops, non-manifold edges and vertices,\n"
     "Euler characteristic and genus, and degenerate triangles. For a .conf of range images it\n"
     "lists each scan's size, valid samples and scanner position. For a .wlod asset it lists per\n"
     "level the triangles, vertices, section and prefix bytes, scalar coefficients and error bound.\n"
     "\n"
     "  --json   one JSON object on stdout instead of the text report\n",
     runInfo},
    {"convert", "convert a mesh between glTF, GLB, OBJ, PLY and OFF",
     "usage: wavelod convert IN OUT [--json]\n"
     "\n"
     "Reads IN, welds it by position and writes OUT in the format its extension names\n"
     "(.gltf with an embedded buffer, .glb, .obj, binary .ply, .off). Positions only.\n"
     "OUT appears complete or not at all.\n",
     runConvert},
    {"compare", "measure the distance between two surfaces (Metro-style)",
     "usage: wavelod compare REFERENCE CANDIDATE [--samples N] [--seed S] [--threads T]\n"
     "                       [--no-vertices] [--json]\n"
     "\n"
     "Two-sided surface distance: N area-weighted samples on each surface (default 1000000), the\n"
     "exact closest point on the other through a BVH. Prints Hausdorff, mean and RMS distance,\n"
     "also relative to the reference's bounding-box diagonal, and PSNR = 20 log10(diagonal/RMS).\n"
     "Every vertex is measured too (for the maximum only) unless --no-vertices. The figures depend\n"
     "only on the meshes, N and the seed (default 1), not on the thread count (default: all cores).\n",
     runCompare},
    {"base", "decimate a mesh to its base mesh, keeping topology and creases",
     "usage: wavelod base IN -o OUT [--triangles N | --ratio R | --max-error E]\n"
     "                   [--feature-angle DEG] [--normal-angle DEG] [--min-quality Q] [--json]\n"
     "\n"
     "Topology-preserving vertex decimation (Schroeder et al. 1992). Stops at N triangles, at the\n"
     "ratio R of the input's triangles, or when every further removal would exceed the error bound\n"
     "E (relative to the bounding-box diagonal), whichever comes first; by default at 1%.\n"
     "Edges sharper than the feature angle (default 30) survive as base edges. A removal is refused\n"
     "when a new triangle would turn more than --normal-angle (default 80) from the old triangle\n"
     "nearest its centroid, or have a quality below --min-quality (default 0.01).\n"
     "--json reports counts, refusals by reason, the error bound, cover-set size and the stop reason.\n",
     runBase},
    {"scan", "make range images of a mesh with a virtual range scanner",
     "usage: wavelod scan MESH -o DIR [--views LIST | --ring N] [--resolution WxH] [--noise SIGMA]\n"
     "                    [--dropout P] [--seed S] [--distance R] [--json]\n"
     "\n"
     "Ray casts MESH from each view into Stanford range-grid PLYs, DIR/NAME_VIEW.ply, listed with\n"
     "their poses in DIR/NAME.conf (bmesh FILE tx ty tz qi qj qk qr: world = R(q) local + t).\n"
     "Views: the paper's front,left90,right45 by default; a comma list of front, back, top,\n"
     "bottom, leftDEG, rightDEG, upDEG, downDEG; --ring N views around +y, alternately 25\n"
     "degrees above and below the horizontal; or both (--ring 8 --views top,bottom). The scanner stands R "
     "bounding-sphere radii from the\n"
     "centre (default 2.5) with the sphere filling the image (default 512x512). --noise adds\n"
     "Gaussian noise of deviation SIGMA (mesh units) along each ray; --dropout drops samples with\n"
     "probability P. Deterministic for a seed.\n",
     runScan},
    {"mesh-from-scans", "reconstruct the initial mesh from range images (marching cubes)",
     "usage: wavelod mesh-from-scans SCANS.conf -o OUT [--voxel SIZE] [--band VOXELS] [--min-weight W] "
     "[--json]\n"
     "\n"
     "The paper's section 2.1: a tangent plane per lattice point (the mean normal of its four\n"
     "lattice triangles), a weighted signed distance at the corners of a sparse band of voxels\n"
     "(VRIP-style weights: view angle, distance to the image border, confidence), and marching\n"
     "cubes over its zero set. SIZE is in the scans' units (default: twice the median point\n"
     "spacing); the band reaches VOXELS voxels along each normal (default 2); space no scan saw\n"
     "stays empty.\n",
     runMeshFromScans},
    {"remesh", "build the regular mesh and its wavelet coefficients, in floating point",
     "usage: wavelod remesh IN -o OUT [--levels L] [--base-triangles N | --base-ratio R]\n"
     "                      [--feature-angle DEG] [--prediction butterfly|midpoint] [--measure] [--json]\n"
     "\n"
     "Decimates IN to its base mesh (1% by default, at most 2,000 triangles unless --base-ratio\n"
     "is given), splits it 1->4 L times (default, or 0: until\n"
     "the triangle count reaches the input's; fewer where the finest level would pass 2^24\n"
     "triangles, or where a level would lie farther from the input than the one before it, with a\n"
     "note), moving each new vertex along its edge's mean normal onto\n"
     "the input through the cover sets, and writes the finest regular mesh. Prints per level the\n"
     "triangles and the share of scalar coefficients; --measure adds the distance to the input.\n"
     "New vertices are predicted by the butterfly stencil (default) or the edge midpoint.\n",
     runRemesh},
    {"cook", "cook a mesh into a .wlod asset (base mesh and quantized coefficients)",
     "usage: wavelod cook IN -o OUT.wlod [--base-triangles N | --base-ratio R] [--levels L]\n"
     "                    [--precision P] [--feature-angle DEG] [--prediction butterfly|midpoint|smallest]\n"
     "                    [--chunks N] [--chunk-growth G] [--base-refinement R]\n"
     "                    [--coarse-step-growth S] [--fidelity E] [--json]\n"
     "\n"
     "Decimates IN to its base mesh (1% of its triangles by default, at most 2,000 unless\n"
     "--base-ratio is given; where the finest level then lies farther than E from the input, RMS\n"
     "either way over the diagonal, default 2P, the default base doubles, up to 5 times, then the\n"
     "closest takes a level more, with a note), builds the regular mesh of L\n"
     "levels (default, or 0: until the triangle count reaches the input's; fewer where the finest\n"
     "level would pass 2^24 triangles or a level would lie farther from the input than the one\n"
     "before it, with a note; level 1, and with --levels every level, is kept with a warning)\n"
     "with coefficients quantized\n"
     "in a closed loop with the runtime's reconstruction, and writes the asset: base mesh first,\n"
     "then levels coarse to fine, so every level prefix is a valid coarser asset. P is the\n"
     "quantization step relative to the bounding-box diagonal (default 2^-12 = 0.000244).\n"
     "New vertices are predicted by the butterfly stencil (default) or the edge midpoint;\n"
     "'smallest' cooks the levels with both and keeps the smaller of those that follow the input\n"
     "(--fidelity), else the closer (the cook after the base mesh twice).\n"
     "A level comes in up to N chunks (default 8, one per 192 bytes of it; 1: none), each a\n"
     "prefix point that a streaming runtime draws with the rest of the level predicted; the\n"
     "edges whose ends moved most come first, and each chunk takes G times the bytes of the one\n"
     "before (default 1.25: small chunks first, where the quality climbs fastest; 1: equal\n"
     "bytes). The base's positions come on a grid 2^R times\n"
     "coarser first, then their R low bits (default: the largest R whose coarse cell is at most\n"
     "half the base's distance to the input; 0: one chunk), so that a stream draws the base early.\n"
     "Levels above the two finest planned are quantized S times more coarsely per level up, at most\n"
     "twice (default 1.414: the bunny's levels 1 and 2 at 2 and 1.375 times P; 1: one step), as\n"
     "the finer levels make up for their rounding and their bytes come first in every prefix;\n"
     "kept only where the asset is then no larger (within 1%) and no farther from the input\n"
     "(within 2%, and not past E where one step is within it).\n"
     "The same input and options always give the same bytes. Prints bytes per section, bits per\n"
     "input vertex, the share of scalar coefficients, the error bound and the time per stage.\n"
     "IN may be a .conf of range images: the initial mesh is then reconstructed first, as by\n"
     "mesh-from-scans with its defaults.\n",
     runCook},
    {"extract", "write a level of detail of a .wlod asset as a mesh, as the runtime rebuilds it",
     "usage: wavelod extract ASSET -o OUT [--level J|max | --ratio R | --triangles N |\n"
     "                       --camera \"eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG size=WxH\" [--tolerance "
     "PX]]\n"
     "                       [--exact-bounds] [--smooth] [--bytes N] [--json]\n"
     "\n"
     "Loads ASSET through the runtime and writes, in the format OUT's extension names (.obj, .ply,\n"
     "  .glb, .gltf, .off):\n"
     "  --level J      the uniform mesh of level J (0 = base, max = finest; the default)\n"
     "  --ratio R      the mesh of at most R times the finest level's triangles, vertices chosen\n"
     "                 by the size of their error (closed and crack-free for any R; never fewer\n"
     "                 than the base mesh's triangles)\n"
     "  --triangles N  the same with a triangle count\n"
     "  --camera ...   the view-dependent mesh for that camera: every vertex whose error projects\n"
     "                 above the tolerance (default 1 pixel) is in, the rest of the view and what\n"
     "                 lies outside it stay coarse. target defaults to the model's centre, up to\n"
     "                 +y, fov to 60 degrees, size to 1280x720.\n"
     "  --exact-bounds with --ratio, --triangles or --camera: measure the error bounds instead of\n"
     "                 summing them (the runtime's kLoadExactBounds). --camera then takes 1.6-2.9\n"
     "                 times fewer triangles for the same tolerance, still within it; the budgets\n"
     "                 choose their vertices by the measured bounds. Slower to load.\n"
     "  --smooth       one more level than the data reaches, at its predictions (the runtime's\n"
     "                 kLoadSmoothLevel): the subdivision's smoothing of the finest level, with\n"
     "                 four times its triangles (with --bytes, of the partial level); --level max\n"
     "                 is then that level\n"
     "  --bytes N      from the asset's first N bytes only, as a stream draws them (the runtime's\n"
     "                 kLoadPartialLevels): the level after the last complete one is there, its\n"
     "                 chunks that have arrived in place and its other vertices at their predictions;\n"
     "                 max is that level. With `wavelod compare`, any prefix point's distance.\n",
     runExtract},
};
const size_t kCommandCount = sizeof(kCommands) / sizeof(kCommands[0]);

void printWarnings(const std::vector<std::string>& warnings)
{
    for (const std::string& w : warnings)
        std::fprintf(stderr, "warning: %s\n", w.c_str());
}

void requireTriangles(const std::string& path, const Mesh& mesh)
{
    if (mesh.triangleCount() == 0)
        throw Error(path + ": the file holds no triangles");
}

std::string formatNumber(double x)
{
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%g", x);
    return buffer;
}

void noteLevelsCut(size_t made, int asked, size_t max_triangles)
{
    if (asked > 0 && made < size_t(asked))
        std::fprintf(stderr, "note: %zu levels made of the %d asked for: the next would pass %zu triangles\n",
                     made, asked, max_triangles);
}

void readBaseTarget(const Args& args, size_t max_triangles, DecimateOptions& options)
{
    options.target_triangles = args.sizeOption("base-triangles", 0, 1, max_triangles);
    options.target_ratio =
        args.doubleOption("base-ratio", args.has("base-triangles") ? 0.0 : 0.01, 0.0, 1.0, true);
    options.max_ratio_triangles = args.has("base-ratio") ? 0 : kMaxDefaultBaseTriangles;
}

void noteLevelsAwayFromInput(const RegularMeshReport& report)
{
    const char* advice = "a larger base (--base-ratio, --base-triangles) lets the remesh follow the input";
    if (report.dropped_level > 0)
        std::fprintf(
            stderr,
            "note: level %zu left out: it was farther from the input than level %zu (sampled RMS %.3g "
            "against %.3g of the diagonal); %s\n",
            report.dropped_level, report.dropped_level - 1, report.dropped_rms, report.level_rms.back(),
            advice);
    for (size_t level = 1; level < report.level_rms.size(); ++level)
        if (levelMovesAway(report.level_rms[level], report.level_rms[level - 1]))
            std::fprintf(
                stderr,
                "warning: level %zu is farther from the input than level %zu (sampled RMS %.3g against "
                "%.3g of the diagonal); %s\n",
                level, level - 1, report.level_rms[level], report.level_rms[level - 1], advice);
}

void noteBaseGrowth(const CookReport& report)
{
    const std::vector<CookReport::BaseTry>& tries = report.base_tries;
    const size_t repeated =
        size_t(std::count_if(tries.begin(), tries.end(), [](const CookReport::BaseTry& t) { return t.repeated; }));
    const std::string cooks = std::to_string(tries.size() - repeated) + " cooks" +
                              (repeated == 0 ? std::string()
                                             : ", " + std::to_string(repeated) + " larger target" +
                                                   (repeated > 1 ? "s" : "") + " stopping at the same base");
    if (tries.size() > 1 && report.base_triangles != tries.front().base_triangles)
        std::fprintf(stderr,
                     "note: the base grew from %zu to %zu triangles, %zu levels (%s): at %zu the finest level "
                     "was %.3g of the diagonal from the input (RMS), over the fidelity target %.3g\n",
                     tries.front().base_triangles, report.base_triangles, report.levels, cooks.c_str(),
                     tries.front().base_triangles, tries.front().rms(), report.fidelity_target);
    else if (tries.size() > 1 && report.levels != tries.front().levels)
        std::fprintf(stderr,
                     "note: the base stayed at %zu triangles with %zu levels instead of %zu (%s): no larger base "
                     "followed the input as closely\n",
                     report.base_triangles, report.levels, tries.front().levels, cooks.c_str());
    if (report.finest_rms > report.fidelity_target)
        std::fprintf(stderr, "warning: the finest level is %.3g of the diagonal from the input (RMS), over the "
                             "fidelity target %.3g%s\n",
                     report.finest_rms, report.fidelity_target,
                     report.base_triangles < report.input_triangles
                         ? "; a larger base (--base-ratio, --base-triangles) may follow it better"
                         : "");
}

void levelCheckJson(JsonWriter& j, const RegularMeshReport& report)
{
    j.key("level_check").beginObject().key("level_rms").beginArray();
    for (double rms : report.level_rms)
        j.value(rms);
    j.endArray().field("dropped_level", report.dropped_level).endObject();
}

Progress::Progress(const char* stage) : stage_(stage), terminal_(isatty(2) != 0) {}

Progress::~Progress()
{
    if (terminal_ && shown_ >= 0)
        std::fprintf(stderr, "\r%*s\r", 40, "");
}

void Progress::operator()(double fraction)
{
    int percent = int(fraction * 100.0);
    if (!terminal_ || percent == shown_)
        return;
    shown_ = percent;
    std::fprintf(stderr, "\r%s: %3d%%", stage_, percent);
    std::fflush(stderr);
}

std::string meshOutputPath(const Args& args)
{
    const std::string out = args.option("o", args.option("output"));
    if (out.empty())
        throw UsageError("missing -o OUT");
    if (formatFromExtension(out) == MeshFormat::Unknown)
        throw UsageError("cannot tell the output format of '" + out +
                         "' (use .gltf, .glb, .obj, .ply or .off)");
    return out;
}

namespace
{

void printUsage(FILE* out)
{
    std::fprintf(
        out, "usage: wavelod COMMAND [ARGS]\n\nwavelod cooks meshes into wavelet level-of-detail assets.\n\n"
             "commands:\n");
    for (size_t i = 0; i < kCommandCount; ++i)
        std::fprintf(out, "  %-9s %s\n", kCommands[i].name, kCommands[i].summary);
    std::fprintf(out, "\n'wavelod help COMMAND' or 'wavelod COMMAND --help' describes one command.\n"
                      "Options take their value as '--name VALUE' or '--name=VALUE'; '-o' is also '--output'.\n"
                      "'wavelod --version' prints the version.\n");
}

const Command* findCommand(const char* name)
{
    for (size_t i = 0; i < kCommandCount; ++i)
        if (std::strcmp(kCommands[i].name, name) == 0)
            return &kCommands[i];
    return nullptr;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2)
    {
        printUsage(stderr);
        return 2;
    }
    const char* name = argv[1];
    if (!std::strcmp(name, "--help") || !std::strcmp(name, "-h"))
    {
        printUsage(stdout);
        return 0;
    }
    if (!std::strcmp(name, "--version"))
    {
        std::printf("wavelod %s\n", WAVELOD_VERSION);
        return 0;
    }
    if (!std::strcmp(name, "help"))
    {
        const Command* command = argc > 2 ? findCommand(argv[2]) : nullptr;
        if (argc > 2 && !command)
        {
            std::fprintf(stderr, "wavelod: unknown command '%s'\n", argv[2]);
            return 2;
        }
        if (command)
            std::fputs(command->usage, stdout);
        else
            printUsage(stdout);
        return 0;
    }

    const Command* command = findCommand(name);
    if (!command)
    {
        std::fprintf(stderr, "wavelod: unknown command '%s'\n\n", name);
        printUsage(stderr);
        return 2;
    }
    std::vector<std::string> args(argv + 2, argv + argc);
    for (const std::string& a : args)
        if (a == "--help" || a == "-h")
        {
            std::fputs(command->usage, stdout);
            return 0;
        }

    try
    {
        return command->run(args);
    }
    catch (const UsageError& e)
    {
        std::fprintf(stderr, "wavelod %s: %s\n\n%s", name, e.what(), command->usage);
        return 2;
    }
    catch (const Error& e)
    {
        std::fprintf(stderr, "wavelod %s: %s\n", name, e.what());
        return 1;
    }
    catch (const std::bad_alloc&)
    {
        std::fprintf(stderr, "wavelod %s: out of memory\n", name);
        return 1;
    }
}

} // namespace wavelod::cli

int main(int argc, char** argv)
{
    wavelod::keepFreedMemoryForReuse();
    return wavelod::cli::main(argc, argv);
}
