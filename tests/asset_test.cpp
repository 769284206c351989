// The .wlod asset: cooked by the cooker, read by the runtime. Round trips are bit exact (closed
// loop), every damaged or truncated file gets its own status, and the real meshes meet the
// fidelity bars of the asset issue.
#include "fixtures.h"
#include "heap_count.h"

#include "bvh.h"
#include "cook.h"
#include "crc32.h"
#include "decimate.h"
#include "distance.h"
#include "io/mesh_io.h"
#include "mesh_report.h"
#include "range_coder.h"
#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <atomic>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <random>

using namespace wavelod;

namespace
{

struct AssetDeleter
{
    void operator()(Asset* a) const { destroyAsset(a); }
};
using AssetPointer = std::unique_ptr<Asset, AssetDeleter>;

AssetPointer load(const std::vector<uint8_t>& bytes, size_t size, uint32_t flags, Status* status = nullptr)
{
    Asset* asset = nullptr;
    ErrorInfo error;
    const Status s = loadAsset(bytes.data(), size, flags, &asset, &error);
    if (status)
        *status = s;
    CHECK((s == Status::ok) == (asset != nullptr));
    CHECK((s == Status::ok) == (error.message[0] == 0));
    return AssetPointer(asset);
}

Status loadStatus(const std::vector<uint8_t>& bytes, size_t size, uint32_t flags = 0)
{
    Status s;
    load(bytes, size, flags, &s);
    return s;
}

// A small asset: an icosphere's 1,280 triangles over a 40-triangle base, 3 levels.
std::vector<uint8_t> cookSmallAsset()
{
    CookOptions options;
    options.decimate.target_triangles = 40;
    options.decimate.target_ratio = 0.0;
    options.always_coarse_steps = true; // level 1 on a coarser step: the step codes are read
    return cookAsset(test::icosphere(3), options);
}

const std::vector<uint8_t>& smallAsset()
{
    static const std::vector<uint8_t> bytes = cookSmallAsset();
    return bytes;
}

// The same icosphere with every level in chunks (one per 16 bytes, at most 8).
const std::vector<uint8_t>& chunkedAsset()
{
    static const std::vector<uint8_t> bytes = []
    {
        CookOptions options;
        options.decimate.target_triangles = 40;
        options.decimate.target_ratio = 0.0;
        options.min_chunk_bytes = 16;
        options.max_chunks = 8;
        return cookAsset(test::icosphere(3), options);
    }();
    return bytes;
}

// The prefix points inside level j, from the whole file.
std::vector<uint64_t> chunkEnds(const std::vector<uint8_t>& bytes, uint32_t j)
{
    std::vector<uint64_t> ends(format::kMaxChunks);
    ends.resize(levelChunkPrefixBytes(bytes.data(), bytes.size(), j, ends.data(), format::kMaxChunks));
    return ends;
}

// A chunked level section's directory entries (sizes, CRCs, ends), from the whole file.
std::vector<format::ChunkEntry> chunkEntries(const std::vector<uint8_t>& bytes, uint32_t s);

format::Header headerOf(const std::vector<uint8_t>& bytes)
{
    format::Header h;
    std::memcpy(&h, bytes.data(), sizeof(h));
    return h;
}

format::SectionEntry sectionOf(const std::vector<uint8_t>& bytes, uint32_t s)
{
    format::SectionEntry e;
    std::memcpy(&e, bytes.data() + sizeof(format::Header) + s * sizeof(e), sizeof(e));
    return e;
}

std::vector<format::ChunkEntry> chunkEntries(const std::vector<uint8_t>& bytes, uint32_t s)
{
    REQUIRE(s > 0); // the base's entries have no ends
    const format::SectionEntry e = sectionOf(bytes, s);
    uint32_t n;
    std::memcpy(&n, bytes.data() + e.offset, 4);
    std::vector<format::ChunkEntry> entries(n);
    std::memcpy(entries.data(), bytes.data() + e.offset + 4, n * sizeof(format::ChunkEntry));
    return entries;
}

bool isChunked(const std::vector<uint8_t>& bytes, uint32_t j)
{
    return (headerOf(bytes).chunked_levels >> (j - 1)) & 1u;
}

// The new vertices of level j (j >= 1), from the header's base counts.
uint32_t levelVertices(const format::Header& h, uint32_t j)
{
    uint64_t items = h.base_edge_count;
    for (uint32_t i = 1; i < j; ++i)
        items = 2 * items + 3 * (uint64_t(h.base_triangle_count) << (2 * (i - 1)));
    return uint32_t(items);
}

// Rewrites the checksums after an edit, so that the edit reaches the checks behind them.
void resealTable(std::vector<uint8_t>& bytes)
{
    format::Header h = headerOf(bytes);
    h.table_crc = detail::crc32(bytes.data() + sizeof(h), format::tableBytes(h.level_count, h.flags));
    h.header_crc = 0;
    h.header_crc = detail::crc32(&h, sizeof(h));
    std::memcpy(bytes.data(), &h, sizeof(h));
}

// A chunked section's chunk CRCs and directory CRC, after an edit (a count or sizes that make no
// sense are left for the reader to refuse).
void resealChunks(std::vector<uint8_t>& bytes, uint32_t s)
{
    const format::Header h = headerOf(bytes);
    const bool chunked = s == 0 ? h.base_refinement_bits > 0 : ((h.chunked_levels >> (s - 1)) & 1u) != 0;
    if (!chunked)
        return;
    const format::SectionEntry e = sectionOf(bytes, s);
    uint32_t n;
    std::memcpy(&n, bytes.data() + e.offset, 4);
    const size_t stride = s == 0 ? sizeof(format::BaseChunkEntry) : sizeof(format::ChunkEntry);
    const size_t directory = format::chunkDirectoryBytes(n, stride);
    if (n < 2 || n > format::kMaxChunks || directory >= e.size)
        return;
    uint8_t* d = bytes.data() + e.offset;
    uint64_t at = e.offset + directory;
    for (uint32_t k = 0; k < n; ++k)
    {
        format::BaseChunkEntry c; // a level's entry begins the same way
        std::memcpy(&c, d + 4 + k * stride, sizeof(c));
        if (at + c.size > e.offset + e.size)
            break;
        c.crc = detail::crc32(bytes.data() + at, c.size);
        std::memcpy(d + 4 + k * stride, &c, sizeof(c));
        at += c.size;
    }
    const uint32_t crc = detail::crc32(d, directory - 4);
    std::memcpy(d + directory - 4, &crc, 4);
}

void resealHeader(std::vector<uint8_t>& bytes, format::Header h)
{
    std::memcpy(bytes.data(), &h, sizeof(h));
    resealTable(bytes);
}

} // namespace

TEST_CASE("asset: a prefix gets its smooth level even where the whole asset's would pass the format's limits")
{
    // fandisk's asset (130 base triangles, 4 levels) declared with 9: 130 * 4^10 triangles would
    // pass format::kMaxTriangles, so the whole asset has no smooth level, but a prefix's is one of
    // its own declared levels. Levels 5-9 are filler that no prefix below reaches. (A fix: the
    // prefixes of such an asset had no smooth level either.)
    CookOptions options;
    options.decimate.target_ratio = 0.01;
    const std::vector<uint8_t> bytes = cookAsset(readMesh(test::fandiskPath()), options);
    format::Header h = headerOf(bytes);
    const uint32_t levels = h.level_count, declared = 9;
    REQUIRE(levels == 4);
    REQUIRE((uint64_t(h.base_triangle_count) << (2 * declared)) <= format::kMaxTriangles);
    REQUIRE((uint64_t(h.base_triangle_count) << (2 * (declared + 1))) > format::kMaxTriangles);
    std::vector<format::SectionEntry> table;
    for (uint32_t s = 0; s <= levels; ++s)
        table.push_back(sectionOf(bytes, s));
    const size_t table_bytes = format::tableBytes(levels, h.flags);
    std::vector<uint8_t> steps(bytes.begin() + long(sizeof(format::Header) + (levels + 1) * 12),
                               bytes.begin() + long(sizeof(format::Header) + table_bytes));
    steps.resize((h.flags & format::kFlagLevelSteps) ? declared : 0, 0); // the filler on the finest step
    std::vector<uint8_t> out(sizeof(format::Header) + format::tableBytes(declared, h.flags));
    std::vector<format::SectionEntry> entries;
    uint64_t edges = h.base_edge_count, faces = h.base_triangle_count;
    for (uint32_t s = 0; s <= declared; ++s)
    {
        format::SectionEntry e{uint32_t(out.size()), 0, 0};
        if (s <= levels)
        {
            e.size = table[s].size;
            e.crc = table[s].crc;
            out.insert(out.end(), bytes.begin() + long(table[s].offset),
                       bytes.begin() + long(table[s].offset + table[s].size));
        }
        else
        {
            // As few bytes as its vertices (level s - 1's edges) allow: 1,024 to a byte.
            std::vector<uint8_t> filler(size_t(edges / 1024 + 1), 0x55);
            e.size = uint32_t(filler.size());
            e.crc = detail::crc32(filler.data(), filler.size());
            out.insert(out.end(), filler.begin(), filler.end());
        }
        entries.push_back(e);
        if (s >= 1)
        {
            edges = 2 * edges + 3 * faces; // level s's edges, from level s - 1's
            faces *= 4;
        }
    }
    std::memcpy(out.data() + sizeof(format::Header), entries.data(), entries.size() * 12);
    if (!steps.empty())
        std::memcpy(out.data() + sizeof(format::Header) + entries.size() * 12, steps.data(), steps.size());
    h.level_count = uint8_t(declared);
    h.file_size = uint32_t(out.size());
    resealHeader(out, h);
    AssetInfo peeked{};
    REQUIRE(peekAsset(out.data(), out.size(), &peeked, nullptr) == Status::ok);
    REQUIRE(peeked.level_count == declared);
    for (const uint32_t flags : {uint32_t(kLoadPrefix | kLoadSmoothLevel),
                                 uint32_t(kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel)})
    {
        CAPTURE(flags);
        const size_t size = size_t(levelPrefixBytes(out.data(), out.size(), levels));
        AssetPointer redeclared = load(out, size, flags), original = load(bytes, bytes.size(), flags);
        REQUIRE(redeclared);
        REQUIRE(original);
        const AssetInfo a = getAssetInfo(redeclared.get());
        CHECK(a.levels_complete == levels);
        // Levels 0-4 and level 5 at its predictions (with kLoadPartialLevels, level 5 is the partial
        // level, and the smooth one is level 6).
        REQUIRE(a.levels_loaded == levels + ((flags & kLoadPartialLevels) ? 2u : 1u));
        // The whole original has its smooth level at 5 too: the same positions.
        const size_t common = levelVertexCount(original.get(), levels + 1);
        REQUIRE(getAssetInfo(original.get()).levels_loaded == levels + 1);
        CHECK(std::memcmp(assetPositions(redeclared.get()), assetPositions(original.get()), common * 12) == 0);
    }
}

TEST_CASE("asset: the range coder's streams decode back, end in the fewest bytes that do, and a short one "
          "overruns")
{
    // Skewed and even bits through adaptive models, and direct bits, for many lengths: each
    // stream decodes to what was coded and is read to its end (its flush's zeros left out, at most
    // 4); without its last byte it no longer decodes the same.
    std::mt19937 rng(3);
    for (size_t n :
         {size_t(0), size_t(1), size_t(2), size_t(3), size_t(7), size_t(31), size_t(200), size_t(5000)})
        for (int skew : {0, 1, 2})
        {
            CAPTURE(n);
            CAPTURE(skew);
            std::vector<uint32_t> bits(n), direct(n);
            std::bernoulli_distribution coin(skew == 0 ? 0.5 : skew == 1 ? 0.1 : 0.002);
            for (size_t i = 0; i < n; ++i)
            {
                bits[i] = coin(rng) ? 1u : 0u;
                direct[i] = uint32_t(rng() & 0x1F);
            }
            std::vector<uint8_t> stream = {0xAB}; // a byte before: the stream's own start counts
            {
                detail::RangeEncoder rc(stream);
                detail::BitModel model[2];
                for (size_t i = 0; i < n; ++i)
                {
                    rc.bit(model[i & 1], bits[i]);
                    if (skew == 0)
                        rc.direct(direct[i], 5);
                }
                rc.finish();
            }
            REQUIRE(stream.size() >= 2);
            if (n == 0)
                CHECK(stream.size() == 2); // one byte: the shortest stream

            auto decodes = [&](const uint8_t* data, size_t size)
            {
                detail::RangeDecoder rc(data, size);
                detail::BitModel model[2];
                bool same = true;
                for (size_t i = 0; i < n; ++i)
                {
                    same = same && rc.bit(model[i & 1]) == bits[i];
                    if (skew == 0)
                        same = same && rc.direct(5) == direct[i];
                }
                return same && rc.exhausted();
            };
            CHECK(decodes(stream.data() + 1, stream.size() - 1));
            if (stream.size() > 2)
                CHECK(!decodes(stream.data() + 1, stream.size() - 2));
        }
    // Direct bits alone cost their count: a stream of b of them takes ceil(b / 8) bytes and at most
    // one more (version 3's flush wrote 4 more).
    for (int b : {1, 8, 9, 24, 100, 1001})
    {
        CAPTURE(b);
        std::vector<uint8_t> stream;
        detail::RangeEncoder rc(stream);
        for (int i = 0; i < b; ++i)
            rc.direct(uint32_t(rng() & 1), 1);
        rc.finish();
        CHECK(stream.size() <= size_t((b + 7) / 8 + 1));
    }
    // A stream that stops long before its symbols do: past 4 zeros read beyond it, an overrun.
    std::vector<uint8_t> stream;
    {
        detail::RangeEncoder rc(stream);
        rc.direct(0x2A5, 10);
        rc.finish();
    }
    detail::RangeDecoder rc(stream.data(), stream.size());
    CHECK(rc.direct(10) == 0x2A5u);
    for (int i = 0; i < 100; ++i)
        rc.direct(8);
    CHECK(rc.overrun());
    CHECK(!rc.exhausted());
}

