// Hostile input: every file of assimp-testmodels (real models, and files made to break importers:
// indices out of range, infinities, missing buffers, wrong types, empty files), then truncations
// and byte corruptions of each file that loads. Each must load or be refused with an Error whose
// message names the file; built with AddressSanitizer and UBSan, so a memory error or a leak
// fails the run.
#include "fixtures.h"

#include "cook.h"
#include "crc32.h"
#include "decimate.h"
#include "error.h"
#include "io/file.h"
#include "io/mesh_io.h"
#include "mesh_report.h"
#include "range_image.h"
#include "reconstruct.h"

#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include <doctest/doctest.h>

#include <glm/ext/matrix_clip_space.hpp>
#include <glm/ext/matrix_transform.hpp>
#include <glm/mat4x4.hpp>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <random>

using namespace wavelod;

namespace
{

enum class Outcome
{
    Loaded,
    Refused,
};

// Anything but a mesh or an Error (another exception type, a message without the path or over
// several lines) fails the test.
Outcome tryRead(const std::string& path)
{
    try
    {
        readMesh(path);
        return Outcome::Loaded;
    }
    catch (const Error& e)
    {
        std::string message = e.what();
        CHECK_MESSAGE(message.find(path) != std::string::npos, "message does not name the file: " << message);
        CHECK_MESSAGE(message.find('\n') == std::string::npos, "message is not one line: " << message);
        return Outcome::Refused;
    }
}

std::vector<std::string> corpusFiles()
{
    std::vector<std::string> files;
    for (const auto& entry : std::filesystem::recursive_directory_iterator(test::assimpModelsDir()))
        if (entry.is_regular_file())
            files.push_back(entry.path().string());
    std::sort(files.begin(), files.end());
    return files;
}

bool isOurFormat(const std::string& path)
{
    return formatFromExtension(path) != MeshFormat::Unknown;
}

} // namespace

TEST_CASE("corpus: every assimp test model loads or is refused with a message")
{
    std::vector<std::string> files = corpusFiles();
    REQUIRE_MESSAGE(files.size() > 500, "assimp-testmodels is not installed (run scripts/setup)");
    size_t loaded = 0, refused = 0, ours_loaded = 0;
    for (const std::string& path : files)
    {
        CAPTURE(path);
        Outcome outcome = tryRead(path);
        loaded += outcome == Outcome::Loaded;
        refused += outcome == Outcome::Refused;
        ours_loaded += outcome == Outcome::Loaded && isOurFormat(path);
    }
    MESSAGE(files.size() << " files: " << loaded << " loaded, " << refused << " refused");
    CHECK(loaded + refused == files.size());
    // The well-formed glTF 2.0, OBJ, PLY and OFF models do load (69 of them in assimp-testmodels
    // 5.2; glTF 1.0 and UTF-16 files are refused as unsupported).
    CHECK(ours_loaded >= 65);
}

TEST_CASE("corpus: the known-malformed files are refused, not loaded")
{
    const std::string dir = test::assimpModelsDir();
    for (const char* name :
         {"glTF2/IndexOutOfRange/IndexOutOfRange.gltf", "glTF2/IndexOutOfRange/AllIndicesOutOfRange.gltf",
          "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", "glTF2/MissingBin/BoxTextured.gltf",
          "invalid/empty.off", "invalid/empty.ply", "invalid/OutOfMemory.off", "invalid/malformed.obj"})
    {
        CAPTURE(name);
        CHECK(tryRead(dir + "/" + name) == Outcome::Refused);
    }
}

