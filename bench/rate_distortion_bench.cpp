// Rate-distortion of the .wlod asset against what a user would do instead: for every level prefix
// of the asset its bytes and its PSNR against the input (Metro-style RMS, as `wavelod compare`),
// beside the smallest Draco file (draco_encoder from Debian's `draco`, positions only, -cl 10,
// -qp 8..16) of the input simplified by meshopt_simplify to halving ratios (1 .. 1/128) that reaches
// the same PSNR. Prints both curves and, per target PSNR, the ratio of the bytes (goal: <= 0.5).
// With kLoadPartialLevels every prefix point counts: each level boundary, drawn with the next level
// at its predictions, and each chunk's end, the rest of its level at their predictions.
//
//   build/bin/rate_distortion_bench [--samples N] [MESH ...]     (default: the bunny and fandisk)
//       and to cook otherwise: [--base-triangles N] [--levels L] [--chunks N] [--chunk-bytes B]
//       [--chunk-growth G] [--coarse-step-growth S]
#include "cook.h"
#include "distance.h"
#include "error.h"
#include "io/file.h"
#include "io/mesh_io.h"
#include "wavelod/format.h"

#include "wavelod/wavelod.h"

#include <meshoptimizer.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

using namespace wavelod;

namespace
{

struct Point
{
    double bytes, psnr;
    std::string what;
};

size_t g_samples = 200000;

double psnrOf(const Mesh& reference, const Mesh& candidate)
{
    DistanceOptions options;
    options.samples = g_samples;
    return compareMeshes(reference, candidate, options).psnr();
}

// The default cook of one input, shared by the tables below.
struct Cooked
{
    std::vector<uint8_t> bytes;
    CookReport report;
    RegularMesh regular;
};

// How `partial` loads a prefix: its partial level (its complete chunks, the rest at predictions),
// then one level more at predictions alone (kLoadSmoothLevel).
constexpr uint32_t kPrefixFlags = kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel;

// Every level prefix of the asset: its bytes, and the PSNR of the level it ends with; with
// `partial`, also every chunk's end, each prefix loaded with kPrefixFlags: its finest drawn level
// is two past its complete ones (the same bytes, a surface two levels finer).
std::vector<Point> assetCurve(const Mesh& input, const std::vector<uint8_t>& bytes, const char* label,
                              bool partial)
{
    Asset* asset = nullptr;
    if (loadAsset(bytes.data(), bytes.size(), 0, &asset, nullptr) != Status::ok)
        throw Error("the cooked asset does not load");
    std::vector<Point> curve;
    const AssetInfo info = getAssetInfo(asset);
    // The base's coarse chunk, when the base comes in two (level 1 at its predictions from it).
    uint64_t base_ends[2];
    if (partial && info.level_count > 0 &&
        levelChunkPrefixBytes(bytes.data(), bytes.size(), 0, base_ends, 2) == 2)
    {
        Asset* part = nullptr;
        if (loadAsset(bytes.data(), size_t(base_ends[0]), kPrefixFlags, &part, nullptr) != Status::ok)
            throw Error("the cooked asset's coarse base does not load");
        const uint32_t drawn = getAssetInfo(part).levels_loaded;
        char what[96];
        std::snprintf(what, sizeof(what), "%s coarse base, levels 1-%u predicted", label, drawn);
        curve.push_back({double(base_ends[0]), psnrOf(input, levelMesh(part, drawn)), what});
        destroyAsset(part);
    }
    for (uint32_t j = 0; j <= info.level_count; ++j)
    {
        const double prefix = double(levelPrefixBytes(bytes.data(), bytes.size(), j));
        const Mesh m = levelMesh(asset, j);
        char what[96];
        std::snprintf(what, sizeof(what), "%s level %u (%zu triangles)", label, j, m.triangleCount());
        curve.push_back({prefix, psnrOf(input, m), what});
        if (!partial || j == info.level_count)
            continue;
        // The prefix itself, then each chunk of level j + 1 but its last (which completes it).
        uint64_t chunk_ends[format::kMaxChunks];
        const uint32_t chunks =
            levelChunkPrefixBytes(bytes.data(), bytes.size(), j + 1, chunk_ends, format::kMaxChunks);
        for (uint32_t k = 0; k < chunks; ++k)
        {
            const uint64_t size = k == 0 ? uint64_t(prefix) : chunk_ends[k - 1];
            Asset* part = nullptr;
            if (loadAsset(bytes.data(), size_t(size), kPrefixFlags, &part, nullptr) != Status::ok)
                throw Error("a prefix of the cooked asset does not load");
            const uint32_t drawn = getAssetInfo(part).levels_loaded;
            const Mesh predicted = levelMesh(part, drawn);
            LevelInfo l{};
            getLevelInfo(part, j + 1, &l);
            std::snprintf(what, sizeof(what),
                          "%s level %u + %u/%u chunks (%.1f %%) of level %u, to %u predicted", label, j, k,
                          chunks, 100.0 * l.decoded_vertices / std::max(l.new_vertices, 1u), j + 1, drawn);
            curve.push_back({double(size), psnrOf(input, predicted), what});
            destroyAsset(part);
        }
    }
    destroyAsset(asset);
    // The whole asset with one more level at its predictions (kLoadSmoothLevel).
    if (partial)
    {
        Asset* smooth = nullptr;
        if (loadAsset(bytes.data(), bytes.size(), kLoadSmoothLevel, &smooth, nullptr) != Status::ok)
            throw Error("the cooked asset does not load with kLoadSmoothLevel");
        const uint32_t loaded = getAssetInfo(smooth).levels_loaded;
        if (loaded > info.level_count)
        {
            char what[96];
            std::snprintf(what, sizeof(what), "%s whole, level %u predicted (kLoadSmoothLevel)", label,
                          loaded);
            curve.push_back({double(bytes.size()), psnrOf(input, levelMesh(smooth, loaded)), what});
        }
        destroyAsset(smooth);
    }
    return curve;
}

Mesh simplified(const Mesh& input, double ratio)
{
    if (ratio >= 1.0)
        return input;
    Mesh out;
    out.positions = input.positions;
    out.indices.resize(input.indices.size());
    const size_t target = size_t(double(input.triangleCount()) * ratio) * 3;
    out.indices.resize(meshopt_simplify(out.indices.data(), input.indices.data(), input.indices.size(),
                                        &input.positions[0].x, input.positions.size(), sizeof(glm::vec3),
                                        target, 1.0f, 0, nullptr));
    weldByPosition(out);
    return out;
}

std::vector<Point> dracoCurve(const Mesh& input, const std::filesystem::path& dir)
{
    std::vector<Point> curve;
    const std::string in = (dir / "in.ply").string(), drc = (dir / "out.drc").string(),
                      back = (dir / "back.ply").string();
    for (int halvings = 0; halvings <= 7; ++halvings)
    {
        const double ratio = std::ldexp(1.0, -halvings);
        const Mesh m = simplified(input, ratio);
        writeMesh(in, m);
        for (int qp = 8; qp <= 16; ++qp)
        {
            const std::string encode = "draco_encoder -i '" + in + "' -o '" + drc + "' -cl 10 -qp " +
                                       std::to_string(qp) + " > /dev/null 2>&1";
            const std::string decode = "draco_decoder -i '" + drc + "' -o '" + back + "' > /dev/null 2>&1";
            if (std::system(encode.c_str()) != 0 || std::system(decode.c_str()) != 0)
                throw Error("draco_encoder/draco_decoder failed (is the Debian package draco installed?)");
            char what[96];
            std::snprintf(what, sizeof(what), "draco 1/%d -qp %d (%zu triangles)", 1 << halvings, qp,
                          m.triangleCount());
            curve.push_back({double(std::filesystem::file_size(drc)), psnrOf(input, readMesh(back)), what});
        }
    }
    return curve;
}

// The smallest point of the curve with at least this PSNR (null if none).
const Point* cheapest(const std::vector<Point>& curve, double psnr)
{
    const Point* best = nullptr;
    for (const Point& p : curve)
        if (p.psnr >= psnr && (!best || p.bytes < best->bytes))
            best = &p;
    return best;
}

// The coders, measured: each level's bytes against the order-0 entropy of its symbols (kind bits,
// scalars, vector components, each alphabet on its own: what a static per-level coder would reach
// at best, before the cost of its tables) and the base section against meshoptimizer's codecs
// (meshopt_encodeIndexBuffer on the same triangle order, meshopt_encodeVertexBuffer on the same
// grid coordinates as 16-bit x, y, z, w).
void coderTable(const Mesh& input, const Cooked& cooked)
{
    const CookReport& report = cooked.report;
    const RegularMesh& regular = cooked.regular;
    auto entropy = [](const std::map<int64_t, size_t>& histogram)
    {
        double total = 0.0, bits = 0.0;
        for (const auto& [symbol, n] : histogram)
            total += double(n);
        for (const auto& [symbol, n] : histogram)
            bits -= double(n) * std::log2(double(n) / total);
        return bits / 8.0;
    };
    std::printf("  coder: bytes per section against the order-0 entropy of its symbols\n");
    std::printf("    %-6s %10s %10s %12s %8s\n", "level", "vertices", "bytes", "order-0", "ratio");
    for (size_t j = 0; j < regular.levels.size(); ++j)
    {
        std::map<int64_t, size_t> kinds, scalars, vectors;
        for (const Coefficient& c : regular.levels[j].coefficients)
        {
            kinds[int(c.kind)]++;
            if (c.kind == CoefficientKind::Normal)
                scalars[c.quantized[0]]++;
            else
                for (int k = 0; k < 3; ++k)
                    vectors[c.quantized[size_t(k)]]++;
        }
        const double order0 = entropy(kinds) + entropy(scalars) + entropy(vectors);
        std::printf("    %-6zu %10zu %10llu %12.0f %8.2f\n", j + 1, regular.levels[j].coefficients.size(),
                    (unsigned long long)report.section_bytes[j + 1], order0,
                    double(report.section_bytes[j + 1]) / order0);
    }
    // The base mesh through meshoptimizer's codecs, on the same order and the same grid.
    const Mesh base = regular.mesh(0);
    const Bounds bounds = computeBounds(input);
    std::vector<uint16_t> grid(base.vertexCount() * 4, 0);
    for (size_t v = 0; v < base.vertexCount(); ++v)
        for (int k = 0; k < 3; ++k)
            grid[v * 4 + size_t(k)] =
                uint16_t(std::lround((base.positions[v][k] - bounds.min[k]) / report.coefficient_step));
    std::vector<uint8_t> ib(meshopt_encodeIndexBufferBound(base.indices.size(), base.vertexCount()));
    std::vector<uint8_t> vb(meshopt_encodeVertexBufferBound(base.vertexCount(), 8));
    ib.resize(meshopt_encodeIndexBuffer(ib.data(), ib.size(), base.indices.data(), base.indices.size()));
    vb.resize(meshopt_encodeVertexBuffer(vb.data(), vb.size(), grid.data(), base.vertexCount(), 8));
    std::printf(
        "    base: %llu bytes (%zu triangles); meshoptimizer's codecs: index %zu + vertex %zu = %zu bytes\n",
        (unsigned long long)report.section_bytes[0], base.triangleCount(), ib.size(), vb.size(),
        ib.size() + vb.size());
}

void printCurve(const char* title, const std::vector<Point>& curve)
{
    std::printf("  %s\n", title);
    for (const Point& p : curve)
        std::printf("    %-44s %9.0f bytes %7.2f dB\n", p.what.c_str(), p.bytes, p.psnr);
}

} // namespace