TEST_CASE("asset: the runtime rebuilds every vertex exactly where the cooker put it")
{
    CookOptions options;
    options.decimate.target_triangles = 40;
    options.decimate.target_ratio = 0.0;
    options.always_coarse_steps = true;
    RegularMesh regular;
    CookReport report;
    const std::vector<uint8_t> bytes = cookAsset(test::icosphere(3), options, &report, &regular);
    REQUIRE(report.levels == 3);
    AssetPointer asset = load(bytes, bytes.size(), 0);
    REQUIRE(asset);
    const AssetInfo info = getAssetInfo(asset.get());
    CHECK(info.level_count == 3);
    CHECK(info.levels_loaded == 3);
    CHECK(info.file_size == bytes.size());
    REQUIRE(levelVertexCount(asset.get(), 3) == regular.positions.size());
    // Bit for bit: the closed loop means the cooker measured what the runtime shows.
    CHECK(std::memcmp(assetPositions(asset.get()), regular.positions.data(), regular.positions.size() * 12) ==
          0);
    for (uint32_t j = 0; j <= 3; ++j)
    {
        CAPTURE(j);
        CHECK(levelTriangleCount(asset.get(), j) == 40u << (2 * j));
        const Mesh m = levelMesh(asset.get(), j);
        CHECK(m.indices == regular.mesh(j).indices);
        const MeshReport r = analyzeMesh(m);
        CHECK(r.isClosed());
        CHECK(r.isManifold());
        CHECK(r.isConsistentlyOriented());
        LevelInfo l;
        REQUIRE(getLevelInfo(asset.get(), j, &l));
        CHECK(l.prefix_bytes == levelPrefixBytes(bytes.data(), bytes.size(), j));
        CHECK(l.section_bytes == report.section_bytes[j]);
        // Each level's coefficients on its own step, the coarse ones' larger.
        if (j > 0)
        {
            CHECK(l.coefficient_step == float(report.level_steps[j - 1]));
            CHECK(l.coefficient_step == regular.levels[j - 1].step);
        }
    }
    CHECK(report.level_steps[0] > report.level_steps[2]);
    CHECK(float(report.level_steps[2]) == info.coefficient_step);
    // Error bounds: zero on the base, never growing towards the vertices that depend on a vertex,
    // and at least each vertex's own displacement from its edge's midpoint.
    const float* bounds = vertexErrorBounds(asset.get());
    for (uint32_t v = 0; v < info.base_vertex_count; ++v)
        CHECK(bounds[v] == 0.0f);
    for (uint32_t j = 1; j <= 3; ++j)
    {
        const RegularLevel& level = regular.levels[j - 1];
        const uint32_t first = uint32_t(regular.vertexCount(j - 1));
        for (size_t i = 0; i < level.edges.size(); ++i)
        {
            const glm::vec3 mid =
                (regular.positions[level.edges[i][0]] + regular.positions[level.edges[i][1]]) * 0.5f;
            CHECK(bounds[first + i] >= glm::length(regular.positions[first + i] - mid));
            for (uint32_t end : level.edges[i])
                if (end >= regular.vertexCount(0))
                    CHECK(bounds[end] >= bounds[first + i]);
        }
    }
    // ... and never from a vertex to one it needs: the edge vertices of its faces' parents.
    size_t checked = 0;
    for (uint32_t j = 2; j <= 3; ++j)
    {
        const detail::Level& coarse = regular.topology[j - 1];
        const detail::Level& parent = regular.topology[j - 2];
        for (size_t e = 0; e < coarse.edges.size(); ++e)
            for (uint32_t face : coarse.edges[e].face)
                if (face != detail::kNone)
                    for (int k = 0; k < 3; ++k)
                    {
                        const uint32_t needed =
                            coarse.first_vertex + parent.face_edges[size_t(face >> 2) * 3 + size_t(k)];
                        CHECK(bounds[needed] >= bounds[coarse.vertex_count + e]);
                        ++checked;
                    }
    }
    CHECK(checked > 0);
}

TEST_CASE("asset: cooking is deterministic")
{
    CookOptions options;
    options.decimate.target_ratio = 0.02;
    const Mesh fandisk = readMesh(test::fandiskPath());
    CHECK(cookAsset(fandisk, options) == cookAsset(fandisk, options));
    CHECK(smallAsset() == cookSmallAsset());
    // Whatever the decimation's threads: with its regional rounds forced on (a large mesh's path),
    // the halves, the plans ahead and the cover sets' parts split the work otherwise.
    options.decimate.regional_min_vertices = 0;
    options.decimate.threads = 1;
    const std::vector<uint8_t> one = cookAsset(fandisk, options);
    for (unsigned threads : {2u, 8u})
    {
        CAPTURE(threads);
        options.decimate.threads = threads;
        CHECK(cookAsset(fandisk, options) == one);
    }
}

TEST_CASE("asset: the smallest prediction is whichever of the two cooks smaller, byte for byte")
{
    // fandisk: at a 1 % base the butterfly codes smaller, at 3 % the midpoint (docs/benchmarks.md).
    const Mesh fandisk = readMesh(test::fandiskPath());
    for (double ratio : {0.01, 0.03})
    {
        CAPTURE(ratio);
        CookOptions options;
        options.decimate.target_ratio = ratio;
        options.regular.prediction = Prediction::Butterfly;
        const std::vector<uint8_t> butterfly = cookAsset(fandisk, options);
        options.regular.prediction = Prediction::Midpoint;
        const std::vector<uint8_t> midpoint = cookAsset(fandisk, options);
        options.smallest_prediction = true;
        CookReport report;
        RegularMesh regular;
        const std::vector<uint8_t> smallest = cookAsset(fandisk, options, &report, &regular);
        const bool butterfly_smaller = butterfly.size() <= midpoint.size();
        CHECK(smallest == (butterfly_smaller ? butterfly : midpoint));
        CHECK(report.prediction == (butterfly_smaller ? Prediction::Butterfly : Prediction::Midpoint));
        CHECK(report.other_prediction_bytes == (butterfly_smaller ? midpoint.size() : butterfly.size()));
        CHECK(report.total_bytes == smallest.size());
        // The regular mesh handed back is the kept one: the runtime rebuilds it bit for bit.
        AssetPointer asset = load(smallest, smallest.size(), 0);
        REQUIRE(asset);
        const uint32_t finest = getAssetInfo(asset.get()).levels_loaded;
        REQUIRE(levelVertexCount(asset.get(), finest) == regular.positions.size());
        CHECK(std::memcmp(assetPositions(asset.get()), regular.positions.data(),
                          regular.positions.size() * 12) == 0);
        MESSAGE("fandisk at " << ratio << ": butterfly " << butterfly.size() << " B, midpoint "
                              << midpoint.size() << " B");
    }
}

TEST_CASE("asset: every truncation is refused, and every level prefix loads as a coarser asset")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    const format::Header h = headerOf(bytes);
    const uint64_t base_end = levelPrefixBytes(bytes.data(), bytes.size(), 0);
    MESSAGE("small asset: " << bytes.size() << " bytes, base section ends at " << base_end);
    for (size_t size = 0; size < bytes.size(); ++size)
    {
        CAPTURE(size);
        REQUIRE(loadStatus(bytes, size) == Status::truncated);
        Status s;
        AssetPointer prefix = load(bytes, size, kLoadPrefix, &s);
        if (size < base_end)
            REQUIRE(s == Status::truncated);
        else
        {
            REQUIRE(s == Status::ok);
            uint32_t complete = 0;
            while (complete < h.level_count &&
                   levelPrefixBytes(bytes.data(), bytes.size(), complete + 1) <= size)
                ++complete;
            REQUIRE(getAssetInfo(prefix.get()).levels_loaded == complete);
        }
    }
    CHECK(loadStatus(bytes, bytes.size()) == Status::ok);
}

TEST_CASE("asset: a streamed asset equals one loaded whole")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    AssetPointer whole = load(bytes, bytes.size(), 0);
    AssetPointer streamed = load(bytes, levelPrefixBytes(bytes.data(), bytes.size(), 0), kLoadPrefix);
    REQUIRE(streamed);
    CHECK(getAssetInfo(streamed.get()).levels_loaded == 0);
    for (size_t size = levelPrefixBytes(bytes.data(), bytes.size(), 0); size <= bytes.size(); size += 97)
        REQUIRE(streamAsset(streamed.get(), bytes.data(), size, nullptr) == Status::ok);
    REQUIRE(streamAsset(streamed.get(), bytes.data(), bytes.size(), nullptr) == Status::ok);
    const uint32_t levels = getAssetInfo(whole.get()).level_count;
    REQUIRE(getAssetInfo(streamed.get()).levels_loaded == levels);
    const size_t vertices = levelVertexCount(whole.get(), levels);
    CHECK(std::memcmp(assetPositions(whole.get()), assetPositions(streamed.get()), vertices * 12) == 0);
    CHECK(std::memcmp(vertexErrorBounds(whole.get()), vertexErrorBounds(streamed.get()), vertices * 4) == 0);
    // Bytes of another asset are refused.
    std::vector<uint8_t> other = bytes;
    other[10] ^= 1;
    CHECK(streamAsset(streamed.get(), other.data(), other.size(), nullptr) == Status::invalid_argument);
}

TEST_CASE("asset: near the coordinate limit, a streamed asset still equals one loaded whole, or fails alike")
{
    // Fandisk's grid moved and scaled so that its lowest corner sits at -frac * kMaxCoordinate: the
    // levels' predictions are then checked before they are placed again (the levels within half
    // the limit are placed in one pass), and at 0.99999 some land past it. At every prefix point, a
    // stream call must give what a fresh load of that prefix gives. One step for every level: then
    // some of fandisk's prefixes place vertices 1.5e-5 of the grid below its box (with the default
    // coarser steps on levels 1 and 2, 2e-8 at most, less than a float's step at 1e18).
    CookOptions options;
    options.regular.coarse_step_growth = 1.0;
    const std::vector<uint8_t> cooked = cookAsset(readMesh(test::fandiskPath()), options);
    const uint32_t flags = kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel;
    for (double frac : {0.9, 0.99999})
    {
        CAPTURE(frac);
        std::vector<uint8_t> bytes = cooked;
        format::Header h = headerOf(bytes);
        const float scale =
            float(format::kMaxCoordinate / (double((1u << h.position_bits) - 1) * h.position_step));
        for (int k = 0; k < 3; ++k)
        {
            h.bounds_max[k] =
                (h.bounds_max[k] - h.bounds_min[k]) * scale - float(format::kMaxCoordinate * frac);
            h.bounds_min[k] = float(-format::kMaxCoordinate * frac);
        }
        h.position_step *= scale;
        h.coefficient_step *= scale;
        resealHeader(bytes, h);
        std::vector<uint64_t> points;
        for (uint32_t j = 0; j <= h.level_count; ++j)
        {
            const std::vector<uint64_t> ends = chunkEnds(bytes, j);
            points.insert(points.end(), ends.begin(), ends.end());
        }
        REQUIRE(points.size() > 8);
        AssetPointer streamed = load(bytes, size_t(points[0]), flags);
        REQUIRE(streamed);
        size_t refused = 0;
        for (size_t i = 1; i < points.size(); ++i)
        {
            CAPTURE(points[i]);
            Status fresh_status;
            const AssetPointer fresh = load(bytes, size_t(points[i]), flags, &fresh_status);
            CHECK(streamAsset(streamed.get(), bytes.data(), size_t(points[i]), nullptr) == fresh_status);
            refused += fresh_status != Status::ok;
            if (!fresh)
                continue;
            const AssetInfo a = getAssetInfo(fresh.get()), b = getAssetInfo(streamed.get());
            REQUIRE(a.levels_loaded == b.levels_loaded);
            const size_t vertices = levelVertexCount(fresh.get(), a.levels_loaded);
            CHECK(std::memcmp(assetPositions(fresh.get()), assetPositions(streamed.get()), vertices * 12) ==
                  0);
        }
        CHECK((refused > 0) == (frac > 0.99));
    }
}