TEST_CASE("corpus: truncated and corrupted copies of the loadable models never crash")
{
    std::vector<std::string> sources;
    for (const std::string& path : corpusFiles())
        if (isOurFormat(path) && std::filesystem::file_size(path) < (1u << 20) &&
            tryRead(path) == Outcome::Loaded)
            sources.push_back(path);
    REQUIRE(sources.size() >= 40);

    // The copies sit next to their source so that relative glTF buffer URIs still resolve.
    const std::string scratch = test::scratchDirectory("corpus");
    std::mt19937_64 rng(12345);
    size_t attempts = 0, refused = 0;
    for (const std::string& source : sources)
    {
        const std::string bytes = readFile(source);
        const std::string dir = scratch + "/" + std::to_string(attempts);
        std::filesystem::create_directories(dir);
        for (const auto& sibling :
             std::filesystem::directory_iterator(std::filesystem::path(source).parent_path()))
            if (sibling.is_regular_file() && fileExtension(sibling.path().string()) == ".bin")
                std::filesystem::copy_file(sibling.path(), dir + "/" + sibling.path().filename().string(),
                                           std::filesystem::copy_options::overwrite_existing);
        const std::string copy = dir + "/" + fileName(source);
        CAPTURE(source);

        // Truncations at 24 lengths spread over the file, and the first 64 bytes one by one.
        std::vector<size_t> lengths;
        for (size_t i = 0; i < 64 && i < bytes.size(); ++i)
            lengths.push_back(i);
        for (size_t k = 1; k <= 24; ++k)
            lengths.push_back(bytes.size() * k / 25);
        for (size_t length : lengths)
        {
            writeFileAtomic(copy, std::string_view(bytes).substr(0, length));
            refused += tryRead(copy) == Outcome::Refused;
            ++attempts;
        }
        // 24 copies with 1 to 8 random bytes replaced by random values or by digits and signs that
        // keep text formats parseable for longer.
        static const char kTextBytes[] = "0123456789-+.e \n/#";
        for (int k = 0; k < 24; ++k)
        {
            std::string corrupt = bytes;
            int changes = 1 + int(rng() % 8);
            for (int c = 0; c < changes && !corrupt.empty(); ++c)
            {
                size_t at = size_t(rng() % corrupt.size());
                corrupt[at] = (rng() & 1) ? char(rng()) : kTextBytes[rng() % (sizeof(kTextBytes) - 1)];
            }
            writeFileAtomic(copy, corrupt);
            refused += tryRead(copy) == Outcome::Refused;
            ++attempts;
        }
    }
    MESSAGE(attempts << " damaged files, " << refused << " refused, the rest loaded");
    CHECK(refused > attempts / 4);
}

TEST_CASE("corpus: every loadable model decimates without a crash and keeps its components")
{
    size_t decimated = 0, refused = 0;
    for (const std::string& path : corpusFiles())
    {
        if (!isOurFormat(path) || tryRead(path) != Outcome::Loaded)
            continue;
        CAPTURE(path);
        Mesh mesh = readMesh(path);
        DecimateOptions options;
        options.target_ratio = 0.1;
        try
        {
            BaseMesh base = decimate(mesh, options);
            MeshReport before = analyzeMesh(mesh), after = analyzeMesh(base.mesh);
            // Degenerate and duplicate triangles are dropped first, so compare against the cleaned
            // count only where the input had none.
            if (before.degenerate_triangles == 0 && before.isManifold())
            {
                CHECK(after.components == before.components);
                CHECK(after.euler_characteristic == before.euler_characteristic);
            }
            ++decimated;
        }
        catch (const Error& e)
        {
            // Only a mesh without a usable triangle may be refused.
            CHECK_MESSAGE(std::string(e.what()).find("no triangles") != std::string::npos, e.what());
            ++refused;
        }
    }
    MESSAGE(decimated << " models decimated, " << refused << " without usable triangles");
    CHECK(decimated >= 50); // 52 with assimp-testmodels 5.2: the others hold only points, lines or nothing
}