int main(int argc, char** argv)
{
    std::vector<std::string> meshes;
    CookOptions options;
    for (int i = 1; i < argc; ++i)
    {
        const std::string a = argv[i];
        if (a == "--samples" && i + 1 < argc)
            g_samples = size_t(std::atol(argv[++i]));
        else if (a == "--base-triangles" && i + 1 < argc)
        {
            options.decimate.target_ratio = 0.0;
            options.decimate.target_triangles = size_t(std::atol(argv[++i]));
        }
        else if (a == "--levels" && i + 1 < argc)
            options.regular.levels = std::atoi(argv[++i]);
        else if (a == "--chunks" && i + 1 < argc)
            options.max_chunks = uint32_t(std::atol(argv[++i]));
        else if (a == "--chunk-bytes" && i + 1 < argc)
            options.min_chunk_bytes = size_t(std::atol(argv[++i]));
        else if (a == "--chunk-growth" && i + 1 < argc)
            options.chunk_growth = std::atof(argv[++i]);
        else if (a == "--coarse-step-growth" && i + 1 < argc)
            options.regular.coarse_step_growth = std::atof(argv[++i]);
        else
            meshes.push_back(a);
    }
    if (meshes.empty())
        meshes = {WAVELOD_BUNNY_PATH, WAVELOD_FANDISK_PATH};
    // A directory of this run's own, so that two runs at once do not share Draco's files.
    std::string dir_template = (std::filesystem::temp_directory_path() / "wavelod_rd_bench.XXXXXX").string();
    if (!mkdtemp(dir_template.data()))
    {
        std::fprintf(stderr, "rate_distortion_bench: cannot make a directory like %s\n",
                     dir_template.c_str());
        return 1;
    }
    const std::filesystem::path dir = dir_template;
    try
    {
        for (const std::string& path : meshes)
        {
            const Mesh input = readMesh(path);
            std::printf("%s: %zu triangles\n", fileName(path).c_str(), input.triangleCount());
            Cooked cooked;
            cooked.bytes = cookAsset(input, options, &cooked.report, &cooked.regular);
            const std::vector<Point> ours = assetCurve(input, cooked.bytes, "wavelod", false);
            const std::vector<Point> partial = assetCurve(input, cooked.bytes, "wavelod", true);
            const std::vector<Point> draco = dracoCurve(input, dir);
            printCurve("wavelod asset (defaults), every level prefix, and every chunk end with "
                       "kLoadPartialLevels | kLoadSmoothLevel:",
                       partial);
            printCurve("draco of meshopt_simplify, every ratio and -qp:", draco);
            std::printf("  %-8s %12s %12s %8s   %s\n", "PSNR", "wavelod", "draco", "ratio",
                        "(goal: ratio <= 0.5)");
            auto ratios = [&](const std::vector<Point>& curve)
            {
                for (double target = 50.0; target <= 80.0; target += 5.0)
                {
                    const Point* a = cheapest(curve, target);
                    const Point* b = cheapest(draco, target);
                    if (a && b)
                        std::printf("  %5.1f dB %12.0f %12.0f %8.3f\n", target, a->bytes, b->bytes,
                                    a->bytes / b->bytes);
                    else
                        std::printf("  %5.1f dB %12s %12s %8s\n", target,
                                    a ? std::to_string(long(a->bytes)).c_str() : "-",
                                    b ? std::to_string(long(b->bytes)).c_str() : "-", "-");
                }
            };
            std::printf("  as coded (each prefix's own finest level):\n");
            ratios(ours);
            std::printf("  with kLoadPartialLevels | kLoadSmoothLevel (each prefix drawn two levels past its "
                        "complete ones):\n");
            ratios(partial);
            coderTable(input, cooked);
            std::printf("\n");
        }
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "rate_distortion_bench: %s\n", e.what());
        std::filesystem::remove_all(dir);
        return 1;
    }
    std::filesystem::remove_all(dir);
    return 0;
}