TEST_CASE("asset: with partial levels a prefix draws the next level at its predictions, nearer the input")
{
    // The same bytes, one level finer: the level after the prefix at its predictions (zero
    // coefficients) is a better surface than the prefix's own finest level.
    const Mesh fandisk = readMesh(test::fandiskPath());
    const std::vector<uint8_t> bytes = cookAsset(fandisk, {});
    AssetPointer whole = load(bytes, bytes.size(), 0);
    REQUIRE(whole);
    const uint32_t levels = getAssetInfo(whole.get()).level_count;
    REQUIRE(levels >= 3);
    for (uint32_t j = 0; j < levels; ++j)
    {
        CAPTURE(j);
        const size_t size = size_t(levelPrefixBytes(bytes.data(), bytes.size(), j));
        AssetPointer plain = load(bytes, size, kLoadPrefix);
        AssetPointer partial = load(bytes, size, kLoadPrefix | kLoadPartialLevels);
        REQUIRE(plain);
        REQUIRE(partial);
        const AssetInfo info = getAssetInfo(partial.get());
        CHECK(info.levels_loaded == j + 1);
        CHECK(info.levels_complete == j);
        CHECK(getAssetInfo(plain.get()).levels_complete == j);
        LevelInfo predicted, coded;
        REQUIRE(getLevelInfo(partial.get(), j + 1, &predicted));
        REQUIRE(getLevelInfo(whole.get(), j + 1, &coded));
        CHECK(predicted.decoded_vertices == 0);
        CHECK(coded.decoded_vertices == coded.new_vertices);
        CHECK(predicted.new_vertices == coded.new_vertices);
        CHECK(predicted.prefix_bytes == size);
        CHECK(predicted.section_bytes == 0);
        // The levels the prefix holds are the whole asset's, bit for bit; the predicted one differs
        // where a coefficient is not zero (fandisk's flat sides have few).
        const size_t coarse = levelVertexCount(whole.get(), j), fine = levelVertexCount(whole.get(), j + 1);
        REQUIRE(levelVertexCount(partial.get(), j + 1) == fine);
        CHECK(std::memcmp(assetPositions(partial.get()), assetPositions(whole.get()), coarse * 12) == 0);
        size_t moved = 0;
        for (size_t v = coarse; v < fine; ++v)
            moved += std::memcmp(assetPositions(partial.get()) + v * 3, assetPositions(whole.get()) + v * 3,
                                 12) != 0;
        CHECK(moved > (fine - coarse) / 20);
        const DistanceReport before = compareMeshes(fandisk, levelMesh(plain.get(), j), {100000});
        const DistanceReport after = compareMeshes(fandisk, levelMesh(partial.get(), j + 1), {100000});
        MESSAGE("fandisk prefix of level " << j << " (" << size << " B): " << before.psnr() << " dB, "
                                           << after.psnr() << " dB with level " << j + 1 << " predicted");
        CHECK(after.rms < before.rms);
        // kLoadSmoothLevel adds one level more at its predictions: nearer still. Without
        // kLoadPartialLevels it is the level after the prefix, the same as the partial one here.
        AssetPointer smooth = load(bytes, size, kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel);
        AssetPointer next = load(bytes, size, kLoadPrefix | kLoadSmoothLevel);
        REQUIRE(smooth);
        REQUIRE(next);
        REQUIRE(getAssetInfo(smooth.get()).levels_loaded == j + 2);
        CHECK(getAssetInfo(smooth.get()).levels_complete == j);
        REQUIRE(getAssetInfo(next.get()).levels_loaded == j + 1);
        CHECK(std::memcmp(assetPositions(next.get()), assetPositions(partial.get()), fine * 12) == 0);
        CHECK(std::memcmp(assetPositions(smooth.get()), assetPositions(partial.get()), fine * 12) == 0);
        const DistanceReport further = compareMeshes(fandisk, levelMesh(smooth.get(), j + 2), {100000});
        MESSAGE("    " << further.psnr() << " dB with levels " << j + 1 << "-" << j + 2 << " predicted");
        CHECK(further.rms < after.rms);
    }
    // A whole asset has no partial level.
    AssetPointer full = load(bytes, bytes.size(), kLoadPrefix | kLoadPartialLevels);
    REQUIRE(full);
    CHECK(getAssetInfo(full.get()).levels_complete == levels);
    CHECK(getAssetInfo(full.get()).levels_loaded == levels);
}

TEST_CASE("asset: streamed with partial levels, the predicted level moves into place and ends as the whole")
{
    // With kLoadSmoothLevel, one level more at its predictions alone, placed again as the partial
    // level below it moves.
    for (const std::vector<uint8_t>* asset_bytes : {&smallAsset(), &chunkedAsset()})
        for (uint32_t flags : {0u, uint32_t(kLoadExactBounds), uint32_t(kLoadSmoothLevel),
                               uint32_t(kLoadSmoothLevel | kLoadExactBounds)})
        {
            const std::vector<uint8_t>& bytes = *asset_bytes;
            const uint32_t levels = headerOf(bytes).level_count;
            const uint32_t smooth = (flags & kLoadSmoothLevel) ? 1u : 0u;
            CAPTURE(bytes.size());
            CAPTURE(flags);
            AssetPointer whole = load(bytes, bytes.size(), flags);
            REQUIRE(getAssetInfo(whole.get()).levels_loaded == levels + smooth);
            const uint64_t base_end = levelPrefixBytes(bytes.data(), bytes.size(), 0);
            AssetPointer streamed = load(bytes, size_t(base_end), kLoadPrefix | kLoadPartialLevels | flags);
            REQUIRE(streamed);
            uint32_t revision = getAssetInfo(streamed.get()).revision, complete = 0, decoded = 0;
            size_t revisions = 0;
            for (size_t size = size_t(base_end); size <= bytes.size();
                 size = std::min(size + 29, bytes.size()))
            {
                CAPTURE(size);
                REQUIRE(streamAsset(streamed.get(), bytes.data(), size, nullptr) == Status::ok);
                uint32_t now = 0;
                while (now < levels && levelPrefixBytes(bytes.data(), bytes.size(), now + 1) <= size)
                    ++now;
                const AssetInfo info = getAssetInfo(streamed.get());
                REQUIRE(info.levels_complete == now);
                REQUIRE(info.levels_loaded == std::min(now + 1 + smooth, levels + smooth));
                LevelInfo l{};
                if (now < levels)
                    REQUIRE(getLevelInfo(streamed.get(), now + 1, &l));
                // The revision moves exactly when the decoded data does; every level's statistics
                // are those of a fresh load of the same bytes.
                CHECK((info.revision != revision) == (now != complete || l.decoded_vertices != decoded));
                AssetPointer fresh = load(bytes, size, kLoadPrefix | kLoadPartialLevels | flags);
                REQUIRE(getAssetInfo(fresh.get()).levels_loaded == info.levels_loaded);
                const size_t drawn = levelVertexCount(fresh.get(), info.levels_loaded);
                CHECK(std::memcmp(assetPositions(fresh.get()), assetPositions(streamed.get()), drawn * 12) ==
                      0);
                CHECK(std::memcmp(vertexErrorBounds(fresh.get()), vertexErrorBounds(streamed.get()),
                                  drawn * 4) == 0);
                for (uint32_t j = 0; j <= info.levels_loaded; ++j)
                {
                    LevelInfo x{}, y{};
                    getLevelInfo(streamed.get(), j, &x);
                    getLevelInfo(fresh.get(), j, &y);
                    CHECK(x.section_bytes == y.section_bytes);
                    CHECK(x.prefix_bytes == y.prefix_bytes);
                    CHECK(x.decoded_vertices == y.decoded_vertices);
                    CHECK(x.chunk_count == y.chunk_count);
                    CHECK(x.scalar_count == y.scalar_count);
                    CHECK(x.max_error_bound == y.max_error_bound);
                }
                revisions += info.revision != revision;
                revision = info.revision;
                complete = now;
                decoded = l.decoded_vertices;
                if (size == bytes.size())
                    break;
            }
            MESSAGE(revisions << " revisions over " << levels << " levels");
            // Fewer bytes than before is a caller mistake.
            ErrorInfo error;
            CHECK(streamAsset(streamed.get(), bytes.data(), bytes.size() - 1, &error) ==
                  Status::invalid_argument);
            CHECK(std::string(error.message).find("fewer than") != std::string::npos);
            const size_t vertices = levelVertexCount(whole.get(), levels + smooth);
            CHECK(std::memcmp(assetPositions(whole.get()), assetPositions(streamed.get()), vertices * 12) ==
                  0);
            CHECK(std::memcmp(assetNormals(whole.get()), assetNormals(streamed.get()), vertices * 12) == 0);
            CHECK(std::memcmp(vertexErrorBounds(whole.get()), vertexErrorBounds(streamed.get()),
                              vertices * 4) == 0);
        }
}

TEST_CASE(
    "asset: levels in chunks or in another order rebuild the same surfaces; each chunk is a prefix point")
{
    const Mesh fandisk = readMesh(test::fandiskPath());
    CookOptions single, chunked;
    single.max_chunks = 1;
    chunked.min_chunk_bytes = 64;
    chunked.max_chunks = 8;
    CookOptions in_edge_order = single;
    in_edge_order.ordered_levels = false;
    const std::vector<uint8_t> one = cookAsset(fandisk, single), many = cookAsset(fandisk, chunked),
                               plain = cookAsset(fandisk, in_edge_order);
    AssetPointer a = load(one, one.size(), 0), b = load(many, many.size(), 0),
                 c = load(plain, plain.size(), 0);
    REQUIRE(a);
    REQUIRE(b);
    REQUIRE(c);
    CHECK((headerOf(one).flags & format::kFlagOrderedLevels) != 0);
    CHECK((headerOf(plain).flags & format::kFlagOrderedLevels) == 0);
    const uint32_t levels = getAssetInfo(a.get()).level_count;
    const size_t vertices = levelVertexCount(a.get(), levels);
    CHECK(std::memcmp(assetPositions(a.get()), assetPositions(b.get()), vertices * 12) == 0);
    CHECK(std::memcmp(assetPositions(a.get()), assetPositions(c.get()), vertices * 12) == 0);
    CHECK(std::memcmp(vertexErrorBounds(a.get()), vertexErrorBounds(b.get()), vertices * 4) == 0);
    MESSAGE("fandisk: " << plain.size() << " bytes in edge order, " << one.size() << " ordered by the ends");
    MESSAGE("fandisk: " << one.size() << " bytes in single streams, " << many.size() << " in chunks");
    CHECK(many.size() > one.size());
    CHECK(many.size() < one.size() + levels * 120);
    for (uint32_t j = 1; j <= levels; ++j)
    {
        CAPTURE(j);
        CHECK(!isChunked(one, j));
        CHECK(isChunked(many, j));
        CHECK(chunkEnds(one, j) == std::vector<uint64_t>{levelPrefixBytes(one.data(), one.size(), j)});
        const std::vector<uint64_t> ends = chunkEnds(many, j);
        REQUIRE(ends.size() >= 2);
        CHECK(ends.back() == levelPrefixBytes(many.data(), many.size(), j));
        LevelInfo whole_info;
        REQUIRE(getLevelInfo(b.get(), j, &whole_info));
        CHECK(whole_info.chunk_count == ends.size());
        // The directory's ends rise to the level's vertices; the chunks grow through the level
        // (CookOptions::chunk_growth), so the first is the smallest.
        const std::vector<format::ChunkEntry> entries = chunkEntries(many, j);
        REQUIRE(entries.size() == ends.size());
        for (size_t k = 0; k < entries.size(); ++k)
            CHECK(entries[k].end > (k == 0 ? 0u : entries[k - 1].end));
        CHECK(entries.back().end == whole_info.new_vertices);
        CHECK(entries.front().size < entries.back().size);
        // Each chunk's prefix: every vertex of the level at its coded place (the whole asset's) or
        // at its prediction (the level-boundary prefix's); once in place it stays; and the first
        // chunk, which codes the edges whose ends moved most, brings more than its share of the
        // level's displacement (kFlagOrderedLevels).
        const size_t size0 = size_t(levelPrefixBytes(many.data(), many.size(), j - 1));
        AssetPointer predicted = load(many, size0, kLoadPrefix | kLoadPartialLevels);
        REQUIRE(predicted);
        const size_t first = levelVertexCount(b.get(), j - 1), end = levelVertexCount(b.get(), j);
        const size_t count = end - first;
        const float* coded = assetPositions(b.get());
        const float* guess = assetPositions(predicted.get());
        auto same = [](const float* x, const float* y, size_t v)
        {
            return std::memcmp(x + v * 3, y + v * 3, 12) == 0;
        };
        auto squared = [&](const float* x, size_t v)
        {
            const glm::vec3 d(x[v * 3] - guess[v * 3], x[v * 3 + 1] - guess[v * 3 + 1],
                              x[v * 3 + 2] - guess[v * 3 + 2]);
            return double(glm::dot(d, d));
        };
        double total = 0.0;
        for (size_t v = first; v < end; ++v)
            total += squared(coded, v);
        std::vector<uint8_t> in_place(count, 0);
        double first_rms = compareMeshes(fandisk, levelMesh(predicted.get(), j), {50000}).rms, last_rms = 0.0;
        for (uint32_t k = 0; k + 1 < ends.size(); ++k)
        {
            CAPTURE(k);
            AssetPointer part = load(many, size_t(ends[k]), kLoadPrefix | kLoadPartialLevels);
            REQUIRE(part);
            REQUIRE(getAssetInfo(part.get()).levels_complete == j - 1);
            REQUIRE(getAssetInfo(part.get()).levels_loaded == j);
            LevelInfo l;
            REQUIRE(getLevelInfo(part.get(), j, &l));
            const size_t decoded = entries[k].end;
            CHECK(l.decoded_vertices == decoded);
            CHECK(l.prefix_bytes == ends[k]);
            CHECK(l.chunk_count == ends.size());
            const float* p = assetPositions(part.get());
            CHECK(std::memcmp(p, coded, first * 12) == 0);
            size_t moved = 0, stayed = 0;
            double brought = 0.0;
            for (size_t v = first; v < end; ++v)
            {
                const bool at_coded = same(p, coded, v), at_guess = same(p, guess, v);
                REQUIRE((at_coded || at_guess));
                if (at_coded && !at_guess)
                {
                    ++moved;
                    brought += squared(p, v);
                    in_place[v - first] = 1;
                }
                else if (in_place[v - first])
                    ++stayed; // was in place after an earlier chunk and is not now
            }
            CHECK(stayed == 0);
            CHECK(moved <= decoded);
            if (k == 0 && j >= 2) // level 1's ends are all base vertices: no order to go by
            {
                MESSAGE("level " << j << ": its first chunk of " << ends.size() << ", " << decoded << " of "
                                 << count << " vertices, brings " << brought / total
                                 << " of the squared displacement");
                CHECK(brought / total > 1.5 * double(decoded) / double(count));
            }
            // One byte short of the chunk's end is the chunk before.
            AssetPointer shorter = load(many, size_t(ends[k]) - 1, kLoadPrefix | kLoadPartialLevels);
            REQUIRE(shorter);
            REQUIRE(getLevelInfo(shorter.get(), j, &l));
            CHECK(l.decoded_vertices == (k == 0 ? 0u : entries[k - 1].end));
            last_rms = compareMeshes(fandisk, levelMesh(part.get(), j), {50000}).rms;
        }
        CHECK(last_rms < first_rms);
    }
}