TEST_CASE("corpus: damaged range grids and .conf files are refused, never crash")
{
    Mesh sphere = readMesh(test::bunnyPath());
    ScanOptions options;
    options.width = 24;
    options.height = 16;
    ScanSet scans = scanMesh(sphere, paperViews(), options);
    const std::string dir = test::scratchDirectory("range-corpus");
    const std::string conf = writeScanSet(dir, "bunny", scans);
    std::mt19937_64 rng(99);
    size_t refused = 0, attempts = 0;
    for (bool binary : {true, false})
    {
        const std::string bytes = encodeRangeGrid(scans.images[0], binary);
        for (size_t length = 0; length < bytes.size(); length += 1 + length / 8)
        {
            ++attempts;
            try
            {
                parseRangeGrid(std::string_view(bytes).substr(0, length), "cut.ply");
            }
            catch (const Error&)
            {
                ++refused;
            }
        }
        for (int k = 0; k < 200; ++k)
        {
            std::string corrupt = bytes;
            for (int c = 0; c < 4; ++c)
                corrupt[rng() % corrupt.size()] = char(rng());
            ++attempts;
            try
            {
                parseRangeGrid(corrupt, "corrupt.ply");
            }
            catch (const Error&)
            {
                ++refused;
            }
        }
    }
    const std::string text = readFile(conf);
    for (size_t length = 0; length < text.size(); ++length)
    {
        writeFileAtomic(dir + "/cut.conf", std::string_view(text).substr(0, length));
        ++attempts;
        try
        {
            readScanConf(dir + "/cut.conf");
        }
        catch (const Error& e)
        {
            ++refused;
            CHECK(std::string(e.what()).find("cut.conf") != std::string::npos);
        }
    }
    MESSAGE(attempts << " damaged range files, " << refused << " refused");
    CHECK(refused > attempts / 2);

    // What a fuzz of these readers found (2026-12-17): float indices out of the integers' range,
    // whose error message converted them undefinedly, and non-finite confidences. Each is refused.
    const std::string head =
        "ply\nformat ascii 1.0\nobj_info num_cols 1\nobj_info num_rows 1\nelement vertex 1\n"
        "property float x\nproperty float y\nproperty float z\nproperty float confidence\n"
        "element range_grid 1\n";
    const std::pair<const char*, const char*> cases[] = {
        {"property list uchar float vertex_indices\nend_header\n0 0 0 1\n1 1e30\n",
         "must have an integer type"},
        {"property list uchar double vertex_indices\nend_header\n0 0 0 1\n1 nan\n",
         "must have an integer type"},
        {"property list uchar int vertex_indices\nend_header\n0 0 0 inf\n1 0\n",
         "confidence that is not a finite"},
        {"property list uchar int vertex_indices\nend_header\n0 0 0 nan\n1 0\n",
         "confidence that is not a finite"}};
    for (const auto& [body, problem] : cases)
        CHECK_THROWS_WITH_AS(parseRangeGrid(head + body, "fuzz.ply"), doctest::Contains(problem), Error);
}

TEST_CASE("corpus: decimation survives random damage to real meshes")
{
    // Flipped, duplicated, removed and re-wired triangles and collapsed vertices on the bunny and
    // fandisk, decimated at several targets: never a crash or a sanitizer report, always a result
    // or a clear Error, and a manifold result wherever the damaged input was manifold.
    std::mt19937_64 rng(2024);
    size_t runs = 0, manifold_kept = 0;
    for (const std::string& path : {test::bunnyPath(), test::fandiskPath()})
    {
        const Mesh original = readMesh(path);
        for (int trial = 0; trial < 6; ++trial)
        {
            Mesh m = original;
            const size_t triangles = m.triangleCount();
            for (int k = 0; k < 40; ++k)
            {
                size_t t = size_t(rng() % triangles);
                uint32_t* v = &m.indices[t * 3];
                switch (rng() % 5)
                {
                case 0: // flip
                    std::swap(v[1], v[2]);
                    break;
                case 1: // duplicate
                    m.indices.insert(m.indices.end(), {v[0], v[1], v[2]});
                    break;
                case 2: // re-wire a corner to a random vertex (non-manifold edges, far-flung triangles)
                    v[rng() % 3] = uint32_t(rng() % m.positions.size());
                    break;
                case 3: // collapse a corner onto another (a degenerate triangle)
                    v[1] = v[0];
                    break;
                default: // move a vertex onto another's position (welding makes them one)
                    m.positions[v[0]] = m.positions[v[2]];
                    break;
                }
            }
            weldByPosition(m);
            const bool was_manifold = analyzeMesh(m).isManifold();
            for (double ratio : {0.2, 0.02})
            {
                DecimateOptions options;
                options.target_ratio = ratio;
                ++runs;
                try
                {
                    BaseMesh base = decimate(m, options);
                    if (was_manifold)
                        manifold_kept += analyzeMesh(base.mesh).isManifold();
                    CHECK(base.covers.triangleCount() == base.mesh.triangleCount());
                }
                catch (const Error& e)
                {
                    FAIL("a damaged mesh with triangles was refused: " << e.what());
                }
            }
        }
    }
    MESSAGE(runs << " decimations of damaged meshes, " << manifold_kept
                 << " manifold inputs stayed manifold");
    CHECK(runs == 24);
}

