// wavelod cook / extract, and `info` on an asset: the asset is read back through the runtime, the
// same code an engine links.
#include "../cook.h"
#include "../error.h"
#include "../io/file.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../range_image.h"
#include "../reconstruct.h"
#include "args.h"
#include "commands.h"

#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include <cstdio>
#include <memory>

namespace wavelod::cli
{

namespace
{

struct AssetDeleter
{
    void operator()(Asset* a) const { destroyAsset(a); }
};
using AssetPointer = std::unique_ptr<Asset, AssetDeleter>;

// With `prefix` > 0, only the file's first `prefix` bytes (all of them if it is shorter), loaded as a
// stream would have them: kLoadPrefix and kLoadPartialLevels.
AssetPointer loadAssetFile(const std::string& path, uint32_t flags = 0, std::string* file_bytes = nullptr,
                           size_t prefix = 0)
{
    std::string read;
    std::string& bytes = file_bytes ? *file_bytes : read;
    bytes = readFile(path);
    Asset* asset = nullptr;
    ErrorInfo error;
    if (prefix > 0)
        flags |= kLoadPrefix | kLoadPartialLevels;
    const size_t size = prefix > 0 ? std::min(prefix, bytes.size()) : bytes.size();
    if (loadAsset(bytes.data(), size, flags, &asset, &error) != Status::ok)
        throw wavelod::Error(path + ": " + error.message);
    return AssetPointer(asset);
}

// The summary of `cook` and `info`: sizes per section, rate, coefficients and error bound.
void describeAsset(JsonWriter& j, const Asset* asset, const std::string& bytes, bool print)
{
    const AssetInfo info = getAssetInfo(asset);
    const double diagonal = std::sqrt(
        double(info.bounds_max[0] - info.bounds_min[0]) * (info.bounds_max[0] - info.bounds_min[0]) +
        double(info.bounds_max[1] - info.bounds_min[1]) * (info.bounds_max[1] - info.bounds_min[1]) +
        double(info.bounds_max[2] - info.bounds_min[2]) * (info.bounds_max[2] - info.bounds_min[2]));
    size_t scalars = 0, coefficients = 0, unused = 0;
    float error_bound = 0.0f;
    j.field("input_vertices", info.input_vertex_count).field("input_triangles", info.input_triangle_count);
    j.field("base_vertices", info.base_vertex_count).field("base_triangles", info.base_triangle_count);
    j.field("levels", info.level_count).field("bytes", info.file_size);
    j.field("bits_per_input_vertex",
            info.input_vertex_count ? 8.0 * double(info.file_size) / info.input_vertex_count : 0.0);
    j.field("coefficient_step", info.coefficient_step).field("diagonal", diagonal);
    j.key("per_level").beginArray();
    if (print)
        std::printf(
            "  level  triangles    vertices  section bytes  prefix bytes  chunks  scalar  error bound\n");
    for (uint32_t level = 0; level <= info.levels_loaded; ++level)
    {
        LevelInfo l{};
        getLevelInfo(asset, level, &l);
        scalars += l.scalar_count;
        coefficients += l.new_vertices;
        error_bound = std::max(error_bound, l.max_error_bound);
        unused += l.unused_count;
        j.beginObject()
            .field("level", level)
            .field("triangles", l.triangle_count)
            .field("vertices", l.vertex_count);
        j.field("section_bytes", l.section_bytes).field("prefix_bytes", l.prefix_bytes);
        if (level > 0)
            j.field("scalar_coefficients", l.scalar_count)
                .field("max_error_bound", l.max_error_bound)
                .field("coefficient_step", l.coefficient_step)
                .field("never_selected", l.unused_count);
        // The prefix points inside the level (kLoadPartialLevels draws each; the base's first is
        // its coarse positions, format.md "Base refinement").
        uint64_t ends[format::kMaxChunks];
        const uint32_t chunks =
            levelChunkPrefixBytes(bytes.data(), bytes.size(), level, ends, format::kMaxChunks);
        j.field("chunks", chunks).key("chunk_prefix_bytes").beginArray();
        for (uint32_t k = 0; k < chunks; ++k)
            j.value(ends[k]);
        j.endArray();
        j.endObject();
        if (print)
        {
            if (level == 0)
                std::printf("  %5u %10u %11u %14llu %13llu %7u\n", level, l.triangle_count, l.vertex_count,
                            (unsigned long long)l.section_bytes, (unsigned long long)l.prefix_bytes, chunks);
            else
                std::printf("  %5u %10u %11u %14llu %13llu %7u %6.1f%%  %.3g\n", level, l.triangle_count,
                            l.vertex_count, (unsigned long long)l.section_bytes,
                            (unsigned long long)l.prefix_bytes, l.chunk_count,
                            100.0 * l.scalar_count / std::max<uint32_t>(1, l.new_vertices),
                            l.max_error_bound);
        }
    }
    j.endArray();
    const double scalar_fraction = coefficients ? double(scalars) / double(coefficients) : 1.0;
    j.field("scalar_fraction", scalar_fraction).field("max_error_bound", error_bound);
    j.field("max_error_bound_relative", diagonal > 0.0 ? error_bound / diagonal : 0.0);
    j.field("never_selected", unused);
    if (print && unused > 0)
        std::printf("  %zu vertices lie on or need an edge that three or more base triangles share: the "
                    "runtime never selects them\n",
                    unused);
    if (print)
        std::printf("  %u input triangles -> %u base triangles, %u levels, %llu bytes (%.2f bits per input "
                    "vertex), %.1f%% scalar coefficients, error bound %.3g (%.3g%% of the diagonal)\n",
                    info.input_triangle_count, info.base_triangle_count, info.level_count,
                    (unsigned long long)info.file_size,
                    info.input_vertex_count ? 8.0 * double(info.file_size) / info.input_vertex_count : 0.0,
                    100.0 * scalar_fraction, error_bound,
                    diagonal > 0.0 ? 100.0 * error_bound / diagonal : 0.0);
}

std::string assetOutputPath(const Args& args)
{
    const std::string out = args.option("o", args.option("output"));
    if (out.empty())
        throw UsageError("missing -o OUT.wlod");
    if (fileExtension(out) != ".wlod")
        throw UsageError("the asset's name must end in .wlod, not '" + out + "'");
    return out;
}

} // namespace

int assetInfo(const std::string& path, bool json)
{
    std::string bytes;
    const AssetPointer asset = loadAssetFile(path, 0, &bytes);
    JsonWriter j;
    j.beginObject().field("file", path).field("format", "wlod");
    if (!json)
        std::printf("%s: wavelod asset\n", path.c_str());
    describeAsset(j, asset.get(), bytes, !json);
    j.endObject();
    if (json)
        std::printf("%s\n", j.str().c_str());
    return 0;
}

int runCook(const std::vector<std::string>& argv)
{
    Args args(argv, {"json"},
              {"o", "output", "base-triangles", "base-ratio", "levels", "precision", "feature-angle",
               "prediction", "chunks", "chunk-growth", "base-refinement", "coarse-step-growth", "fidelity"});
    args.expectPositional(1, "one input mesh");
    const std::string& in = args.positional()[0];
    const std::string out = assetOutputPath(args);

    CookOptions options;
    readBaseTarget(args, format::kMaxBaseTriangles, options.decimate);
    if (args.has("base-ratio"))
        options.max_base_growths = 0; // the base asked for, as it comes
    options.decimate.feature_angle =
        args.doubleOption("feature-angle", options.decimate.feature_angle, 0.0, 180.0);
    options.regular.levels = int(args.sizeOption("levels", 0, 0, format::kMaxLevels));
    options.precision = args.doubleOption("precision", options.precision, 1e-7, 0.5);
    options.fidelity = args.doubleOption("fidelity", 2.0 * options.precision, 1e-7, 0.5);
    options.max_chunks = uint32_t(args.sizeOption("chunks", options.max_chunks, 1, format::kMaxChunks));
    options.chunk_growth = args.doubleOption("chunk-growth", options.chunk_growth, 0.25, 4.0);
    options.regular.coarse_step_growth =
        args.doubleOption("coarse-step-growth", options.regular.coarse_step_growth, 1.0, 2.0);
    if (args.has("base-refinement"))
        options.base_refinement_bits =
            int(args.sizeOption("base-refinement", 0, 0, format::kMaxRefinementBits));
    const std::string prediction = args.option("prediction", "butterfly");
    if (prediction == "midpoint")
        options.regular.prediction = Prediction::Midpoint;
    else if (prediction == "smallest")
        options.smallest_prediction = true;
    else if (prediction != "butterfly")
        throw UsageError("--prediction must be butterfly, midpoint or smallest, not '" + prediction + "'");

    // A .conf of range images goes through marching cubes first (the paper's section 2.1, with
    // mesh-from-scans' defaults); any other input is an authored mesh.
    Mesh mesh;
    if (fileExtension(in) == ".conf")
    {
        Progress progress("initial mesh");
        const ScanSet scans = readScanConf(in);
        mesh = withContext(in, [&] { return reconstructFromScans(scans, ReconstructOptions()); });
    }
    else
    {
        ImportReport import;
        mesh = readMesh(in, &import);
        requireTriangles(in, mesh);
        if (!args.flag("json"))
            printWarnings(import.warnings);
    }
    CookReport report;
    std::vector<uint8_t> bytes;
    {
        std::unique_ptr<Progress> progress;
        const char* shown = nullptr;
        options.progress = [&](const char* stage, double fraction)
        {
            if (!shown || std::strcmp(stage, shown) != 0)
            {
                progress = std::make_unique<Progress>(stage);
                shown = stage;
            }
            (*progress)(fraction);
        };
        bytes = withContext(in, [&] { return cookAsset(mesh, options, &report); });
    }
    writeFileAtomic(out, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
    noteLevelsCut(report.levels, options.regular.levels, options.regular.max_triangles);
    noteLevelsAwayFromInput(report.regular);
    noteBaseGrowth(report);

    // The summary comes from the asset as written, read back by the runtime.
    std::string written;
    const AssetPointer asset = loadAssetFile(out, 0, &written);
    JsonWriter j;
    j.beginObject().field("input", in).field("output", out);
    describeAsset(j, asset.get(), written, false);
    const char* used = report.prediction == Prediction::Butterfly ? "butterfly" : "midpoint";
    j.field("prediction", used);
    if (options.smallest_prediction)
        j.field("other_prediction_bytes", report.other_prediction_bytes);
    j.field("base_refinement_bits", report.base_refinement_bits);
    j.field("coarse_steps", report.coarse_steps);
    if (report.one_step_bytes > 0)
        j.field("one_step_bytes", report.one_step_bytes);
    if (report.coarse_step_bytes > 0)
        j.field("coarse_step_bytes", report.coarse_step_bytes);
    levelCheckJson(j, report.regular);
    j.key("fidelity").beginObject().field("target", report.fidelity_target);
    j.field("finest_rms", report.finest_rms).field("regular_side_rms", report.regular_side_rms);
    j.field("input_side_rms", report.input_side_rms).key("base_tries").beginArray();
    for (const CookReport::BaseTry& t : report.base_tries)
        j.beginObject()
            .field("base_ratio", t.base_ratio)
            .field("repeated", t.repeated)
            .field("level_more", t.level_more)
            .field("base_triangles", t.base_triangles)
            .field("levels", t.levels)
            .field("bytes", t.bytes)
            .field("rms", t.rms())
            .endObject();
    j.endArray().endObject();
    j.key("seconds").beginObject().field("base_mesh", report.seconds_base);
    j.field("regular_mesh", report.seconds_regular).field("encode", report.seconds_encode);
    j.field("checks", report.seconds_checks).field("total", report.seconds_total).endObject();
    j.endObject();
    if (args.flag("json"))
        std::printf("%s\n", j.str().c_str());
    else
    {
        std::printf("%s -> %s\n", in.c_str(), out.c_str());
        JsonWriter unused;
        describeAsset(unused, asset.get(), written, true);
        if (options.smallest_prediction)
            std::printf("  prediction: %s, the smaller (%s: %llu bytes)\n", used,
                        report.prediction == Prediction::Butterfly ? "midpoint" : "butterfly",
                        (unsigned long long)report.other_prediction_bytes);
        else
            std::printf("  prediction: %s\n", used);
        std::printf(
            "  time: base mesh %.2f s, regular mesh %.2f s, encode %.2f s, checks %.2f s, total %.2f s\n",
            report.seconds_base, report.seconds_regular, report.seconds_encode, report.seconds_checks,
            report.seconds_total);
    }
    return 0;
}

namespace
{

glm::vec3 parseVector(const std::string& key, const std::string& text)
{
    glm::vec3 v;
    char extra;
    if (std::sscanf(text.c_str(), "%f,%f,%f%c", &v.x, &v.y, &v.z, &extra) != 3 || !std::isfinite(v.x) ||
        !std::isfinite(v.y) || !std::isfinite(v.z))
        throw UsageError("--camera: " + key + " must be X,Y,Z, not '" + text + "'");
    return v;
}

// "eye=X,Y,Z target=X,Y,Z up=X,Y,Z fov=DEG size=WxH" (eye required; target defaults to the
// bounding box's centre, up to +y, fov to 60, size to 1280x720).
Camera parseCamera(const std::string& text, const AssetInfo& info, float tolerance)
{
    const glm::vec3 lo(info.bounds_min[0], info.bounds_min[1], info.bounds_min[2]);
    const glm::vec3 hi(info.bounds_max[0], info.bounds_max[1], info.bounds_max[2]);
    glm::vec3 eye(0.0f), target = (lo + hi) * 0.5f, up(0.0f, 1.0f, 0.0f);
    float fov = 60.0f, width = 1280.0f, height = 720.0f;
    bool has_eye = false;
    size_t at = 0;
    std::set<std::string> seen;
    while (at < text.size())
    {
        const size_t space = text.find(' ', at);
        const std::string token =
            text.substr(at, space == std::string::npos ? std::string::npos : space - at);
        at = space == std::string::npos ? text.size() : space + 1;
        if (token.empty())
            continue;
        const size_t equals = token.find('=');
        if (equals == std::string::npos)
            throw UsageError("--camera: '" + token + "' is not KEY=VALUE");
        const std::string key = token.substr(0, equals), value = token.substr(equals + 1);
        if (!seen.insert(key).second)
            throw UsageError("--camera: '" + key + "' is given twice");
        if (key == "eye")
            eye = parseVector(key, value), has_eye = true;
        else if (key == "target")
            target = parseVector(key, value);
        else if (key == "up")
            up = parseVector(key, value);
        else if (key == "fov")
        {
            char extra;
            if (std::sscanf(value.c_str(), "%f%c", &fov, &extra) != 1 || !(fov > 0.0f && fov < 180.0f))
                throw UsageError("--camera: fov must be degrees in (0, 180), not '" + value + "'");
        }
        else if (key == "size")
        {
            char extra;
            if (std::sscanf(value.c_str(), "%fx%f%c", &width, &height, &extra) != 2 || !(width >= 1.0f) ||
                !(height >= 1.0f) || width > 65536.0f || height > 65536.0f)
                throw UsageError("--camera: size must be WxH, not '" + value + "'");
        }
        else
            throw UsageError("--camera: unknown key '" + key + "' (eye, target, up, fov, size)");
    }
    if (!has_eye)
        throw UsageError("--camera needs eye=X,Y,Z");
    if (glm::length(target - eye) <= 0.0f || glm::length(glm::cross(target - eye, up)) <= 0.0f)
        throw UsageError("--camera: eye, target and up must not be aligned");
    const float diagonal = glm::length(hi - lo);
    const glm::mat4 vp =
        glm::perspective(glm::radians(fov), width / height, diagonal * 1e-4f, diagonal * 1e4f) *
        glm::lookAt(eye, target, up);
    return makeCamera(&vp[0][0], width, height, tolerance, 1.0f);
}

struct LodDeleter
{
    void operator()(Lod* l) const { destroyLod(l); }
};

} // namespace

int runExtract(const std::vector<std::string>& argv)
{
    Args args(argv, {"json", "exact-bounds", "smooth"},
              {"o", "output", "level", "ratio", "triangles", "camera", "tolerance", "bytes"});
    args.expectPositional(1, "one .wlod asset");
    const std::string& in = args.positional()[0];
    const std::string out = meshOutputPath(args);
    const int modes = int(args.has("level")) + int(args.has("ratio")) + int(args.has("triangles")) +
                      int(args.has("camera"));
    if (modes > 1)
        throw UsageError("choose one of --level, --ratio, --triangles and --camera");
    if (args.has("tolerance") && !args.has("camera"))
        throw UsageError("--tolerance goes with --camera");
    if (args.flag("exact-bounds") && !(args.has("ratio") || args.has("triangles") || args.has("camera")))
        throw UsageError("--exact-bounds goes with --ratio, --triangles or --camera");
    // --bytes N: what a stream has drawn after N bytes (its finest loaded level may be partial).
    const size_t prefix = args.has("bytes") ? args.sizeOption("bytes", 0, 1, size_t(1) << 40) : 0;
    const AssetPointer asset = loadAssetFile(in,
                                             (args.flag("exact-bounds") ? kLoadExactBounds : 0u) |
                                                 (args.flag("smooth") ? kLoadSmoothLevel : 0u),
                                             nullptr, prefix);
    const AssetInfo info = getAssetInfo(asset.get());
    const uint32_t loaded = info.levels_loaded;
    const size_t finest = levelTriangleCount(asset.get(), loaded);

    std::vector<uint32_t> indices;
    std::string mode;
    uint32_t level = loaded;
    LodStats stats{};
    if (args.has("ratio") || args.has("triangles") || args.has("camera"))
    {
        Lod* raw = nullptr;
        ErrorInfo error;
        if (createLod(asset.get(), &raw, &error) != Status::ok)
            throw wavelod::Error(in + ": " + error.message);
        std::unique_ptr<Lod, LodDeleter> lod(raw);
        if (args.has("camera"))
        {
            const float tolerance = float(args.doubleOption("tolerance", 1.0, 1e-3, 1e6));
            stats = selectByView(lod.get(), parseCamera(args.option("camera"), info, tolerance));
            mode = "camera";
        }
        else
        {
            const size_t budget = args.has("triangles")
                                      ? args.sizeOption("triangles", 0, 1, format::kMaxTriangles)
                                      : size_t(args.doubleOption("ratio", 1.0, 0.0, 1.0) * double(finest));
            stats = selectByTriangles(lod.get(), budget);
            mode = args.has("triangles") ? "triangles" : "ratio";
        }
        indices.resize(lodTriangleBound(asset.get()) * 3);
        indices.resize(emitTriangles(lod.get(), indices.data()) * 3);
    }
    else
    {
        const std::string level_text = args.option("level", "max");
        level = level_text == "max" ? loaded : uint32_t(args.sizeOption("level", 0, 0, loaded));
        const uint32_t* i = levelIndices(asset.get(), level);
        indices.assign(i, i + levelTriangleCount(asset.get(), level) * 3);
        mode = "level";
    }

    // Only the vertices the triangles use, in order of first use.
    Mesh mesh;
    const float* p = assetPositions(asset.get());
    std::vector<uint32_t> remap(levelVertexCount(asset.get(), loaded), UINT32_MAX);
    for (uint32_t& v : indices)
    {
        if (remap[v] == UINT32_MAX)
        {
            remap[v] = uint32_t(mesh.positions.size());
            mesh.positions.emplace_back(p[size_t(v) * 3], p[size_t(v) * 3 + 1], p[size_t(v) * 3 + 2]);
        }
        v = remap[v];
    }
    mesh.indices = std::move(indices);
    writeMesh(out, mesh);

    JsonWriter j;
    j.beginObject().field("input", in).field("output", out).field("mode", mode);
    if (mode == "level")
        j.field("level", level);
    else
        j.field("active_vertices", stats.active_vertices);
    j.field("vertices", mesh.vertexCount()).field("triangles", mesh.triangleCount());
    j.field("finest_triangles", finest);
    if (prefix > 0)
    {
        LevelInfo l{};
        getLevelInfo(asset.get(), loaded, &l);
        j.field("bytes", std::min<uint64_t>(prefix, info.file_size)).field("levels_loaded", loaded);
        j.field("levels_complete", info.levels_complete).field("decoded_vertices", l.decoded_vertices);
    }
    j.endObject();
    if (args.flag("json"))
        std::printf("%s\n", j.str().c_str());
    else if (mode == "level")
        std::printf("%s: level %u of %u%s, %zu vertices, %zu triangles -> %s\n", in.c_str(), level,
                    info.level_count,
                    level > info.levels_complete ? " (partly decoded, the rest predicted)" : "",
                    mesh.vertexCount(), mesh.triangleCount(), out.c_str());
    else
        std::printf("%s: %s, %zu vertices, %zu triangles (%.1f%% of the finest level) -> %s\n", in.c_str(),
                    mode.c_str(), mesh.vertexCount(), mesh.triangleCount(),
                    100.0 * double(mesh.triangleCount()) / double(std::max<size_t>(1, finest)), out.c_str());
    return 0;
}

} // namespace wavelod::cli