TEST_CASE(
    "asset: a base in two chunks is drawn from the first, and the second moves it to the whole asset's base")
{
    const Mesh input = readMesh(test::fandiskPath());
    const std::vector<uint8_t> bytes = cookAsset(input, CookOptions());
    const format::Header h = headerOf(bytes);
    REQUIRE(h.base_refinement_bits == 3); // the default's choice for fandisk (docs/benchmarks.md)
    uint64_t ends[2];
    REQUIRE(levelChunkPrefixBytes(bytes.data(), bytes.size(), 0, ends, 2) == 2);
    REQUIRE(ends[1] == levelPrefixBytes(bytes.data(), bytes.size(), 0));
    const AssetPointer whole = load(bytes, bytes.size(), 0);
    REQUIRE(whole);
    const uint32_t v0 = h.base_vertex_count;
    const float* fine = assetPositions(whole.get());

    // Every size from the directory to the end of the base: below the coarse chunk's end nothing
    // (truncated), from it on the coarse base and level 1 at its predictions; without
    // kLoadPartialLevels only the whole base section.
    const uint64_t directory = sectionOf(bytes, 0).offset + format::kBaseChunkDirectoryBytes;
    for (uint64_t size = directory - 1; size <= ends[1]; ++size)
    {
        CAPTURE(size);
        Status s;
        const AssetPointer part = load(bytes, size_t(size), kLoadPrefix | kLoadPartialLevels, &s);
        REQUIRE(s == (size < ends[0] ? Status::truncated : Status::ok));
        REQUIRE(loadStatus(bytes, size_t(size), kLoadPrefix) ==
                (size < ends[1] ? Status::truncated : Status::ok));
        if (!part)
            continue;
        LevelInfo base;
        REQUIRE(getLevelInfo(part.get(), 0, &base));
        CHECK(base.chunk_count == 2);
        CHECK(base.decoded_vertices == (size < ends[1] ? 0u : v0));
        CHECK(base.prefix_bytes == (size < ends[1] ? ends[0] : ends[1]));
        const AssetInfo info = getAssetInfo(part.get());
        CHECK(info.levels_loaded == 1);
        CHECK(info.levels_complete == 0);
        // Coarse: each coordinate within half a coarse cell of its fine place.
        const float* p = assetPositions(part.get());
        const float cell = float(1u << h.base_refinement_bits) * h.position_step;
        float farthest = 0.0f;
        for (size_t i = 0; i < size_t(v0) * 3; ++i)
            farthest = std::max(farthest, std::fabs(p[i] - fine[i]));
        if (size < ends[1])
            CHECK(farthest <= 0.5f * cell + 1e-6f);
        else
            CHECK(farthest == 0.0f);
    }

    // Streamed: the coarse base, then the rest of the base, then everything; each step equal to a
    // fresh load of the same bytes, and the revision moves at each.
    const AssetPointer coarse_alone = load(bytes, size_t(ends[0]), kLoadPrefix | kLoadPartialLevels);
    const AssetPointer refined_alone = load(bytes, size_t(ends[1]), kLoadPrefix | kLoadPartialLevels);
    AssetPointer streamed = load(bytes, size_t(ends[0]), kLoadPrefix | kLoadPartialLevels);
    REQUIRE((coarse_alone && refined_alone && streamed));
    const uint32_t level1 = uint32_t(levelVertexCount(streamed.get(), 1));
    uint32_t revision = getAssetInfo(streamed.get()).revision;
    REQUIRE(streamAsset(streamed.get(), bytes.data(), size_t(ends[1]), nullptr) == Status::ok);
    CHECK(getAssetInfo(streamed.get()).revision != revision);
    CHECK(std::memcmp(assetPositions(streamed.get()), assetPositions(refined_alone.get()),
                      size_t(level1) * 12) == 0);
    CHECK(std::memcmp(vertexErrorBounds(streamed.get()), vertexErrorBounds(refined_alone.get()),
                      level1 * 4) == 0);
    revision = getAssetInfo(streamed.get()).revision;
    REQUIRE(streamAsset(streamed.get(), bytes.data(), bytes.size(), nullptr) == Status::ok);
    CHECK(getAssetInfo(streamed.get()).revision != revision);
    const size_t all = levelVertexCount(whole.get(), h.level_count);
    CHECK(std::memcmp(assetPositions(streamed.get()), fine, all * 12) == 0);

    // The coarse base is about as close to the input as the fine one (the rule of
    // CookOptions::base_refinement_bits), both drawn with level 1 predicted.
    const double coarse_psnr = compareMeshes(input, levelMesh(coarse_alone.get(), 1), {100000}).psnr();
    const double fine_psnr = compareMeshes(input, levelMesh(refined_alone.get(), 1), {100000}).psnr();
    MESSAGE("fandisk: coarse base " << ends[0] << " B, " << coarse_psnr << " dB; refined " << ends[1]
                                    << " B, " << fine_psnr << " dB (level 1 predicted)");
    CHECK(coarse_psnr > fine_psnr - 0.2);
    CHECK(ends[1] - ends[0] > 60); // three bits of each of 67 x 3 coordinates come later

    // A damaged refinement chunk is refused and leaves the coarse base drawn.
    std::vector<uint8_t> damaged = bytes;
    damaged[size_t(ends[1]) - 3] ^= 0x20;
    AssetPointer hurt = load(damaged, size_t(ends[0]), kLoadPrefix | kLoadPartialLevels);
    REQUIRE(hurt);
    std::vector<float> before(assetPositions(hurt.get()), assetPositions(hurt.get()) + size_t(level1) * 3);
    ErrorInfo error;
    CHECK(streamAsset(hurt.get(), damaged.data(), size_t(ends[1]), &error) == Status::checksum_mismatch);
    CHECK(std::string(error.message).find("base section") != std::string::npos);
    CHECK(std::memcmp(assetPositions(hurt.get()), before.data(), before.size() * 4) == 0);
    LevelInfo base;
    REQUIRE(getLevelInfo(hurt.get(), 0, &base));
    CHECK(base.decoded_vertices == 0);

    // One chunk when asked, the same surfaces.
    CookOptions one;
    one.base_refinement_bits = 0;
    const std::vector<uint8_t> plain = cookAsset(input, one);
    CHECK(headerOf(plain).base_refinement_bits == 0);
    CHECK(levelChunkPrefixBytes(plain.data(), plain.size(), 0, ends, 2) == 1);
    const AssetPointer plain_asset = load(plain, plain.size(), 0);
    REQUIRE(plain_asset);
    CHECK(std::memcmp(assetPositions(plain_asset.get()), fine, all * 12) == 0);
    MESSAGE("fandisk: " << bytes.size() << " bytes with the base refined in a second chunk, " << plain.size()
                        << " in one");

    // A base directory must count 2 chunks: checked first, as a level's count is (a helper's
    // review: 3 with a stale directory CRC was checksum_mismatch, and levelChunkPrefixBytes listed
    // the 3 points of a resealed one that the loader refuses).
    {
        std::vector<uint8_t> b = bytes;
        const uint32_t three = 3;
        std::memcpy(b.data() + sectionOf(b, 0).offset, &three, 4);
        format::SectionEntry e = sectionOf(b, 0);
        e.crc = detail::crc32(b.data() + e.offset, e.size);
        std::memcpy(b.data() + sizeof(format::Header), &e, sizeof(e));
        resealTable(b);
        ErrorInfo refused;
        Asset* asset = nullptr;
        CHECK(loadAsset(b.data(), b.size(), 0, &asset, &refused) == Status::malformed);
        CHECK(std::string(refused.message).find("3 chunks, expected 2") != std::string::npos);
        CHECK(levelChunkPrefixBytes(b.data(), b.size(), 0, ends, 2) == 0);
    }

    // Refinement bits the header cannot have.
    for (uint8_t r : {uint8_t(format::kMaxRefinementBits + 1), uint8_t(h.position_bits)})
    {
        std::vector<uint8_t> b = bytes;
        format::Header bad = h;
        bad.base_refinement_bits = r;
        resealHeader(b, bad);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
    }
}

TEST_CASE(
    "asset: the smooth level of an asset without levels follows its base's coarse chunk, then its refinement")
{
    // An asset of the base alone (a cook of fandisk writes levels: this one keeps the header and
    // base section of a cook and drops its level), its base in two chunks. With kLoadPartialLevels
    // the coarse chunk draws the base at its cells' centres and the smooth level predicted from
    // there; the refinement moves both to the whole asset's places.
    CookOptions options;
    options.decimate.target_ratio = 0.02;
    options.regular.levels = 1;
    options.base_refinement_bits = 3;
    const std::vector<uint8_t> cooked = cookAsset(readMesh(test::fandiskPath()), options);
    format::Header h = headerOf(cooked);
    format::SectionEntry base = sectionOf(cooked, 0);
    h.level_count = 0;
    h.chunked_levels = 0;
    base.offset = sizeof(format::Header) + sizeof(format::SectionEntry);
    h.file_size = base.offset + base.size;
    std::vector<uint8_t> bytes(h.file_size);
    std::memcpy(bytes.data() + sizeof(format::Header), &base, sizeof(base));
    std::memcpy(bytes.data() + base.offset, cooked.data() + sectionOf(cooked, 0).offset, base.size);
    resealHeader(bytes, h);
    uint64_t ends[2];
    REQUIRE(levelChunkPrefixBytes(bytes.data(), bytes.size(), 0, ends, 2) == 2);
    const uint32_t flags = kLoadPrefix | kLoadPartialLevels | kLoadSmoothLevel;
    AssetPointer streamed = load(bytes, size_t(ends[0]), flags);
    REQUIRE(streamed);
    REQUIRE(getAssetInfo(streamed.get()).levels_loaded == 1);
    CHECK(getAssetInfo(streamed.get()).levels_complete == 0);
    const AssetPointer whole = load(bytes, bytes.size(), kLoadSmoothLevel);
    REQUIRE(whole);
    REQUIRE(getAssetInfo(whole.get()).levels_loaded == 1);
    const size_t base_vertices = levelVertexCount(whole.get(), 0),
                 vertices = levelVertexCount(whole.get(), 1);
    REQUIRE(levelVertexCount(streamed.get(), 1) == vertices);
    // Every vertex of the smooth level is away from the whole asset's before the refinement.
    const float* coarse = assetPositions(streamed.get());
    std::vector<float> before(coarse, coarse + vertices * 3);
    size_t away = 0;
    for (size_t v = base_vertices; v < vertices; ++v)
        away += std::memcmp(&before[v * 3], assetPositions(whole.get()) + v * 3, 12) != 0;
    CHECK(away > (vertices - base_vertices) / 2);
    REQUIRE(streamAsset(streamed.get(), bytes.data(), bytes.size(), nullptr) == Status::ok);
    CHECK(getAssetInfo(streamed.get()).levels_loaded == 1);
    CHECK(std::memcmp(assetPositions(streamed.get()), assetPositions(whole.get()), vertices * 12) == 0);
    CHECK(std::memcmp(vertexErrorBounds(streamed.get()), vertexErrorBounds(whole.get()), vertices * 4) == 0);
}