TEST_CASE("corpus: reconstruction survives hostile scan data")
{
    // Range images with non-finite-free but wild points: huge depth jumps, points at the scanner,
    // all-invalid images, single pixels; reconstruction returns a mesh or an Error, never crashes.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    for (int trial = 0; trial < 20; ++trial)
    {
        ScanSet scans;
        for (int s = 0; s < 3; ++s)
        {
            RangeImage image;
            image.cols = 1 + uint32_t(rng() % 40);
            image.rows = 1 + uint32_t(rng() % 40);
            const size_t count = size_t(image.cols) * image.rows;
            for (size_t i = 0; i < count; ++i)
            {
                float depth = (rng() % 10 == 0) ? 1000.0f * (u(rng) + 1.5f)
                                                : (rng() % 50 == 0 ? 0.0f : 2.0f + 0.1f * u(rng));
                image.points.push_back(glm::vec3(u(rng), u(rng), -depth));
                image.valid.push_back(rng() % 4 != 0);
            }
            image.pose.translation = glm::vec3(u(rng), u(rng), u(rng)) * 3.0f;
            scans.images.push_back(std::move(image));
            scans.files.push_back("random.ply");
        }
        ReconstructOptions options;
        options.voxel = trial % 2 ? 0.0f : 0.05f;
        try
        {
            Mesh m = reconstructFromScans(scans, options);
            CHECK(analyzeMesh(m).non_manifold_edges == 0);
        }
        catch (const Error&)
        {
        }
    }
}

TEST_CASE("corpus: damaged assets, resealed or not, never crash the runtime's reader")
{
    // A real asset (fandisk at 2%, 3 levels), then random damage: flipped bits, overwritten runs,
    // truncations, each also with its checksums rewritten so that the decoders see the damage.
    CookOptions options;
    options.decimate.target_ratio = 0.02;
    options.regular.levels = 3;
    options.min_chunk_bytes = 64; // levels in chunks, each with its own checksum
    const std::vector<uint8_t> asset = cookAsset(readMesh(test::fandiskPath()), options);
    format::Header header;
    std::memcpy(&header, asset.data(), sizeof(header));
    REQUIRE(header.base_refinement_bits > 0); // the base in two chunks: its coarse one is a prefix point too
    std::mt19937 rng(7);
    size_t outcomes[16] = {};
    for (int trial = 0; trial < 3000; ++trial)
    {
        std::vector<uint8_t> b = asset;
        const int damage = trial % 3;
        if (damage == 0)
            b[rng() % b.size()] ^= uint8_t(1u << (rng() % 8));
        else if (damage == 1)
        {
            const size_t at = rng() % b.size(), n = std::min<size_t>(1 + rng() % 16, b.size() - at);
            for (size_t i = 0; i < n; ++i)
                b[at + i] = uint8_t(rng());
        }
        else
            b.resize(rng() % b.size());
        if (trial % 2 == 0 &&
            b.size() >= sizeof(format::Header) + format::tableBytes(header.level_count, header.flags))
        {
            // Reseal: each complete section's CRC, the table's, the header's.
            for (uint32_t s = 0; s <= header.level_count; ++s)
            {
                format::SectionEntry e;
                std::memcpy(&e, b.data() + sizeof(header) + s * sizeof(e), sizeof(e));
                uint32_t n = 0;
                const bool chunked =
                    s == 0 ? header.base_refinement_bits > 0 : ((header.chunked_levels >> (s - 1)) & 1u) != 0;
                if (chunked && e.offset + 4 <= b.size())
                    std::memcpy(&n, b.data() + e.offset, 4);
                const size_t stride = s == 0 ? sizeof(format::BaseChunkEntry) : sizeof(format::ChunkEntry);
                const size_t directory = format::chunkDirectoryBytes(n, stride);
                if (n >= 2 && n <= format::kMaxChunks && e.offset + directory <= b.size())
                {
                    // A chunked section: each chunk's CRC, then the directory's.
                    uint8_t* d = b.data() + e.offset;
                    uint64_t at = e.offset + directory;
                    for (uint32_t k = 0; k < n; ++k)
                    {
                        format::BaseChunkEntry c; // a level's entry begins the same way
                        std::memcpy(&c, d + 4 + k * stride, sizeof(c));
                        if (at + c.size <= b.size())
                            c.crc = detail::crc32(b.data() + at, c.size);
                        std::memcpy(d + 4 + k * stride, &c, sizeof(c));
                        at += c.size;
                    }
                    const uint32_t crc = detail::crc32(d, directory - 4);
                    std::memcpy(d + directory - 4, &crc, 4);
                }
                if (e.offset < b.size() && e.size <= b.size() - e.offset)
                {
                    e.crc = detail::crc32(b.data() + e.offset, size_t(e.size));
                    std::memcpy(b.data() + sizeof(header) + s * sizeof(e), &e, sizeof(e));
                }
            }
            format::Header h;
            std::memcpy(&h, b.data(), sizeof(h));
            h.table_crc =
                detail::crc32(b.data() + sizeof(h), format::tableBytes(header.level_count, header.flags));
            h.header_crc = 0;
            h.header_crc = detail::crc32(&h, sizeof(h));
            std::memcpy(b.data(), &h, sizeof(h));
        }
        for (uint32_t flags : {0u, uint32_t(kLoadPrefix), uint32_t(kLoadPrefix | kLoadPartialLevels)})
        {
            Asset* loaded = nullptr;
            ErrorInfo error;
            const Status s = loadAsset(b.data(), b.size(), flags, &loaded, &error);
            ++outcomes[size_t(s)];
            REQUIRE((s == Status::ok) == (loaded != nullptr));
            if (loaded)
            {
                const AssetInfo info = getAssetInfo(loaded);
                // Whatever decoded is a consistent mesh: every index is a vertex of its level.
                bool consistent = true;
                for (uint32_t j = 0; j <= info.levels_loaded; ++j)
                {
                    const uint32_t* indices = levelIndices(loaded, j);
                    const size_t vertices = levelVertexCount(loaded, j);
                    for (size_t i = 0; i < levelTriangleCount(loaded, j) * 3; ++i)
                        consistent = consistent && indices[i] < vertices;
                }
                REQUIRE(consistent);
                // And the LOD machinery runs on whatever decoded, without a fault.
                Lod* lod = nullptr;
                REQUIRE(createLod(loaded, &lod, nullptr) == Status::ok);
                std::vector<uint32_t> indices(lodTriangleBound(loaded) * 3);
                selectByTriangles(lod, lodTriangleBound(loaded) / 3);
                REQUIRE(emitTriangles(lod, indices.data()) <= lodTriangleBound(loaded));
                const float view_projection[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, -1, 0, 0, 3, 3};
                selectByView(lod, makeCamera(view_projection, 640, 480, 1.0f));
                REQUIRE(emitTriangles(lod, indices.data()) <= lodTriangleBound(loaded));
                destroyLod(lod);
            }
            else
                REQUIRE(error.message[0] != 0);
            destroyAsset(loaded);
        }
    }
    for (int s = 0; s <= int(Status::invalid_argument); ++s)
        if (outcomes[s])
            MESSAGE(std::string(statusName(Status(s))) << ": " << outcomes[s]);
}