TEST_CASE("asset: a level's chunks grow by chunk_growth, none much under min_chunk_bytes")
{
    // The cuts follow the single stream's bytes, which the coder holds back by a few: a chunk may
    // come out a few bytes off its share, never a chunk of a byte or two (a reviewing helper's
    // finding, before the count also kept the smallest share).
    const Mesh fandisk = readMesh(test::fandiskPath());
    for (double growth : {1.0, 1.25, 4.0})
    {
        CAPTURE(growth);
        CookOptions options;
        options.max_chunks = format::kMaxChunks;
        options.min_chunk_bytes = 64;
        options.chunk_growth = growth;
        const std::vector<uint8_t> bytes = cookAsset(fandisk, options);
        const format::Header h = headerOf(bytes);
        uint32_t chunked = 0;
        for (uint32_t j = 1; j <= h.level_count; ++j)
        {
            if (!isChunked(bytes, j))
                continue;
            ++chunked;
            CAPTURE(j);
            const std::vector<format::ChunkEntry> e = chunkEntries(bytes, j);
            for (size_t k = 0; k < e.size(); ++k)
            {
                CAPTURE(k);
                CHECK(e[k].size >= options.min_chunk_bytes - 8);
                if (k > 0 && k + 1 < e.size()) // the last takes what is left
                    CHECK(double(e[k].size) >= growth * double(e[k - 1].size) - 12.0);
            }
        }
        CHECK(chunked >= 2);
    }
}

TEST_CASE("asset: every truncation of an asset in chunks loads the chunks it holds")
{
    const std::vector<uint8_t>& bytes = chunkedAsset();
    const uint32_t levels = headerOf(bytes).level_count;
    const uint64_t base_end = levelPrefixBytes(bytes.data(), bytes.size(), 0);
    for (uint32_t j = 1; j <= levels; ++j)
        REQUIRE(isChunked(bytes, j));
    for (size_t size = size_t(base_end); size < bytes.size(); ++size)
    {
        CAPTURE(size);
        REQUIRE(loadStatus(bytes, size) == Status::truncated);
        Status s;
        AssetPointer part = load(bytes, size, kLoadPrefix | kLoadPartialLevels, &s);
        REQUIRE(s == Status::ok);
        uint32_t complete = 0;
        while (complete < levels && levelPrefixBytes(bytes.data(), bytes.size(), complete + 1) <= size)
            ++complete;
        const AssetInfo info = getAssetInfo(part.get());
        REQUIRE(info.levels_complete == complete);
        REQUIRE(info.levels_loaded == complete + 1);
        const std::vector<uint64_t> ends = chunkEnds(bytes, complete + 1);
        const uint32_t held =
            uint32_t(std::count_if(ends.begin(), ends.end(), [&](uint64_t e) { return e <= size; }));
        LevelInfo l;
        REQUIRE(getLevelInfo(part.get(), complete + 1, &l));
        // The chunks held bring their vertices, up to the last one's end in the coding order.
        const std::vector<format::ChunkEntry> entries = chunkEntries(bytes, complete + 1);
        REQUIRE(entries.size() == ends.size());
        REQUIRE(entries.back().end == l.new_vertices);
        REQUIRE(l.decoded_vertices == (held == 0 ? 0u : entries[held - 1].end));
        // Without partial levels the chunks wait for their level.
        AssetPointer plain = load(bytes, size, kLoadPrefix);
        REQUIRE(getAssetInfo(plain.get()).levels_loaded == complete);
    }
}

TEST_CASE("asset: a damaged chunk or chunk directory is named, and a bad directory is malformed")
{
    const std::vector<uint8_t>& bytes = chunkedAsset();
    const format::SectionEntry level2 = sectionOf(bytes, 2);
    const std::vector<uint64_t> ends = chunkEnds(bytes, 2);
    uint32_t n;
    std::memcpy(&n, bytes.data() + level2.offset, 4);
    REQUIRE(n == ends.size());
    const size_t directory = format::chunkDirectoryBytes(n);
    ErrorInfo error;
    for (size_t i = size_t(level2.offset); i < size_t(level2.offset + level2.size); ++i)
    {
        CAPTURE(i);
        std::vector<uint8_t> damaged = bytes;
        damaged[i] ^= 0x5A;
        // Whole, the section's checksum; as a prefix that ends inside the level, the part's own.
        REQUIRE(loadStatus(damaged, damaged.size()) == Status::checksum_mismatch);
        const bool in_directory = i < level2.offset + directory;
        size_t k = 0;
        while (!in_directory && ends[k] <= i)
            ++k;
        const size_t size = in_directory ? size_t(level2.offset + directory) : size_t(ends[k]);
        if (size == size_t(ends.back()))
            continue; // the last chunk completes the level: the section's checksum, as above
        Asset* asset = nullptr;
        const Status s = loadAsset(damaged.data(), size, kLoadPrefix | kLoadPartialLevels, &asset, &error);
        destroyAsset(asset);
        // A damaged count byte may also make the count itself impossible, or move the directory.
        if (in_directory && i < level2.offset + 4 && s == Status::malformed)
            continue;
        REQUIRE(s == Status::checksum_mismatch);
        const std::string expected =
            in_directory ? "level 2 section: chunk directory checksum mismatch"
                         : "level 2 section: chunk " + std::to_string(k) + " checksum mismatch";
        REQUIRE(std::string(error.message) == expected);
        // Without partial levels nothing of level 2 is read yet.
        REQUIRE(loadStatus(damaged, size, kLoadPrefix) == Status::ok);
    }
    // Directories that no cooker writes, resealed so that only their content is off.
    auto reseal = [&](std::vector<uint8_t>& b, uint32_t count_written)
    {
        const size_t dir = format::chunkDirectoryBytes(count_written);
        const uint32_t crc = detail::crc32(b.data() + level2.offset, dir - 4);
        std::memcpy(b.data() + level2.offset + dir - 4, &crc, 4);
        format::SectionEntry e = level2;
        e.crc = detail::crc32(b.data() + level2.offset, size_t(level2.size));
        std::memcpy(b.data() + sizeof(format::Header) + 2 * sizeof(e), &e, sizeof(e));
        resealTable(b);
    };
    for (uint32_t count : {0u, 1u, format::kMaxChunks + 1, levelVertices(headerOf(bytes), 2) + 1})
    {
        CAPTURE(count);
        std::vector<uint8_t> b = bytes;
        std::memcpy(b.data() + level2.offset, &count, 4);
        format::SectionEntry e = level2;
        e.crc = detail::crc32(b.data() + level2.offset, size_t(level2.size));
        std::memcpy(b.data() + sizeof(format::Header) + 2 * sizeof(e), &e, sizeof(e));
        resealTable(b);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
        Asset* scratch = nullptr;
        loadAsset(b.data(), b.size(), 0, &scratch, &error);
        CHECK(std::string(error.message).find("chunks for") != std::string::npos);
    }
    {
        std::vector<uint8_t> b = bytes;
        format::ChunkEntry e;
        std::memcpy(&e, b.data() + level2.offset + 4, sizeof(e));
        e.size += 1;
        std::memcpy(b.data() + level2.offset + 4, &e, sizeof(e));
        reseal(b, n);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
        Asset* scratch = nullptr;
        loadAsset(b.data(), b.size(), 0, &scratch, &error);
        CHECK(std::string(error.message).find("do not add up") != std::string::npos);
    }
    {
        // A chunk of 0 bytes, the sizes still adding up (a helper's review: version 4's implied
        // zeros let one decode as a stream of a few items; every stream is at least a byte).
        std::vector<uint8_t> b = bytes;
        format::ChunkEntry first, second;
        std::memcpy(&first, b.data() + level2.offset + 4, sizeof(first));
        std::memcpy(&second, b.data() + level2.offset + 4 + sizeof(first), sizeof(second));
        second.size += first.size;
        first.size = 0;
        std::memcpy(b.data() + level2.offset + 4, &first, sizeof(first));
        std::memcpy(b.data() + level2.offset + 4 + sizeof(first), &second, sizeof(second));
        reseal(b, n);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
        Asset* scratch = nullptr;
        loadAsset(b.data(), b.size(), 0, &scratch, &error);
        CHECK(std::string(error.message).find("a chunk of 0 bytes") != std::string::npos);
    }
    // Chunk ends that do not rise by one vertex at least, or stop short of the level's vertices,
    // or pass them: each a chunk of no vertices or a place the level does not have.
    const uint32_t vertices = levelVertices(headerOf(bytes), 2);
    for (int edit = 0; edit < 4; ++edit)
    {
        CAPTURE(edit);
        std::vector<uint8_t> b = bytes;
        std::vector<format::ChunkEntry> e = chunkEntries(b, 2);
        if (edit == 0)
            e[1].end = e[0].end; // a chunk of no vertices
        else if (edit == 1)
            e[0].end = 0;
        else if (edit == 2)
            e.back().end = vertices - 1;
        else
            e.back().end = vertices + 1;
        std::memcpy(b.data() + level2.offset + 4, e.data(), e.size() * sizeof(format::ChunkEntry));
        reseal(b, n);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
        Asset* scratch = nullptr;
        loadAsset(b.data(), b.size(), 0, &scratch, &error);
        CHECK(std::string(error.message).find("chunk ends do not rise") != std::string::npos);
        // A prefix that ends in the level sees the same directory.
        CHECK(loadStatus(b, size_t(ends[0]), kLoadPrefix | kLoadPartialLevels) == Status::malformed);
    }
}

TEST_CASE("asset: a flipped byte anywhere gets a distinct error, trailing bytes too")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    const format::Header header = headerOf(bytes);
    const size_t table_end = sizeof(format::Header) + format::tableBytes(header.level_count, header.flags);
    // The part of the file a byte at i is in (0 the header, 1 the table, 2 + s section s) and how
    // a message names it.
    auto region = [&](size_t i) -> std::pair<size_t, std::string>
    {
        if (i < sizeof(format::Header))
            return {0, "header:"};
        if (i < table_end)
            return {1, "section table:"};
        for (uint32_t s = 0; s <= header.level_count; ++s)
        {
            const format::SectionEntry e = sectionOf(bytes, s);
            if (i >= e.offset && i < size_t(e.offset) + e.size)
                return {2 + s, s == 0 ? "base section" : "level " + std::to_string(s) + " section"};
        }
        FAIL("byte " << i << " lies in no section");
        return {0, ""};
    };
    std::vector<size_t> named(header.level_count + 3, 0); // bytes damaged per region
    for (size_t i = 0; i < bytes.size(); ++i)
    {
        std::vector<uint8_t> damaged = bytes;
        damaged[i] ^= 0xFF;
        CAPTURE(i);
        ErrorInfo error;
        Asset* asset = nullptr;
        const Status s = loadAsset(damaged.data(), damaged.size(), 0, &asset, &error);
        destroyAsset(asset);
        if (i < 4)
            REQUIRE(s == Status::bad_magic);
        else if (i < 6)
            REQUIRE(s == Status::unknown_version);
        else
        {
            REQUIRE(s == Status::checksum_mismatch);
            // The message names the header, the table or the section the byte is in.
            const auto [index, name] = region(i);
            const std::string message = error.message;
            CAPTURE(message);
            REQUIRE(message.compare(0, name.size(), name) == 0);
            ++named[index];
        }
    }
    for (size_t count : named)
        CHECK(count > 0); // every region was damaged somewhere
    std::vector<uint8_t> longer = bytes;
    longer.push_back(0);
    CHECK(loadStatus(longer, longer.size()) == Status::trailing_bytes);
    CHECK(loadStatus(longer, longer.size(), kLoadPrefix) == Status::trailing_bytes);

    ErrorInfo error;
    Asset* asset = nullptr;
    std::vector<uint8_t> future = bytes;
    future[4] = uint8_t(format::kVersionMajor + 1);
    CHECK(loadAsset(future.data(), future.size(), 0, &asset, &error) == Status::unknown_version);
    CHECK(std::string(error.message).find("version " + std::to_string(format::kVersionMajor + 1)) !=
          std::string::npos);
    std::vector<uint8_t> past = bytes; // version 2 had a larger header and coded bases otherwise
    past[4] = uint8_t(format::kVersionMajor - 1);
    CHECK(loadAsset(past.data(), past.size(), 0, &asset, &error) == Status::unknown_version);
    CHECK(loadAsset(nullptr, 0, 0, &asset, &error) == Status::invalid_argument);
    CHECK(loadAsset(bytes.data(), bytes.size(), 0, nullptr, &error) == Status::invalid_argument);
}

TEST_CASE("asset: a bad section entry is named by the field that is off")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    auto messageFor = [&](auto&& edit)
    {
        std::vector<uint8_t> b = bytes;
        format::SectionEntry e = sectionOf(b, 1);
        format::Header h = headerOf(b);
        edit(e, h);
        std::memcpy(b.data() + sizeof(format::Header) + sizeof(e), &e, sizeof(e));
        resealHeader(b, h);
        Asset* asset = nullptr;
        ErrorInfo error;
        CHECK(loadAsset(b.data(), b.size(), 0, &asset, &error) == Status::malformed);
        return std::string(error.message);
    };
    using E = format::SectionEntry;
    using H = format::Header;
    CHECK(messageFor([](E& e, H&) { e.offset += 8; }).find("section 1: starts at") != std::string::npos);
    CHECK(messageFor([](E& e, H&) { e.size = 0; }).find("section 1: 0 bytes, at least 1") !=
          std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.level_count = 99; }).find("99 levels, at most") != std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.chunked_levels = uint16_t(1u << h.level_count); })
              .find("chunked levels 0x") != std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.base_edge_count = h.base_triangle_count; }).find("triangles and") !=
          std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.reserved = 1; }).find("reserved") != std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.flags |= 0x100; }).find("unknown flags 0x") != std::string::npos);
    // Coordinates past +-1e18 would overflow squared distances and cross products (found by a
    // reviewing helper's fuzz: a resealed header with a huge step loaded with infinite bounds).
    CHECK(messageFor([](E&, H& h) { h.position_step = 1e17f; }).find("base position grid reaches past") !=
          std::string::npos);
    CHECK(messageFor([](E&, H& h) { h.coefficient_step = 1e30f; }).find("a vertex lands past") !=
          std::string::npos);
}

TEST_CASE("asset: coarse levels' steps come as codes after the table, under its checksum")
{
    // The rule: twice the growth's power of the levels below a level down to the finest but one,
    // at most twice the step, in eighths.
    const double growth = RegularMeshOptions().coarse_step_growth;
    CHECK(coarseStepCode(growth, 4, 1) == 8); // 2 times
    CHECK(coarseStepCode(growth, 4, 2) == 3); // 1.375 times
    CHECK(coarseStepCode(growth, 4, 3) == 0);
    CHECK(coarseStepCode(growth, 4, 4) == 0);
    CHECK(coarseStepCode(growth, 6, 1) == 8); // capped
    CHECK(coarseStepCode(growth, 2, 1) == 0);
    CHECK(coarseStepCode(1.0, 4, 1) == 0);
    CHECK(format::levelStep(0.5f, 8) == 1.0f);
    CHECK(format::levelStep(0.5f, 255) == 0.5f * 263.0f / 8.0f);
    CHECK(format::levelStep(3e38f, 0) == 3e38f); // no overflow on the way: code 0 is the step itself

    // The icosphere in 3 levels: level 1 on 1.375 times the others' step.
    const std::vector<uint8_t>& bytes = smallAsset();
    const format::Header h = headerOf(bytes);
    REQUIRE(h.level_count == 3);
    REQUIRE((h.flags & format::kFlagLevelSteps) != 0);
    const size_t codes = sizeof(format::Header) + 4 * sizeof(format::SectionEntry);
    CHECK(sectionOf(bytes, 0).offset == codes + 3);
    CHECK(bytes[codes] == 3);
    CHECK(bytes[codes + 1] == 0);
    CHECK(bytes[codes + 2] == 0);

    // One step for every level: no codes and no flag, the table as version 5.0 had it.
    CookOptions options;
    options.decimate.target_triangles = 40;
    options.decimate.target_ratio = 0.0;
    options.regular.coarse_step_growth = 1.0;
    const std::vector<uint8_t> flat = cookAsset(test::icosphere(3), options);
    CHECK((headerOf(flat).flags & format::kFlagLevelSteps) == 0);
    CHECK(sectionOf(flat, 0).offset == codes);
    AssetPointer flat_asset = load(flat, flat.size(), 0);
    REQUIRE(flat_asset);
    LevelInfo l;
    REQUIRE(getLevelInfo(flat_asset.get(), 1, &l));
    CHECK(l.coefficient_step == headerOf(flat).coefficient_step);

    // A damaged code is the table's checksum mismatch; resealed, the code is what level 1 is
    // placed with.
    std::vector<uint8_t> b = bytes;
    b[codes] = 9;
    CHECK(loadStatus(b, b.size()) == Status::checksum_mismatch);
    resealTable(b);
    AssetPointer other = load(b, b.size(), 0);
    AssetPointer original = load(bytes, bytes.size(), 0);
    REQUIRE(other);
    REQUIRE(original);
    REQUIRE(getLevelInfo(other.get(), 1, &l));
    CHECK(l.coefficient_step == format::levelStep(h.coefficient_step, 9));
    const size_t base_vertices = levelVertexCount(original.get(), 0);
    CHECK(std::memcmp(assetPositions(other.get()), assetPositions(original.get()), base_vertices * 12) == 0);
    CHECK(std::memcmp(assetPositions(other.get()) + base_vertices * 3,
                      assetPositions(original.get()) + base_vertices * 3,
                      (levelVertexCount(original.get(), 1) - base_vertices) * 12) != 0);

    // A code that a step near the float limit cannot take.
    b = bytes;
    format::Header huge = h;
    huge.coefficient_step = 3e38f;
    b[codes] = 255;
    resealHeader(b, huge);
    ErrorInfo error;
    Asset* asset = nullptr;
    CHECK(loadAsset(b.data(), b.size(), 0, &asset, &error) == Status::malformed);
    CHECK(std::string(error.message) == "level 1: its coefficient step overflows");
}

TEST_CASE("asset: counts the bytes cannot back are refused before anything is allocated")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    SUBCASE("a huge base mesh in a small section")
    {
        std::vector<uint8_t> b = bytes;
        format::Header h = headerOf(b);
        h.base_triangle_count = format::kMaxBaseTriangles;
        h.base_vertex_count = format::kMaxBaseTriangles / 2;
        h.base_edge_count = format::kMaxBaseTriangles / 2 * 3;
        resealHeader(b, h);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
    }
    SUBCASE("level counts that follow from a wrong count of base edges")
    {
        // Every level's count follows from the base's edges and triangles (the header's), and the
        // edges are only known for sure once the base section is decoded. The largest count the
        // header check allows must not size anything before that.
        std::vector<uint8_t> b = bytes;
        format::Header h = headerOf(b);
        h.base_edge_count = 3 * h.base_triangle_count;
        resealHeader(b, h);
        setAllocator([](size_t n) { return n > (size_t(1) << 20) ? nullptr : std::malloc(n); }, std::free);
        const Status s = loadStatus(b, levelPrefixBytes(bytes.data(), bytes.size(), 0), kLoadPrefix);
        setAllocator(nullptr, nullptr);
        CHECK(s == Status::malformed);
    }
    SUBCASE("made-up levels of a few bytes each after a real level 1")
    {
        // Every count follows from the real base and level 1, every checksum is right: only the
        // section sizes give the levels away, and they must do so before the levels' counts size
        // the asset (gigabytes at 10 levels). An allocator that refuses anything over 64 MB tells.
        const format::Header real = headerOf(bytes);
        constexpr uint32_t kLevels = 10;
        const uint8_t fake[5] = {};
        std::vector<format::SectionEntry> table;
        uint32_t offset = sizeof(format::Header) + (kLevels + 1) * sizeof(format::SectionEntry);
        for (uint32_t j = 0; j <= kLevels; ++j)
        {
            format::SectionEntry e = j <= 1 ? sectionOf(bytes, j) : format::SectionEntry{};
            if (j >= 2)
            {
                e.size = sizeof(fake);
                e.crc = detail::crc32(fake, sizeof(fake));
            }
            e.offset = offset;
            offset += e.size;
            table.push_back(e);
        }
        format::Header h = real;
        h.level_count = kLevels;
        h.chunked_levels = uint16_t(real.chunked_levels & 1u);
        h.flags &= uint16_t(~format::kFlagLevelSteps); // no step codes after this table
        h.file_size = offset;
        std::vector<uint8_t> b(sizeof(h) + table.size() * sizeof(format::SectionEntry));
        std::memcpy(b.data() + sizeof(h), table.data(), table.size() * sizeof(format::SectionEntry));
        for (uint32_t j = 0; j <= kLevels; ++j)
        {
            const format::SectionEntry e = sectionOf(bytes, std::min(j, 1u));
            if (j <= 1)
                b.insert(b.end(), bytes.begin() + long(e.offset), bytes.begin() + long(e.offset + e.size));
            else
                b.insert(b.end(), fake, fake + sizeof(fake));
        }
        resealHeader(b, h);
        setAllocator([](size_t n) { return n > (size_t(64) << 20) ? nullptr : std::malloc(n); }, std::free);
        ErrorInfo whole, base_only;
        Asset* asset = nullptr;
        loadAsset(b.data(), b.size(), 0, &asset, &whole);
        loadAsset(b.data(), size_t(table[0].offset + table[0].size), kLoadPrefix, &asset, &base_only);
        setAllocator(nullptr, nullptr);
        CHECK(whole.status == Status::malformed);
        CHECK(base_only.status == Status::malformed);
        // Refused by a section's size, not by anything else the made-up table gets wrong.
        CHECK(std::string(whole.message).find("cannot fit in 5 bytes") != std::string::npos);
        CHECK(std::string(base_only.message).find("cannot fit in 5 bytes") != std::string::npos);
    }
    SUBCASE("more levels than the format allows")
    {
        std::vector<uint8_t> b = bytes;
        format::Header h = headerOf(b);
        h.level_count = 40;
        resealHeader(b, h);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
    }
    SUBCASE("a header that declares the wrong count of base edges (and so of every level's vertices)")
    {
        std::vector<uint8_t> b = bytes;
        format::Header h = headerOf(b);
        h.base_edge_count += 1;
        resealHeader(b, h);
        ErrorInfo error;
        Asset* asset = nullptr;
        CHECK(loadAsset(b.data(), b.size(), 0, &asset, &error) == Status::malformed);
        CHECK(std::string(error.message).find("edges, the header says") != std::string::npos);
    }
    SUBCASE("sections that overlap or leave gaps")
    {
        std::vector<uint8_t> b = bytes;
        format::SectionEntry e = sectionOf(b, 1);
        e.offset -= 1;
        std::memcpy(b.data() + sizeof(format::Header) + sizeof(e), &e, sizeof(e));
        resealTable(b);
        CHECK(loadStatus(b, b.size()) == Status::malformed);
    }
    SUBCASE("a section whose stream was damaged and resealed")
    {
        // Damage the stream, then fix its CRC: the decoder itself must notice.
        size_t refused = 0, accepted = 0;
        for (uint32_t s = 0; s <= headerOf(bytes).level_count; ++s)
        {
            const format::SectionEntry e = sectionOf(bytes, s);
            for (uint64_t i = 0; i < e.size; i += 3)
            {
                std::vector<uint8_t> b = bytes;
                b[e.offset + i] ^= 0x5A;
                resealChunks(b, s);
                format::SectionEntry sealed = e;
                sealed.crc = detail::crc32(b.data() + e.offset, size_t(e.size));
                std::memcpy(b.data() + sizeof(format::Header) + s * sizeof(sealed), &sealed, sizeof(sealed));
                resealTable(b);
                const Status st = loadStatus(b, b.size());
                REQUIRE((st == Status::ok || st == Status::malformed));
                (st == Status::ok ? accepted : refused)++;
            }
        }
        MESSAGE("resealed damaged streams: " << refused << " refused as malformed, " << accepted
                                             << " decoded to some other mesh");
        CHECK(refused > 0);
    }
}

namespace
{
std::atomic<size_t> g_live{0}, g_calls{0};
void* countingAllocate(size_t n)
{
    ++g_live;
    ++g_calls;
    return std::malloc(n);
}
void countingFree(void* p)
{
    if (p)
        --g_live;
    std::free(p);
}
} // namespace

TEST_CASE("asset: a base section that declares far more than it holds allocates what it decodes")
{
    // The counts are within the format's 1,024 items per byte, but the stream holds 40 triangles:
    // decoding used to zero-fill arrays for every declared one first (200 MB for a 4 KB file, found
    // by a fuzz); refused by a hook that allows nothing over 1 MB, that was out_of_memory.
    CookOptions options;
    options.decimate.target_triangles = 40;
    options.decimate.target_ratio = 0.0;
    options.regular.levels = 1;
    std::vector<uint8_t> bytes = cookAsset(test::icosphere(3), options);
    REQUIRE(loadStatus(bytes, bytes.size()) == Status::ok);
    format::Header h = headerOf(bytes);
    format::SectionEntry base = sectionOf(bytes, 0);
    h.base_triangle_count = uint32_t(base.size * 1000);
    h.base_vertex_count = h.base_triangle_count / 2 + 2;
    h.base_edge_count = h.base_triangle_count / 2 * 3 + 3;
    resealHeader(bytes, h);
    REQUIRE(size_t(h.base_triangle_count) * 12 > (size_t(1) << 20));
    setAllocator([](size_t n) { return n > (size_t(1) << 20) ? nullptr : std::malloc(n); }, std::free);
    const Status s = loadStatus(bytes, bytes.size());
    setAllocator(nullptr, nullptr);
    CHECK(s == Status::malformed);
}