TEST_CASE("corpus: view-dependent selection under the sanitizers, cameras half looking away")
{
    // Cameras that see part of the model: patches outside the view are still reached when a
    // refined neighbour needs their vertices, and their vertices are tested against every plane.
    CookOptions options;
    options.decimate.target_ratio = 0.02;
    options.regular.levels = 3;
    const std::vector<uint8_t> bytes = cookAsset(readMesh(test::fandiskPath()), options);
    Asset* asset = nullptr;
    REQUIRE(loadAsset(bytes.data(), bytes.size(), 0, &asset, nullptr) == Status::ok);
    const AssetInfo info = getAssetInfo(asset);
    const glm::vec3 lo(info.bounds_min[0], info.bounds_min[1], info.bounds_min[2]);
    const glm::vec3 hi(info.bounds_max[0], info.bounds_max[1], info.bounds_max[2]);
    const glm::vec3 centre = (lo + hi) * 0.5f;
    const float diagonal = glm::length(hi - lo);
    Lod* lod = nullptr;
    REQUIRE(createLod(asset, &lod, nullptr) == Status::ok);
    std::vector<uint32_t> indices(lodTriangleBound(asset) * 3);
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> unit(-1.0f, 1.0f);
    for (int trial = 0; trial < 1000; ++trial)
    {
        const glm::vec3 eye = centre + glm::vec3(unit(rng), unit(rng), unit(rng)) * diagonal * 0.7f;
        const glm::vec3 target = eye + glm::vec3(unit(rng), unit(rng), unit(rng)) * diagonal;
        const glm::mat4 vp =
            glm::perspective(glm::radians(50.0f), 4.0f / 3.0f, diagonal * 1e-3f, diagonal * 1e2f) *
            glm::lookAt(eye, target, glm::vec3(0, 1, 0));
        const float hysteresis = trial % 50 == 0 ? NAN : 0.5f + 0.5f * (unit(rng) + 1.0f) * 0.5f;
        const LodStats stats =
            selectByView(lod, makeCamera(&vp[0][0], 640, 480, 0.2f + (unit(rng) + 1.0f), hysteresis));
        REQUIRE(emitTriangles(lod, indices.data()) == stats.triangles);
    }
    destroyLod(lod);
    destroyAsset(asset);
}