TEST_CASE("asset: every runtime allocation goes through the hook, and a failing hook is out_of_memory")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    setAllocator(countingAllocate, countingFree);
    {
        // The hook's calls are all there is: nothing through the global operator new (the hook
        // itself takes malloc).
        Asset* loaded = nullptr;
        Lod* lod = nullptr;
        size_t heap_calls = 0;
        {
            test::HeapCount heap;
            if (loadAsset(bytes.data(), bytes.size(), kLoadExactBounds, &loaded, nullptr) == Status::ok)
                createLod(loaded, &lod, nullptr);
            heap_calls = heap.calls();
        }
        AssetPointer asset(loaded);
        CHECK(asset);
        CHECK(lod);
        CHECK(g_calls > 0);
        CHECK(heap_calls == 0);
        destroyLod(lod);
    }
    CHECK(g_live == 0);
    setAllocator([](size_t) -> void* { return nullptr; }, [](void*) {});
    CHECK(loadStatus(bytes, bytes.size()) == Status::out_of_memory);
    setAllocator(nullptr, nullptr);
    CHECK(loadStatus(bytes, bytes.size()) == Status::ok);
}

TEST_CASE("asset: a stream that runs out of memory leaves the asset usable at the levels it had")
{
    const std::vector<uint8_t>& bytes = smallAsset();
    AssetPointer asset = load(bytes, levelPrefixBytes(bytes.data(), bytes.size(), 1), kLoadPrefix);
    REQUIRE(asset);
    Lod* lod = nullptr;
    REQUIRE(createLod(asset.get(), &lod, nullptr) == Status::ok);
    setAllocator([](size_t) -> void* { return nullptr; }, [](void* p) { ::operator delete(p); });
    ErrorInfo error;
    const Status s = streamAsset(asset.get(), bytes.data(), bytes.size(), &error);
    setAllocator(nullptr, nullptr);
    CHECK(s == Status::out_of_memory);
    REQUIRE(getAssetInfo(asset.get()).levels_loaded == 1);
    // Everything the LOD reads still matches the levels loaded.
    selectByTriangles(lod, lodTriangleBound(asset.get()));
    std::vector<uint32_t> indices(lodTriangleBound(asset.get()) * 3);
    CHECK(emitTriangles(lod, indices.data()) == levelTriangleCount(asset.get(), 1));
    // And the stream picks up where it stopped once memory is back.
    CHECK(streamAsset(asset.get(), bytes.data(), bytes.size(), nullptr) == Status::ok);
    CHECK(getAssetInfo(asset.get()).levels_loaded == 3);
    destroyLod(lod);
}

std::atomic<size_t> g_allowed{0};
void* allocateSome(size_t n)
{
    if (g_allowed == 0)
        return nullptr;
    --g_allowed;
    return std::malloc(n);
}

TEST_CASE("asset: memory that runs out at any allocation of a stream leaves a consistent asset")
{
    // Streaming from the base to the whole, the hook failing after k allocations for every k: the
    // levels decoded before the failure keep their derived data, and a second stream completes.
    const std::vector<uint8_t>& bytes = smallAsset();
    AssetPointer whole = load(bytes, bytes.size(), 0);
    const uint32_t levels = getAssetInfo(whole.get()).level_count;
    const size_t vertices = levelVertexCount(whole.get(), levels);
    const size_t base_end = size_t(levelPrefixBytes(bytes.data(), bytes.size(), 0));
    uint64_t base_ends[2];
    REQUIRE(levelChunkPrefixBytes(bytes.data(), bytes.size(), 0, base_ends, 2) == 2); // coarse first
    // From the base, without and with partial levels; and from the base's coarse chunk, whose
    // refinement moves the base and the predicted level 1. With the smooth level too, predicted
    // from the level below it, which moves.
    const uint32_t partial_flag = kLoadPartialLevels, smooth_flag = kLoadSmoothLevel;
    const std::pair<size_t, uint32_t> starts[] = {{base_end, 0u},
                                                  {base_end, partial_flag},
                                                  {size_t(base_ends[0]), partial_flag},
                                                  {base_end, smooth_flag},
                                                  {base_end, partial_flag | smooth_flag},
                                                  {size_t(base_ends[0]), partial_flag | smooth_flag}};
    const size_t all = levelVertexCount(load(bytes, bytes.size(), kLoadSmoothLevel).get(), levels + 1);
    for (const auto& [start, partial] : starts)
    {
        size_t failures = 0;
        for (size_t k = 0; k < 400; ++k)
        {
            CAPTURE(start);
            CAPTURE(partial);
            CAPTURE(k);
            AssetPointer asset = load(bytes, start, kLoadPrefix | partial);
            REQUIRE(asset);
            g_allowed = k;
            setAllocator(allocateSome, std::free);
            const Status s = streamAsset(asset.get(), bytes.data(), bytes.size(), nullptr);
            setAllocator(nullptr, nullptr);
            const AssetInfo info = getAssetInfo(asset.get());
            if (s == Status::ok)
            {
                REQUIRE(info.levels_complete == levels);
                break;
            }
            ++failures;
            REQUIRE(s == Status::out_of_memory);
            // Bounds of every loaded vertex, from the levels it has.
            LevelInfo l;
            for (uint32_t j = 1; j <= info.levels_loaded; ++j)
            {
                REQUIRE(getLevelInfo(asset.get(), j, &l));
                REQUIRE(l.max_error_bound > 0.0f);
            }
            LevelInfo base;
            REQUIRE(getLevelInfo(asset.get(), 0, &base));
            const size_t held =
                base.decoded_vertices == 0
                    ? size_t(base_ends[0])
                    : size_t(levelPrefixBytes(bytes.data(), bytes.size(), info.levels_complete));
            // The levels past the data it drew: the partial one, the smooth one, or both.
            const uint32_t extra = info.levels_loaded - info.levels_complete;
            const uint32_t past = extra == 2   ? partial_flag | smooth_flag
                                  : extra == 0 ? 0u
                                  : (partial & partial_flag) && info.levels_complete < levels ? partial_flag
                                                                                              : smooth_flag;
            AssetPointer expected = load(bytes, held, kLoadPrefix | past);
            REQUIRE(getAssetInfo(expected.get()).levels_loaded == info.levels_loaded);
            const size_t loaded = levelVertexCount(asset.get(), info.levels_loaded);
            CHECK(std::memcmp(assetPositions(asset.get()), assetPositions(expected.get()), loaded * 12) == 0);
            CHECK(std::memcmp(vertexErrorBounds(asset.get()), vertexErrorBounds(expected.get()),
                              loaded * 4) == 0);
            REQUIRE(streamAsset(asset.get(), bytes.data(), bytes.size(), nullptr) == Status::ok);
            const AssetPointer final_expected = load(bytes, bytes.size(), partial & smooth_flag);
            const size_t final_vertices = (partial & smooth_flag) ? all : vertices;
            REQUIRE(getAssetInfo(asset.get()).levels_loaded ==
                    getAssetInfo(final_expected.get()).levels_loaded);
            CHECK(std::memcmp(assetPositions(asset.get()), assetPositions(final_expected.get()),
                              final_vertices * 12) == 0);
            CHECK(std::memcmp(vertexErrorBounds(asset.get()), vertexErrorBounds(final_expected.get()),
                              final_vertices * 4) == 0);
        }
        MESSAGE("a stream of " << levels << " levels failed at " << failures << " allocations");
        CHECK(failures > 3);
    }
}

TEST_CASE("asset: the bunny's finest level is within 2^-11 of the diagonal (RMS)")
{
    const Mesh bunny = readMesh(test::bunnyPath());
    CookReport report;
    const std::vector<uint8_t> bytes = cookAsset(bunny, {}, &report);
    AssetPointer asset = load(bytes, bytes.size(), 0);
    REQUIRE(asset);
    const uint32_t levels = getAssetInfo(asset.get()).level_count;
    const DistanceReport r = compareMeshes(bunny, levelMesh(asset.get(), levels), {300000});
    MESSAGE("bunny: " << bytes.size() << " bytes, finest level RMS " << r.relative(r.rms)
                      << " of the diagonal, " << r.psnr() << " dB, " << report.scalar_fraction * 100
                      << "% scalar coefficients");
    CHECK(r.relative(r.rms) < 1.0 / 2048.0);
    CHECK(report.scalar_fraction > 0.9);
    // Within the fidelity target at the base asked for: no growth.
    CHECK(report.base_tries.size() == 1);
    CHECK(report.finest_rms <= report.fidelity_target);
    // Its coarse levels on coarser steps (their bytes come first in every prefix), for about the
    // bytes of a cook on one step: kept.
    CHECK(report.coarse_steps);
    CHECK(report.level_steps[0] == 2.0 * report.coefficient_step);
    CHECK(double(bytes.size()) <= 1.01 * double(report.one_step_bytes));
}

namespace
{
// Cooks `input` and measures the asset's finest level, as the runtime rebuilds it, against it
// (200,000 samples a side).
DistanceReport cookAndCompare(const Mesh& input, const CookOptions& options, CookReport& report)
{
    const std::vector<uint8_t> bytes = cookAsset(input, options, &report);
    AssetPointer asset = load(bytes, bytes.size(), 0);
    REQUIRE(asset);
    return compareMeshes(input, levelMesh(asset.get(), uint32_t(report.levels)), {200000});
}
} // namespace

TEST_CASE("asset: the base grows until the finest level follows the input")
{
    // The camel's thin legs: at 1 % of its triangles (368 base triangles) the finest level is about
    // a hundredth of the diagonal from the input, and the base grows until it is within 2^-11.
    const Mesh camel = readMesh(test::camelPath());
    CookReport report;
    const DistanceReport r = cookAndCompare(camel, CookOptions(), report);
    MESSAGE("camel: " << report.base_tries.size() << " tries, base " << report.base_triangles
                      << " triangles, finest level RMS " << r.relative(r.rms) << " of the diagonal ("
                      << r.psnr() << " dB), first try " << report.base_tries.front().rms());
    REQUIRE(report.base_tries.size() > 1);
    CHECK(report.base_triangles > report.base_tries.front().base_triangles);
    CHECK(report.base_tries.back().base_triangles == report.base_triangles);
    CHECK(report.finest_rms <= report.fidelity_target);
    CHECK(report.fidelity_target == 2.0 * CookOptions().precision);
    CHECK(r.relative(r.rms) < 1.0 / 2048.0); // measured apart, 200,000 samples each way

    // Without growth: the 1 % base, far from the input.
    CookOptions fixed;
    fixed.max_base_growths = 0;
    CookReport fixed_report;
    const DistanceReport f = cookAndCompare(camel, fixed, fixed_report);
    CHECK(fixed_report.base_tries.size() == 1);
    CHECK(fixed_report.base_triangles == report.base_tries.front().base_triangles);
    CHECK(fixed_report.finest_rms > fixed_report.fidelity_target);
    CHECK(f.relative(f.rms) > 8.0 / 2048.0);

    // A base asked for by its count is kept.
    CookOptions counted;
    counted.decimate.target_ratio = 0.0;
    counted.decimate.target_triangles = fixed_report.base_triangles;
    CookReport counted_report;
    cookAsset(camel, counted, &counted_report);
    CHECK(counted_report.base_tries.size() == 1);
    CHECK(counted_report.base_triangles == fixed_report.base_triangles);
}

TEST_CASE("asset: where no base follows the input with automatic levels, the closest takes a level more")
{
    // The cow: its horns, ears and tail. Its decimation stops at 478 triangles below 16 %, and
    // no base with the automatic levels (up to the input's 5,804 triangles) is within 2^-11; the
    // closest base, 1,858 triangles at one level, is with two.
    const Mesh cow = readMesh(test::cowPath());
    CookReport report;
    const DistanceReport r = cookAndCompare(cow, CookOptions(), report);
    MESSAGE("cow: " << report.base_tries.size() << " tries, base " << report.base_triangles << " triangles, "
                    << report.levels << " levels, finest level RMS " << r.relative(r.rms) << " (" << r.psnr()
                    << " dB)");
    REQUIRE(report.base_tries.size() >= 3);
    const CookReport::BaseTry& last = report.base_tries.back();
    const CookReport::BaseTry& closest = report.base_tries[report.base_tries.size() - 2];
    for (size_t i = 0; i + 1 < report.base_tries.size(); ++i)
        CHECK(report.base_tries[i].rms() > report.fidelity_target);
    CHECK(last.base_triangles == closest.base_triangles);
    CHECK(last.levels == closest.levels + 1);
    CHECK(last.level_more);
    CHECK(!closest.level_more);
    CHECK(report.levels == last.levels);
    CHECK(report.finest_rms <= report.fidelity_target);
    CHECK(r.relative(r.rms) < 1.0 / 2048.0);

    // The growths whose decimation stops at the base of the try before are not cooked again:
    // they are listed with its figures, and a cook at such a target gives the same asset.
    size_t repeated = 0;
    for (size_t i = 1; i + 1 < report.base_tries.size(); ++i)
    {
        const CookReport::BaseTry& t = report.base_tries[i];
        CHECK(t.base_ratio == doctest::Approx(2.0 * report.base_tries[i - 1].base_ratio));
        if (!t.repeated)
            continue;
        ++repeated;
        CHECK(t.base_triangles == report.base_tries[i - 1].base_triangles);
        CHECK(t.bytes == report.base_tries[i - 1].bytes);
        if (repeated > 1)
            continue;
        CookOptions at;
        at.decimate.target_ratio = t.base_ratio;
        at.decimate.max_ratio_triangles = CookOptions().decimate.max_ratio_triangles << i;
        at.max_base_growths = 0;
        CookReport at_report;
        const std::vector<uint8_t> bytes = cookAsset(cow, at, &at_report);
        CHECK(at_report.base_triangles == t.base_triangles);
        CHECK(bytes.size() == t.bytes);
    }
    CHECK(repeated >= 2); // 478 triangles from 1 % to 8 %
}

TEST_CASE("asset: coarse steps are left out where they would take the finest level past the fidelity target")
{
    // The bunny keeps its coarse steps, their finest level 0.7 % farther from the input than one
    // step's. With the target between the two, the coarse steps would make the base grow; one
    // step meets it at the first base.
    const Mesh bunny = readMesh(test::bunnyPath());
    CookOptions one_step;
    one_step.regular.coarse_step_growth = 1.0;
    CookReport coarse_report, one_report, report;
    cookAsset(bunny, CookOptions(), &coarse_report);
    const std::vector<uint8_t> one = cookAsset(bunny, one_step, &one_report);
    REQUIRE(coarse_report.coarse_steps);
    REQUIRE(coarse_report.base_tries.size() == 1);
    REQUIRE(coarse_report.regular_side_rms > one_report.regular_side_rms);
    REQUIRE(one_report.input_side_rms < one_report.regular_side_rms);
    CookOptions options;
    options.fidelity = 0.5 * (coarse_report.regular_side_rms + one_report.regular_side_rms);
    const std::vector<uint8_t> bytes = cookAsset(bunny, options, &report);
    CHECK_FALSE(report.coarse_steps);
    CHECK(report.base_tries.size() == 1);
    CHECK(report.finest_rms <= options.fidelity);
    CHECK(bytes == one);
}

TEST_CASE("asset: the smallest prediction is the smaller of those that follow the input")
{
    // The dragon's butterfly cook grows its base to 3,200 triangles and is within the fidelity
    // target there; the midpoint cook on that base is 4 % smaller but misses it, and grows on to
    // 38,712 bytes. The smaller that misses the target must not be kept (it was, when the choice
    // was made on each base by bytes alone: 38,712 bytes). Each prediction now grows on its own.
    const Mesh dragon = readMesh(test::dragonPath());
    CookReport butterfly_report, report;
    const std::vector<uint8_t> butterfly = cookAsset(dragon, CookOptions(), &butterfly_report);
    CookOptions options;
    options.smallest_prediction = true;
    const std::vector<uint8_t> smallest = cookAsset(dragon, options, &report);
    MESSAGE("dragon: butterfly " << butterfly.size() << " B at " << butterfly_report.base_triangles
                                 << " base triangles, smallest " << smallest.size() << " B ("
                                 << std::string(report.prediction == Prediction::Butterfly ? "butterfly" : "midpoint")
                                 << ", the other " << report.other_prediction_bytes << " B) at "
                                 << report.base_triangles);
    REQUIRE(butterfly_report.finest_rms <= butterfly_report.fidelity_target);
    CHECK(report.finest_rms <= report.fidelity_target);
    CHECK(smallest.size() <= butterfly.size());
    CHECK(report.total_bytes == smallest.size());
    CHECK((report.prediction == Prediction::Butterfly) == (smallest == butterfly));
}

TEST_CASE("asset: fandisk keeps its creases at every level")
{
    const Mesh fandisk = readMesh(test::fandiskPath());
    CookOptions options;
    RegularMesh regular;
    CookReport report;
    const std::vector<uint8_t> bytes = cookAsset(fandisk, options, &report, &regular);
    AssetPointer asset = load(bytes, bytes.size(), 0);
    REQUIRE(asset);

    // The input's crease segments, as degenerate triangles for closest-point queries.
    DecimateOptions d;
    d.target_ratio = 0.5;
    const BaseMesh probe = decimate(fandisk, d);
    Mesh creases;
    creases.positions = fandisk.positions;
    for (size_t i = 0; i + 1 < probe.input_feature_edges.size(); i += 2)
        creases.indices.insert(creases.indices.end(),
                               {probe.input_feature_edges[i], probe.input_feature_edges[i + 1],
                                probe.input_feature_edges[i + 1]});
    const TriangleBvh crease_bvh(creases);

    double previous = INFINITY;
    for (uint32_t j = 0; j <= report.levels; ++j)
    {
        CAPTURE(j);
        const Mesh m = levelMesh(asset.get(), j);
        const DistanceReport r = compareMeshes(fandisk, m, {200000});
        MESSAGE("fandisk level " << j << ": Hausdorff " << r.relative(r.hausdorff) << ", RMS "
                                 << r.relative(r.rms) << " of the diagonal");
        CHECK(r.hausdorff < previous);
        previous = r.hausdorff;
        if (j == report.levels)
            CHECK(r.relative(r.hausdorff) < 0.005);
        if (j == 0)
            continue;
        // Every vertex on a crease edge sits on the input's crease, up to its level's rounding.
        const float slack = float(report.level_steps[j - 1]) * 1.8f; // half a step per axis, with rounding
        const detail::Level& coarse = regular.topology[j - 1];
        size_t on_crease = 0;
        for (size_t e = 0; e < coarse.edges.size(); ++e)
        {
            if (!coarse.edges[e].crease)
                continue;
            ++on_crease;
            const glm::vec3 p = m.positions[coarse.vertex_count + e];
            const TriangleBvh::Closest c = crease_bvh.closestPoint(p, INFINITY);
            REQUIRE(glm::length(c.point - p) <= slack);
        }
        CHECK(on_crease > 0);
    }
    // Its finer levels would pay more for coarser steps on its coarse ones than those save (a flat
    // part: the coarse levels' rounding is most of what the finer ones would code): one step.
    CHECK(!report.coarse_steps);
    CHECK(double(report.coarse_step_bytes) > 1.01 * double(bytes.size()));
    for (double s : report.level_steps)
        CHECK(s == report.coefficient_step);
}

TEST_CASE("asset: a flat plane, whose coefficients are all zero, packs densely and still loads")
{
    CookOptions options;
    options.decimate.target_triangles = 2;
    options.decimate.target_ratio = 0.0;
    options.regular.levels = 8; // 2 * 4^8 = 131,072 triangles
    const std::vector<uint8_t> bytes = cookAsset(test::gridPlane(64), options);
    const format::Header h = headerOf(bytes);
    const format::SectionEntry finest = sectionOf(bytes, h.level_count);
    const uint32_t vertices = levelVertices(h, h.level_count);
    MESSAGE("flat plane: finest level " << vertices << " vertices in " << finest.size << " bytes");
    CHECK(vertices > 300 * finest.size); // hundreds of vertices per byte
    AssetPointer asset = load(bytes, bytes.size(), 0);
    REQUIRE(asset);
    CHECK(levelTriangleCount(asset.get(), 8) == 131072);
}

TEST_CASE("asset: the default base is 1% of the input, at most 2,000 triangles; a ratio asked for is kept")
{
    // A plane of 204,800 triangles, whose 1% would be 2,048.
    const Mesh plane = test::gridPlane(320);
    REQUIRE(plane.triangleCount() == 204800);
    CookOptions options;
    options.regular.levels = 1;
    CookReport report;
    cookAsset(plane, options, &report);
    CHECK(report.base_triangles <= 2000);
    CHECK(report.base_triangles >= 1990);
    options.decimate.max_ratio_triangles = 0;
    cookAsset(plane, options, &report);
    CHECK(report.base_triangles >= 2040);

    // The cap is on the ratio's count of the triangles the decimation keeps: a plane of 20,000
    // triangles given 11 times over (220,000 triangles, 20,000 once the repeats go) is 1% of 20,000.
    Mesh repeated = test::gridPlane(100);
    const std::vector<uint32_t> once = repeated.indices;
    for (int copy = 1; copy < 11; ++copy)
        repeated.indices.insert(repeated.indices.end(), once.begin(), once.end());
    REQUIRE(repeated.triangleCount() == 220000);
    cookAsset(repeated, CookOptions(), &report);
    CHECK(report.base_triangles <= 200);
    CHECK(report.base_triangles >= 190);

    // A count asked for is the user's, cap or not.
    options = CookOptions();
    options.regular.levels = 1;
    options.decimate.target_ratio = 0.0;
    options.decimate.target_triangles = 5000;
    cookAsset(plane, options, &report);
    CHECK(report.base_triangles <= 5000);
    CHECK(report.base_triangles >= 4990);
}

TEST_CASE("asset: repeated triangles cook as the mesh without the repeats")
{
    // Each triangle of a sphere 30 times over. The repeats are dropped before decimation; the
    // levels are counted, and the surface searched, over what is left: one copy of each. (Before,
    // the levels came from the raw count and every search visited every copy: 300,000 copies of
    // one triangle ran past two minutes.)
    const Mesh sphere = test::icosphere(3);
    Mesh repeated = sphere;
    repeated.indices.clear();
    for (size_t t = 0; t < sphere.triangleCount(); ++t)
        for (int copy = 0; copy < 30; ++copy)
            repeated.indices.insert(repeated.indices.end(), sphere.indices.begin() + long(t * 3),
                                    sphere.indices.begin() + long(t * 3 + 3));
    CookOptions options;
    options.decimate.target_triangles = 40;
    options.decimate.target_ratio = 0.0;
    RegularMesh once, thirty;
    CookReport once_report, thirty_report;
    cookAsset(sphere, options, &once_report, &once);
    cookAsset(repeated, options, &thirty_report, &thirty);
    CHECK(thirty_report.decimate.dropped_duplicate == 29 * sphere.triangleCount());
    CHECK(thirty_report.levels == once_report.levels);
    CHECK(thirty.positions == once.positions);
    CHECK(thirty.mesh(thirty.levels.size()).indices == once.mesh(once.levels.size()).indices);
}

TEST_CASE("asset: a stream that fails on a later level keeps the levels before it consistent")
{
    std::vector<uint8_t> bytes = smallAsset();
    const format::SectionEntry level2 = sectionOf(bytes, 2);
    bytes[level2.offset + level2.size / 2] ^= 0x10; // level 2's checksum no longer matches
    AssetPointer asset = load(bytes, levelPrefixBytes(bytes.data(), bytes.size(), 0), kLoadPrefix);
    REQUIRE(asset);
    ErrorInfo error;
    CHECK(streamAsset(asset.get(), bytes.data(), bytes.size(), &error) == Status::checksum_mismatch);
    CHECK(std::string(error.message) == "level 2 section: checksum mismatch");
    REQUIRE(getAssetInfo(asset.get()).levels_loaded == 1);
    LevelInfo l;
    REQUIRE(getLevelInfo(asset.get(), 1, &l));
    CHECK(l.max_error_bound > 0.0f); // bounds were recomputed for level 1
    CHECK(!getLevelInfo(asset.get(), 2, &l));

    // With partial levels, the failed level stays at its predictions.
    AssetPointer partial =
        load(bytes, levelPrefixBytes(bytes.data(), bytes.size(), 0), kLoadPrefix | kLoadPartialLevels);
    REQUIRE(partial);
    CHECK(streamAsset(partial.get(), bytes.data(), bytes.size(), &error) == Status::checksum_mismatch);
    CHECK(getAssetInfo(partial.get()).levels_complete == 1);
    REQUIRE(getAssetInfo(partial.get()).levels_loaded == 2);
    REQUIRE(getLevelInfo(partial.get(), 2, &l));
    CHECK(l.decoded_vertices == 0);
    const size_t coarse = levelVertexCount(partial.get(), 1), fine = levelVertexCount(partial.get(), 2);
    AssetPointer expected =
        load(bytes, levelPrefixBytes(bytes.data(), bytes.size(), 1), kLoadPrefix | kLoadPartialLevels);
    REQUIRE(expected);
    CHECK(std::memcmp(assetPositions(partial.get()), assetPositions(expected.get()), fine * 12) == 0);
    CHECK(coarse < fine);
}
