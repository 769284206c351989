// Loading a .wlod asset: the header and the section table are checked field by field before any
// allocation, then the base mesh and the levels are decoded in order, each level rebuilt from the
// one before by the same prediction and normal code the cooker used (subdivision.h).
#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include "allocator.h"
#include "asset_data.h"
#include "codec.h"
#include "crc32.h"
#include "subdivision.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace wavelod
{

namespace detail
{

namespace
{
void* (*g_allocate)(size_t) = nullptr;
void (*g_deallocate)(void*) = nullptr;
} // namespace

void* allocate(size_t bytes)
{
    if (g_allocate)
        return g_allocate(bytes);
    void* p = ::operator new(bytes, std::nothrow);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    // The levels' arrays run to tens of megabytes, each written once front to back: on 4 KiB pages
    // their first touches (a page fault each) cost more than the writes. So the default allocator
    // asks for transparent huge pages over the 2 MiB pages inside a large block, before anything
    // touches it (Debian's default gives them only to ranges advised so). Advice only: a system
    // without them ignores it; an allocator hook (setAllocator) decides for itself.
    constexpr uintptr_t kHuge = uintptr_t(2) << 20;
    if (p && bytes >= 2 * kHuge)
    {
        const uintptr_t begin = (reinterpret_cast<uintptr_t>(p) + kHuge - 1) & ~(kHuge - 1);
        const uintptr_t end = (reinterpret_cast<uintptr_t>(p) + bytes) & ~(kHuge - 1);
        if (end > begin)
            madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
    }
#endif
    return p;
}

void deallocate(void* pointer)
{
    if (g_deallocate)
        g_deallocate(pointer);
    else
        ::operator delete(pointer);
}

Status fail(ErrorInfo* error, Status status, const char* format, ...)
{
    if (error)
    {
        error->status = status;
        va_list args;
        va_start(args, format);
        std::vsnprintf(error->message, sizeof(error->message), format, args);
        va_end(args);
    }
    return status;
}

} // namespace detail

using detail::fail;
using detail::Vec3;

namespace
{

bool finite(float x)
{
    return std::isfinite(x);
}

// The coded streams cannot describe more than this many items per byte: an item takes at least
// two binary decisions (a level's zero scalar: the kind bit and the zero flag), and a decision costs
// at least -log2(4081/4096) = 0.0053 bits (the most skewed probability the models reach), so at
// most 756 items fit in a byte, and in a stream of n bytes at most 756 (n + 1) (its last byte may
// stand for more: the coder's flush leaves out zeros). A first, cheap check of every section's
// declared counts against the bytes that back them, made with the table, before anything is sized
// by them; format::kMaxTriangles caps the rest.
constexpr uint64_t kMaxItemsPerByte = 1024;

// Edges of level j, the new vertices of level j + 1: level j + 1 splits every edge of level j, and
// E_j = 2 E_j-1 + 3 F_j-1 (subdivision.h), so they follow from the base's edges and triangles.
uint64_t levelEdges(const format::Header& header, uint32_t j)
{
    uint64_t edges = header.base_edge_count;
    for (uint32_t i = 1; i <= j; ++i)
        edges = 2 * edges + 3 * (uint64_t(header.base_triangle_count) << (2 * (i - 1)));
    return edges;
}

// Section s of the table after `header`: its entry, and what the header says of it.
detail::Section sectionAt(const uint8_t* data, const format::Header& header, uint32_t s)
{
    format::SectionEntry entry;
    std::memcpy(&entry, data + sizeof(format::Header) + size_t(s) * sizeof(entry), sizeof(entry));
    const bool chunked =
        s == 0 ? header.base_refinement_bits > 0 : ((header.chunked_levels >> (s - 1)) & 1u) != 0;
    detail::Section section;
    section.chunked = chunked;
    section.offset = entry.offset;
    section.size = entry.size;
    section.item_count = s == 0 ? header.base_vertex_count : uint32_t(levelEdges(header, s - 1));
    section.crc = entry.crc;
    section.step = 0.0f;
    if (s > 0)
    {
        // The step codes follow the entries.
        const uint8_t code =
            (header.flags & format::kFlagLevelSteps)
                ? data[sizeof(format::Header) + (size_t(header.level_count) + 1) * sizeof(entry) + (s - 1)]
                : 0;
        section.step = format::levelStep(header.coefficient_step, code);
    }
    return section;
}

// The header and table, checked: everything a reader may rely on afterwards.
Status readTable(const uint8_t* data, size_t size, format::Header& header,
                 detail::Vector<detail::Section>* table, ErrorInfo* error)
{
    using namespace format;
    if (!data)
        return fail(error, Status::invalid_argument, "no data");
    if (size >= 4 && std::memcmp(data, kMagic, 4) != 0)
        return fail(error, Status::bad_magic, "not a .wlod asset (the file does not start with WLOD)");
    if (size < 8)
        return fail(error, Status::truncated, "truncated: %zu bytes, the header alone is %zu", size,
                    sizeof(Header));
    uint16_t major;
    std::memcpy(&major, data + 4, 2);
    if (major != kVersionMajor)
        return fail(error, Status::unknown_version, "format version %u, this runtime reads version %u",
                    unsigned(major), unsigned(kVersionMajor));
    if (size < sizeof(Header))
        return fail(error, Status::truncated, "truncated: %zu bytes, the header alone is %zu", size,
                    sizeof(Header));
    std::memcpy(&header, data, sizeof(Header));
    Header zeroed = header;
    zeroed.header_crc = 0;
    if (detail::crc32(&zeroed, sizeof(Header)) != header.header_crc)
        return fail(error, Status::checksum_mismatch, "header: checksum mismatch");
    if (header.level_count > kMaxLevels)
        return fail(error, Status::malformed, "%u levels, at most %u", unsigned(header.level_count),
                    kMaxLevels);
    if (header.base_triangle_count == 0 || header.base_triangle_count > kMaxBaseTriangles ||
        header.base_vertex_count < 3 || header.base_vertex_count > 3 * header.base_triangle_count)
        return fail(error, Status::malformed, "base mesh of %u vertices and %u triangles",
                    header.base_vertex_count, header.base_triangle_count);
    // Every edge has one or two sides of the triangles (more, for a non-manifold pair, is split
    // into edges of two: format.md, "Base edges").
    if (uint64_t(header.base_edge_count) * 2 < uint64_t(header.base_triangle_count) * 3 ||
        header.base_edge_count > uint64_t(header.base_triangle_count) * 3)
        return fail(error, Status::malformed, "base mesh of %u triangles and %u edges",
                    header.base_triangle_count, header.base_edge_count);
    if ((uint64_t(header.base_triangle_count) << (2 * header.level_count)) > kMaxTriangles)
        return fail(error, Status::malformed, "the finest level would have more than %u triangles",
                    kMaxTriangles);
    if (header.position_bits == 0 || header.position_bits > kMaxPositionBits)
        return fail(error, Status::malformed, "%u bits per base coordinate", unsigned(header.position_bits));
    for (int k = 0; k < 3; ++k)
        if (!finite(header.bounds_min[k]) || !finite(header.bounds_max[k]) ||
            header.bounds_min[k] > header.bounds_max[k])
            return fail(error, Status::malformed, "invalid bounding box");
    if (!(header.position_step > 0.0f) || !finite(header.position_step) ||
        !(header.coefficient_step > 0.0f) || !finite(header.coefficient_step))
        return fail(error, Status::malformed, "invalid quantization steps");
    if (header.reserved != 0)
        return fail(error, Status::malformed, "reserved header field is not zero");
    for (int k = 0; k < 3; ++k)
    {
        const float reach =
            header.bounds_min[k] + float((uint32_t(1) << header.position_bits) - 1) * header.position_step;
        if (!finite(reach) || std::fabs(header.bounds_min[k]) > kMaxCoordinate ||
            std::fabs(reach) > kMaxCoordinate)
            return fail(error, Status::malformed, "the base position grid reaches past +-%g",
                        double(kMaxCoordinate));
    }
    if ((header.flags & ~uint32_t(kFlagButterfly | kFlagCurves | kFlagOrderedLevels | kFlagLevelSteps)) != 0)
        return fail(error, Status::malformed, "unknown flags 0x%x", unsigned(header.flags));
    if ((header.chunked_levels >> header.level_count) != 0)
        return fail(error, Status::malformed, "chunked levels 0x%x, the asset has %u levels",
                    unsigned(header.chunked_levels), unsigned(header.level_count));
    if (header.base_refinement_bits > kMaxRefinementBits ||
        header.base_refinement_bits >= header.position_bits)
        return fail(
            error, Status::malformed, "%u refinement bits of %u-bit base coordinates (at most %u, and fewer)",
            unsigned(header.base_refinement_bits), unsigned(header.position_bits), kMaxRefinementBits);

    const uint32_t sections = header.level_count + 1u;
    const uint64_t table_end = sizeof(Header) + tableBytes(header.level_count, header.flags);
    if (size < table_end)
        return fail(error, Status::truncated, "truncated: %zu bytes, the section table ends at %llu", size,
                    (unsigned long long)table_end);
    if (detail::crc32(data + sizeof(Header), size_t(table_end - sizeof(Header))) != header.table_crc)
        return fail(error, Status::checksum_mismatch, "section table: checksum mismatch");
    uint64_t end = table_end;
    for (uint32_t s = 0; s < sections; ++s)
    {
        const detail::Section section = sectionAt(data, header, s);
        if (section.offset != end)
            return fail(error, Status::malformed,
                        "section %u: starts at %llu, expected %llu (sections follow each other)", s,
                        (unsigned long long)section.offset, (unsigned long long)end);
        if (section.size == 0)
            return fail(error, Status::malformed, "section %u: 0 bytes, at least 1", s);
        if (s > 0 && !finite(section.step)) // a code past what a coefficient_step near FLT_MAX allows
            return fail(error, Status::malformed, "level %u: its coefficient step overflows", s);
        const uint64_t coded = s == 0 ? header.base_triangle_count : section.item_count;
        if (coded > (section.size + 1) * kMaxItemsPerByte)
            return fail(error, Status::malformed, "section %u: %llu %s cannot fit in %llu bytes", s,
                        (unsigned long long)coded, s == 0 ? "triangles" : "vertices",
                        (unsigned long long)section.size);
        end += section.size;
        if (table)
            table->push_back(section);
    }
    if (end != header.file_size)
        return fail(error, Status::malformed, "sections end at %llu, the header says the file has %u bytes",
                    (unsigned long long)end, header.file_size);
    return Status::ok;
}

// Everything that grows as levels arrive is given its final capacity once, with the base: a level
// that streams in later then allocates only its own decoding, before it changes anything, and the
// derived data (updateDerived) never allocates, so a failure leaves the asset as it was.
void reserveDerived(Asset& asset)
{
    const uint32_t vertices = asset.total_vertex_count;
    const size_t finest_faces = size_t(asset.header.base_triangle_count) << (2 * asset.level_limit);
    asset.levels.reserve(asset.level_limit + 1);
    asset.level_info.reserve(asset.level_limit + 1);
    asset.positions.reserve(vertices);
    asset.errors.reserve(vertices);
    asset.state.magnitude.reserve(vertices);
    if (!asset.exact_bounds)
        asset.bounds_scratch.reserve(finest_faces * 2);
    // repredict's curve neighbours: two per vertex of the level below the last it may place.
    if ((asset.header.flags & format::kFlagCurves) && asset.level_limit >= 2)
        asset.curve_scratch.reserve(size_t(vertices - levelEdges(asset.header, asset.level_limit - 1)) * 2);
    if (asset.partial_levels && asset.header.chunked_levels != 0)
        asset.resume_models.resize(1);
    detail::reserveLodData(asset);
}

// A chunked level section's directory, read from the file's first `size` bytes and checked in the
// order docs/format.md gives: the count once its 4 bytes are there (bad_count: 2..64, at most the
// level's vertices, and the directory inside the section), then once the directory is there its
// CRC (bad_crc) and the sizes' sum (bad_sum). `incomplete` while it has not arrived; *n is set
// from the count on.
enum class Directory
{
    ok,
    incomplete,
    bad_count,
    bad_crc,
    bad_sum,
    empty_chunk, // a chunk of 0 bytes: every stream is at least 1
    bad_ends,    // chunk ends that do not rise to the level's vertex count
};

Directory readChunkDirectory(const detail::Section& entry, const uint8_t* data, size_t size, uint32_t* n,
                             format::ChunkEntry* chunks, bool level)
{
    *n = 0;
    if (entry.offset + 4 > size)
        return Directory::incomplete;
    std::memcpy(n, data + entry.offset, 4);
    // A level's entries have their ends; the base's two are its coarse chunk and its refinement.
    const size_t stride = level ? sizeof(format::ChunkEntry) : sizeof(format::BaseChunkEntry);
    const uint64_t directory = format::chunkDirectoryBytes(std::min(*n, format::kMaxChunks + 1), stride);
    if (*n < 2 || *n > format::kMaxChunks || *n > entry.item_count || directory >= entry.size)
        return Directory::bad_count;
    if (entry.offset + directory > size)
        return Directory::incomplete;
    const uint8_t* d = data + entry.offset;
    uint32_t crc;
    std::memcpy(&crc, d + directory - 4, 4);
    if (detail::crc32(d, size_t(directory) - 4) != crc)
        return Directory::bad_crc;
    uint64_t sum = 0;
    bool empty = false, ends = true;
    for (uint32_t k = 0; k < *n; ++k)
    {
        chunks[k] = {};
        std::memcpy(&chunks[k], d + 4 + size_t(k) * stride, stride);
        sum += chunks[k].size;
        empty = empty || chunks[k].size == 0;
        ends = ends && (!level || chunks[k].end > (k == 0 ? 0 : chunks[k - 1].end));
    }
    ends = ends && (!level || chunks[*n - 1].end == entry.item_count);
    return sum != entry.size - directory ? Directory::bad_sum
           : empty                       ? Directory::empty_chunk
           : !ends                       ? Directory::bad_ends
                                         : Directory::ok;
}

// The base vertices from their grid coordinates: fine ones, or (while the base is not refined)
// coarse ones at the centres of their cells.
void placeBase(Asset& asset, const detail::Vector<uint32_t>& grid)
{
    const format::Header& h = asset.header;
    const uint32_t r = asset.base_refined ? 0 : h.base_refinement_bits;
    const uint32_t centre = r > 0 ? 1u << (r - 1) : 0;
    for (uint32_t v = 0; v < h.base_vertex_count; ++v)
        for (int k = 0; k < 3; ++k)
            (&asset.positions[v].x)[k] =
                detail::dequantize(h.bounds_min[k], (grid[size_t(v) * 3 + k] << r) + centre, h.position_step);
}

// The base section's two chunks when it has them (Header::base_refinement_bits): the directory
// checked as a level's is, chunk 0 required (the prefix's minimum), chunk 1 null until it arrives.
Status baseChunks(const Asset& asset, const uint8_t* data, size_t size, detail::LevelChunk* coarse,
                  detail::LevelChunk* refinement, ErrorInfo* error)
{
    const detail::Section& entry = asset.table[0];
    uint32_t n;
    format::ChunkEntry e[format::kMaxChunks];
    const Directory d = readChunkDirectory(entry, data, size, &n, e, false);
    // The count first, as for a level: once its 4 bytes are there it must be 2.
    if (d == Directory::bad_count || (n != 0 && n != 2))
        return fail(error, Status::malformed, "base section: %u chunks, expected 2", n);
    if (d == Directory::incomplete)
        return fail(error, Status::truncated,
                    "truncated: %zu bytes, the base mesh's chunk directory ends at %llu", size,
                    (unsigned long long)(entry.offset + format::kBaseChunkDirectoryBytes));
    if (d == Directory::bad_crc)
        return fail(error, Status::checksum_mismatch, "base section: chunk directory checksum mismatch");
    if (d == Directory::bad_sum)
        return fail(error, Status::malformed, "base section: its chunks do not add up to the section");
    if (d == Directory::empty_chunk)
        return fail(error, Status::malformed, "base section: a chunk of 0 bytes");
    const uint64_t first = entry.offset + format::kBaseChunkDirectoryBytes;
    if (first + e[0].size > size)
        return fail(error, Status::truncated, "truncated: %zu bytes, the base mesh needs %llu", size,
                    (unsigned long long)(first + e[0].size));
    for (uint32_t k = 0; k < 2; ++k)
    {
        const uint64_t at = k == 0 ? first : first + e[0].size;
        detail::LevelChunk* c = k == 0 ? coarse : refinement;
        *c = {nullptr, 0, 0};
        if (at + e[k].size > size)
            break;
        if (detail::crc32(data + at, e[k].size) != e[k].crc)
            return fail(error, Status::checksum_mismatch, "base section: chunk %u checksum mismatch", k);
        *c = {data + at, e[k].size, 0};
    }
    return Status::ok;
}

Status decodeBaseSection(Asset& asset, const uint8_t* data, size_t size, ErrorInfo* error)
{
    const format::Header& h = asset.header;
    const detail::Section& entry = asset.table[0];
    const uint32_t r = h.base_refinement_bits;
    const bool complete = entry.offset + entry.size <= size;
    if (complete && detail::crc32(data + entry.offset, size_t(entry.size)) != entry.crc)
        return fail(error, Status::checksum_mismatch, "base section: checksum mismatch");
    detail::LevelChunk coarse{data + entry.offset, size_t(entry.size)}, refinement{nullptr, 0};
    if (r > 0)
    {
        const Status s = baseChunks(asset, data, size, &coarse, &refinement, error);
        if (s != Status::ok)
            return s;
    }
    detail::BaseGrid grid;
    detail::Level level;
    const char* message = "";
    if (!detail::decodeBase(coarse.data, coarse.size, h.base_vertex_count, h.base_triangle_count,
                            h.position_bits - r, grid, level, &message))
        return fail(error, Status::malformed, "base section: %s", message);
    // Level 1 splits every base edge: the header's count is now checked, and with it every level's
    // (they follow from it). Only then may counts size anything.
    if (h.base_edge_count != level.edges.size())
        return fail(error, Status::malformed, "base section: %zu edges, the header says %u",
                    level.edges.size(), h.base_edge_count);
    if (refinement.data && !detail::decodeBaseRefinement(refinement.data, refinement.size, r, grid.grid))
        return fail(error, Status::malformed, "base section: the refinement chunk is not one per coordinate");
    uint64_t total = h.base_vertex_count;
    for (uint32_t j = 1; j < asset.table.size(); ++j)
        total += asset.table[j].item_count;
    if (asset.level_limit > h.level_count) // the smooth level: a vertex on every edge of the finest
        total += levelEdges(h, h.level_count);
    if (total > UINT32_MAX)
        return fail(error, Status::malformed, "the asset declares %llu vertices", (unsigned long long)total);
    asset.total_vertex_count = uint32_t(total);
    reserveDerived(asset);
    asset.positions.resize(h.base_vertex_count);
    asset.base_refined = r == 0 || refinement.data;
    placeBase(asset, grid.grid);
    if (!asset.base_refined)
        asset.base_grid = std::move(grid.grid);
    asset.state.magnitude.assign(h.base_vertex_count, detail::CodingState::kUnknown);
    LevelInfo info{};
    info.vertex_count = level.vertex_count;
    info.triangle_count = uint32_t(level.triangleCount());
    info.section_bytes =
        asset.base_refined ? entry.size : uint64_t(coarse.data + coarse.size - (data + entry.offset));
    info.prefix_bytes = entry.offset + info.section_bytes;
    info.decoded_vertices = asset.base_refined ? h.base_vertex_count : 0;
    info.chunk_count = r > 0 ? 2 : 1;
    asset.level_info.push_back(info);
    asset.levels.push_back(std::move(level));
    return Status::ok;
}

// Level j's vertices from the level below: each at its prediction, the vertices of the
// `moved_count` edges `moved` moved by their coefficients (`coefficients`, one each). Level j is
// new, or is loaded (the partial level, or a level at its predictions alone): then only the moved
// vertices change, or with `every` all are placed again (after the level below them moved).
// `restart`: the moved ones are all the level's decoded vertices, not those decoded since the last
// call (this counts its vectors). `decoded` of the level's vertices now have their coefficients.
// Nothing changes when a vertex fails.
Status placeLevel(Asset& asset, uint32_t j, const uint32_t* moved,
                  const detail::QuantizedCoefficient* coefficients, size_t moved_count, bool every,
                  bool restart, size_t decoded, uint64_t decoded_bytes, uint32_t chunks, ErrorInfo* error)
{
    const format::Header& h = asset.header;
    // The smooth level (kLoadSmoothLevel) has no section: its prefix is the whole asset.
    const uint64_t section_start = j <= h.level_count ? asset.table[j].offset : h.file_size;
    const float step = j <= h.level_count ? asset.table[j].step : 0.0f; // (the smooth level moves none)
    const detail::Level& coarse = asset.levels[j - 1];
    const size_t count = coarse.edges.size();
    const bool loaded = j <= asset.levels_loaded;
    const bool butterfly = (h.flags & format::kFlagButterfly) != 0;
    detail::Vector<uint32_t> curve_neighbours;
    if (h.flags & format::kFlagCurves)
        detail::findCurveNeighbours(coarse, curve_neighbours);
    const uint32_t* curves = curve_neighbours.empty() ? nullptr : curve_neighbours.data();
    const Vec3* p = asset.positions.data();
    LevelInfo info{};
    if (loaded)
        info = asset.level_info[j];
    info.vertex_count = coarse.vertex_count + uint32_t(count);
    info.triangle_count = uint32_t(coarse.triangleCount() * 4);
    info.section_bytes = decoded_bytes;
    info.prefix_bytes = section_start + decoded_bytes;
    info.new_vertices = uint32_t(count);
    info.decoded_vertices = uint32_t(decoded);
    info.chunk_count = chunks;
    info.coefficient_step = step;
    if (!loaded || restart)
        info.scalar_count = uint32_t(count); // every vertex a zero scalar until its coefficient arrives
    const bool all = !loaded || every;       // else only the moved ones, into place
    const size_t n = all ? count : moved_count;
    detail::Vector<Vec3> placed(n);
    if (all)
        for (uint32_t e = 0; e < count; ++e)
            placed[e] = detail::predictVertex(coarse, p, e, butterfly, curves);
    for (size_t i = 0; i < moved_count; ++i)
    {
        const uint32_t e = moved[i];
        const Vec3 prediction = all ? placed[e] : detail::predictVertex(coarse, p, e, butterfly, curves);
        const detail::QuantizedCoefficient& c = coefficients[i];
        placed[all ? e : i] =
            c.vector ? detail::applyVector(prediction, c.q, step)
                     : detail::applyScalar(prediction, detail::edgeNormal(coarse, p, e), c.q[0], step);
        info.scalar_count -= c.vector ? 1u : 0u;
    }
    for (size_t i = 0; i < n; ++i)
    {
        const Vec3 q = placed[i];
        const auto within = [](float x)
        {
            return std::fabs(x) <= format::kMaxCoordinate;
        }; // false for NaN
        if (!within(q.x) || !within(q.y) || !within(q.z))
            return fail(error, Status::malformed, "level %u section: a vertex lands past +-%g", j,
                        double(format::kMaxCoordinate));
    }
    if (!loaded)
    {
        detail::Level fine;
        detail::subdivideLevel(coarse, fine, j < asset.level_limit);
        asset.positions.resize(fine.vertex_count);
        asset.level_info.push_back(info);
        asset.levels.push_back(std::move(fine));
        asset.levels_loaded = j;
        std::copy(placed.begin(), placed.end(), asset.positions.begin() + coarse.vertex_count);
    }
    else
    {
        asset.level_info[j] = info;
        for (size_t i = 0; i < n; ++i)
            asset.positions[coarse.vertex_count + (all ? uint32_t(i) : moved[i])] = placed[i];
    }
    return Status::ok;
}

// Places again, from the bottom up, the loaded levels that predict from a level that has moved
// (Asset::stale_from): in place, allocating nothing (the curve neighbours go to a scratch given
// its capacity at load), so that memory running out cannot leave them behind. Only a prediction
// past format::kMaxCoordinate fails (bad data): that level and those above stay where they were.
Status repredict(Asset& asset, ErrorInfo* error)
{
    const bool butterfly = (asset.header.flags & format::kFlagButterfly) != 0;
    for (; asset.stale_from != 0;
         asset.stale_from = asset.stale_from < asset.levels_loaded ? asset.stale_from + 1 : 0)
    {
        const uint32_t k = asset.stale_from;
        assert(asset.level_info[k].decoded_vertices == 0 && "only a level at its predictions alone is stale");
        const detail::Level& coarse = asset.levels[k - 1];
        const uint32_t* curves = nullptr;
        if (asset.header.flags & format::kFlagCurves)
        {
            assert(asset.curve_scratch.capacity() >= size_t(coarse.vertex_count) * 2);
            detail::findCurveNeighbours(coarse, asset.curve_scratch);
            curves = asset.curve_scratch.data();
        }
        detail::Vec3* p = asset.positions.data();
        const uint32_t count = uint32_t(coarse.edges.size());
        // A prediction weighs the level's vertices by at most 1.5 in all (the butterfly's 1/2, 1/2,
        // 1/8, 1/8 and four 1/16; the curve rules less), so from a level within half the limit
        // none can land past it: then it is placed in one pass. Only a hostile asset comes nearer,
        // and has every prediction checked before any is written.
        float largest = 0.0f;
        for (uint32_t v = 0; v < coarse.vertex_count; ++v)
            largest = std::max({largest, std::fabs(p[v].x), std::fabs(p[v].y), std::fabs(p[v].z)});
        for (uint32_t e = 0; e < count && largest > format::kMaxCoordinate * 0.5f; ++e)
        {
            const detail::Vec3 q = detail::predictVertex(coarse, p, e, butterfly, curves);
            if (!(std::fabs(q.x) <= format::kMaxCoordinate && std::fabs(q.y) <= format::kMaxCoordinate &&
                  std::fabs(q.z) <= format::kMaxCoordinate))
                return fail(error, Status::malformed, "level %u: a predicted vertex lands past +-%g", k,
                            double(format::kMaxCoordinate));
        }
        for (uint32_t e = 0; e < count; ++e)
            p[coarse.vertex_count + e] = detail::predictVertex(coarse, p, e, butterfly, curves);
    }
    return Status::ok;
}

// Level j's vertices have been placed, all or some: the loaded levels above it, at their
// predictions alone (none of their coefficients can have arrived before j's), are placed again
// from there at once.
Status levelMoved(Asset& asset, uint32_t j, ErrorInfo* error)
{
    asset.stale_from = j < asset.levels_loaded ? j + 1 : 0;
    return repredict(asset, error);
}

// The chunks of level j's section within the first `size` bytes, checked: `chunks` gets the
// complete ones (*available of them, *bytes of the section up to their end) out of *total (0
// while a chunked section's directory has not arrived). A section in one stream is one chunk,
// checked by the section's CRC once it is complete.
Status levelChunks(const Asset& asset, const uint8_t* data, size_t size, uint32_t j,
                   detail::LevelChunk* chunks, uint32_t* total, uint32_t* available, uint64_t* bytes,
                   ErrorInfo* error)
{
    const detail::Section& entry = asset.table[j];
    *total = *available = 0;
    *bytes = 0;
    if (!entry.chunked)
    {
        *total = 1;
        if (entry.offset + entry.size <= size)
        {
            chunks[0] = {data + entry.offset, size_t(entry.size), entry.item_count};
            *available = 1;
            *bytes = entry.size;
        }
        return Status::ok;
    }
    uint32_t n;
    format::ChunkEntry e[format::kMaxChunks];
    switch (readChunkDirectory(entry, data, size, &n, e, true))
    {
    case Directory::incomplete:
        return Status::ok; // none counted yet
    case Directory::bad_count:
        return fail(error, Status::malformed,
                    "level %u section: %u chunks for %u vertices in %llu bytes (2 to %u, and the directory "
                    "inside)",
                    j, n, entry.item_count, (unsigned long long)entry.size, format::kMaxChunks);
    case Directory::bad_crc:
        return fail(error, Status::checksum_mismatch, "level %u section: chunk directory checksum mismatch",
                    j);
    case Directory::bad_sum:
        return fail(error, Status::malformed, "level %u section: its chunks do not add up to the section", j);
    case Directory::empty_chunk:
        return fail(error, Status::malformed, "level %u section: a chunk of 0 bytes", j);
    case Directory::bad_ends:
        return fail(error, Status::malformed,
                    "level %u section: its chunk ends do not rise to its %u vertices, one or more a chunk", j,
                    entry.item_count);
    case Directory::ok:
        break;
    }
    *total = n;
    uint64_t at = entry.offset + format::chunkDirectoryBytes(n);
    for (uint32_t k = 0; k < n && at + e[k].size <= size; ++k)
    {
        if (detail::crc32(data + at, e[k].size) != e[k].crc)
            return fail(error, Status::checksum_mismatch, "level %u section: chunk %u checksum mismatch", j,
                        k);
        chunks[k] = {data + at, e[k].size, e[k].end};
        at += e[k].size;
        *available = k + 1;
    }
    *bytes = *available > 0 ? at - entry.offset : 0;
    return Status::ok;
}

// Decodes what level j's section holds within `size` bytes: all of it, or (the partial level) its
// complete chunks, the other vertices at their predictions. `changed` is set when the level was
// placed or moved.
Status decodeLevelSection(Asset& asset, const uint8_t* data, size_t size, uint32_t j, bool* changed,
                          ErrorInfo* error)
{
    const detail::Section& entry = asset.table[j];
    const bool complete = entry.offset + entry.size <= size;
    if (complete && detail::crc32(data + entry.offset, size_t(entry.size)) != entry.crc)
        return fail(error, Status::checksum_mismatch, "level %u section: checksum mismatch", j);
    const detail::Level& coarse = asset.levels[j - 1];
    const size_t count = coarse.edges.size();
    if (entry.item_count != count)
        return fail(error, Status::malformed,
                    "level %u section: %u vertices, the mesh has %zu edges to split", j, entry.item_count,
                    count);
    detail::LevelChunk chunks[format::kMaxChunks];
    uint32_t total, available;
    uint64_t bytes;
    Status s = levelChunks(asset, data, size, j, chunks, &total, &available, &bytes, error);
    if (s != Status::ok)
        return s;
    const size_t decoded = available == 0 ? 0 : chunks[available - 1].end;
    if (j <= asset.levels_loaded && asset.level_info[j].decoded_vertices == decoded)
    {
        asset.level_info[j].chunk_count = total; // its directory may have arrived: nothing else is new
        return Status::ok;
    }
    detail::Vector<uint32_t> order;
    detail::levelCodingOrder(coarse, asset.state, (asset.header.flags & format::kFlagOrderedLevels) != 0,
                             order);
    // A partial level already loaded goes on from its decoded chunks, with the models they left;
    // only the vertices of the new ones move. A level at its predictions alone from a level below
    // that has moved since (the smooth level of a prefix, now the partial one) places every vertex.
    const bool loaded = j <= asset.levels_loaded;
    const size_t before = loaded ? asset.level_info[j].decoded_vertices : 0;
    const bool resume = loaded && before > 0 && !asset.resume_models.empty() && asset.resume_level == j &&
                        asset.resume_chunks > 0 && asset.resume_chunks <= available &&
                        chunks[asset.resume_chunks - 1].end == before;
    const uint32_t from = resume ? asset.resume_chunks : 0;
    const size_t begin = from == 0 ? 0 : chunks[from - 1].end;
    const bool every = loaded && asset.stale_from != 0 && asset.stale_from <= j;
    detail::Vector<detail::QuantizedCoefficient> coefficients(decoded - begin);
    detail::LevelModels models = resume ? asset.resume_models[0] : detail::LevelModels();
    if (!resume)
        asset.resume_level = 0; // the level's state is reset: its models are no longer the ones kept
    const char* message = "";
    if (!detail::decodeLevel(chunks, from, available, coarse, order.data(), coefficients.data(), models,
                             asset.state, &message))
        return fail(error, Status::malformed, "level %u section: %s", j, message);
    // The coding state now holds the new chunks: until they are placed, a failure (bad data, or an
    // allocation that throws) must leave them unknown again, for the next call to decode them.
    struct Forget
    {
        detail::CodingState& state;
        uint32_t first;
        const uint32_t* order;
        size_t begin, end;
        bool keep;
        ~Forget()
        {
            if (!keep)
                detail::forgetLevelPlaces(first, order, begin, end, state);
        }
    } forget{asset.state, coarse.vertex_count, order.data(), begin, decoded, false};
    s = placeLevel(asset, j, order.data() + begin, coefficients.data(), decoded - begin, every, from == 0,
                   decoded, bytes, total, error);
    if (s != Status::ok)
        return s;
    forget.keep = true;
    if (!asset.resume_models.empty())
    {
        asset.resume_level = j;
        asset.resume_chunks = available;
        asset.resume_models[0] = models;
    }
    *changed = true;
    if (complete)
        asset.levels_complete = j;
    return levelMoved(asset, j, error);
}

// What follows from the decoded levels (asset_data.h): error bounds, radii, normals and the order
// by error. Recomputed whenever a level arrives, since a finer level adds to the bounds of every
// coarser vertex and changes the normals.
void updateDerived(Asset& asset)
{
    const uint32_t vertices = asset.levels.back().vertex_count;
    asset.errors.resize(vertices);
    if (asset.exact_bounds)
        detail::measureErrorBounds(asset.levels.data(), asset.levels.size(), asset.positions.data(),
                                   asset.errors.data());
    else
        detail::computeErrorBounds(asset.levels.data(), asset.levels.size(), asset.positions.data(),
                                   asset.errors.data(), asset.bounds_scratch);
    detail::markUnused(asset);
    for (uint32_t j = 1; j < asset.levels.size(); ++j)
    {
        float largest = 0.0f;
        uint32_t unused = 0;
        for (uint32_t v = asset.levels[j].first_vertex; v < asset.levels[j].vertex_count; ++v)
        {
            largest = std::max(largest, asset.errors[v]);
            unused += asset.unused[v];
        }
        asset.level_info[j].max_error_bound = largest;
        asset.level_info[j].unused_count = unused;
    }
    detail::computeLodData(asset);
}

// The base's second chunk has arrived: every base vertex moves to its fine grid position, and
// level 1 (loaded, at its predictions alone: its bytes come after the base's) to its predictions
// from there, then the smooth level above it (levelMoved). Nothing changes on a failure, but one
// in placing the smooth level again (bad data), which leaves it marked stale.
Status refineBase(Asset& asset, const uint8_t* data, size_t size, ErrorInfo* error)
{
    const format::Header& h = asset.header;
    const detail::Section& entry = asset.table[0];
    if (detail::crc32(data + entry.offset, size_t(entry.size)) != entry.crc)
        return fail(error, Status::checksum_mismatch, "base section: checksum mismatch");
    detail::LevelChunk coarse, refinement;
    Status s = baseChunks(asset, data, size, &coarse, &refinement, error);
    if (s != Status::ok)
        return s;
    detail::Vector<uint32_t> grid = asset.base_grid;
    if (!detail::decodeBaseRefinement(refinement.data, refinement.size, h.base_refinement_bits, grid))
        return fail(error, Status::malformed, "base section: the refinement chunk is not one per coordinate");
    const detail::Vector<Vec3> before(asset.positions.begin(), asset.positions.begin() + h.base_vertex_count);
    asset.base_refined = true;
    placeBase(asset, grid);
    auto restore = [&]
    {
        asset.base_refined = false;
        std::copy(before.begin(), before.end(), asset.positions.begin());
    };
    if (asset.levels_loaded >= 1)
    {
        // placeLevel allocates (the curve neighbours, its scratch) before it changes anything: a
        // failure, returned or thrown, leaves level 1 as it was, and the base goes back with it.
        const LevelInfo l = asset.level_info[1];
        try
        {
            s = placeLevel(asset, 1, nullptr, nullptr, 0, true, true, 0, l.section_bytes, l.chunk_count,
                           error);
        }
        catch (...)
        {
            restore();
            throw;
        }
        if (s != Status::ok)
        {
            restore();
            return s;
        }
    }
    asset.level_info[0].section_bytes = entry.size;
    asset.level_info[0].prefix_bytes = entry.offset + entry.size;
    asset.level_info[0].decoded_vertices = h.base_vertex_count;
    asset.base_grid = detail::Vector<uint32_t>();
    return asset.levels_loaded >= 1 ? levelMoved(asset, 1, error) : Status::ok;
}

// Loads the levels from the last loaded up to `last` (and, with kLoadSmoothLevel, one more) at
// their predictions, after placing again those that predict from a level that moved.
Status placeLevelsPastData(Asset& asset, uint32_t last, ErrorInfo* error, bool* changed)
{
    const bool stale = asset.stale_from != 0;
    Status s = repredict(asset, error);
    *changed = *changed || stale;
    const uint32_t want = std::min(last + (asset.smooth_level ? 1u : 0u), asset.level_limit);
    for (uint32_t k = asset.levels_loaded + 1; k <= want && s == Status::ok; ++k)
    {
        s = placeLevel(asset, k, nullptr, nullptr, 0, false, true, 0, 0, 0, error);
        *changed = *changed || s == Status::ok;
    }
    return s;
}

// Decodes every level whose bytes lie within `size` and are not decoded yet (into the partial
// level's place, if it is there), then loads the levels past the data at their predictions: with
// kLoadPartialLevels the next level, with kLoadSmoothLevel one more. A level that fails, for bad
// data or memory, stops the run; the levels decoded before it stay, with their derived data. (A
// level changes the asset only once it has decoded: a failure leaves the level it was decoding as
// it was; after bad data the predicted levels are still drawn, since they need none of the failed
// bytes, after running out of memory they are not tried.)
Status decodeAvailable(Asset& asset, const uint8_t* data, size_t size, ErrorInfo* error)
{
    bool changed = asset.errors.empty();
    Status s = Status::ok;
    try
    {
        if (!asset.base_refined && asset.table[0].offset + asset.table[0].size <= size)
        {
            s = refineBase(asset, data, size, error);
            changed = changed || asset.base_refined; // also when a level above fails to follow
        }
        for (uint32_t j = asset.levels_complete + 1; j <= asset.header.level_count && s == Status::ok; ++j)
        {
            const detail::Section& entry = asset.table[j];
            if (entry.offset + entry.size > size)
                break;
            s = decodeLevelSection(asset, data, size, j, &changed, error);
        }
        // The partial level: its complete chunks, or none (a failure before it has decoded
        // nothing of its section, so none is read).
        const uint32_t complete = asset.levels_complete, levels = asset.header.level_count;
        const bool partial = asset.partial_levels && complete < levels;
        if (partial && s == Status::ok)
            s = decodeLevelSection(asset, data, size, complete + 1, &changed, error);
        // The levels past the data, at their predictions alone: the partial level while none of
        // its chunks has arrived (also after bad data: it needs none of it; not after running out
        // of memory), then with kLoadSmoothLevel one more, once the levels below are placed.
        if (s != Status::out_of_memory)
        {
            const Status placed = placeLevelsPastData(asset, partial ? complete + 1 : complete,
                                                      s == Status::ok ? error : nullptr, &changed);
            if (s == Status::ok)
                s = placed;
        }
    }
    catch (const std::bad_alloc&)
    {
        s = fail(error, Status::out_of_memory, "out of memory");
    }
    if (changed)
    {
        updateDerived(asset);
        ++asset.revision;
    }
    return s;
}

// What AssetInfo says that the header alone knows.
AssetInfo infoFromHeader(const format::Header& h)
{
    AssetInfo info{};
    info.level_count = h.level_count;
    info.base_vertex_count = h.base_vertex_count;
    info.base_triangle_count = h.base_triangle_count;
    info.input_vertex_count = h.input_vertex_count;
    info.input_triangle_count = h.input_triangle_count;
    std::memcpy(info.bounds_min, h.bounds_min, sizeof(h.bounds_min));
    std::memcpy(info.bounds_max, h.bounds_max, sizeof(h.bounds_max));
    info.coefficient_step = h.coefficient_step;
    info.file_size = h.file_size;
    return info;
}

template <typename F> Status guarded(ErrorInfo* error, F&& f)
{
    try
    {
        return f();
    }
    catch (const std::bad_alloc&)
    {
        return fail(error, Status::out_of_memory, "out of memory");
    }
    catch (...)
    {
        return fail(error, Status::out_of_memory, "out of memory (a container refused to grow)");
    }
}

} // namespace

const char* statusName(Status status)
{
    switch (status)
    {
    case Status::ok:
        return "ok";
    case Status::bad_magic:
        return "bad_magic";
    case Status::unknown_version:
        return "unknown_version";
    case Status::truncated:
        return "truncated";
    case Status::checksum_mismatch:
        return "checksum_mismatch";
    case Status::trailing_bytes:
        return "trailing_bytes";
    case Status::malformed:
        return "malformed";
    case Status::out_of_memory:
        return "out_of_memory";
    case Status::invalid_argument:
        return "invalid_argument";
    }
    return "unknown";
}

void setAllocator(void* (*allocate_function)(size_t), void (*deallocate_function)(void*))
{
    detail::g_allocate = allocate_function;
    detail::g_deallocate = deallocate_function;
}

Status loadAsset(const void* data, size_t size, uint32_t flags, Asset** out, ErrorInfo* error)
{
    if (error)
        *error = ErrorInfo{};
    if (!out)
        return fail(error, Status::invalid_argument, "no output pointer");
    *out = nullptr;
    const uint8_t* bytes = static_cast<const uint8_t*>(data);
    return guarded(
        error,
        [&]
        {
            void* memory = detail::allocate(sizeof(Asset));
            if (!memory)
                return fail(error, Status::out_of_memory, "out of memory");
            Asset* asset = new (memory) Asset();
            auto discard = [&](Status s)
            {
                asset->~Asset();
                detail::deallocate(memory);
                return s;
            };
            try
            {
                Status s = readTable(bytes, size, asset->header, &asset->table, error);
                if (s != Status::ok)
                    return discard(s);
                const uint64_t file_size = asset->header.file_size;
                if (size > file_size)
                    return discard(fail(error, Status::trailing_bytes, "%llu bytes after the last section",
                                        (unsigned long long)(size - file_size)));
                const bool prefix = (flags & kLoadPrefix) != 0;
                asset->exact_bounds = (flags & kLoadExactBounds) != 0;
                asset->partial_levels = prefix && (flags & kLoadPartialLevels) != 0;
                asset->smooth_level = (flags & kLoadSmoothLevel) != 0;
                const format::Header& h = asset->header;
                const bool smooth =
                    asset->smooth_level && h.level_count < format::kMaxLevels &&
                    (uint64_t(h.base_triangle_count) << (2 * (h.level_count + 1))) <= format::kMaxTriangles;
                asset->level_limit = h.level_count + (smooth ? 1u : 0u);
                // A base in two chunks draws from its first with kLoadPartialLevels (its directory
                // at least, then decodeBaseSection wants the chunk).
                const detail::Section& base = asset->table[0];
                const uint64_t needed = !prefix ? file_size
                                        : asset->partial_levels && base.chunked
                                            ? base.offset + format::kBaseChunkDirectoryBytes
                                            : base.offset + base.size;
                if (size < needed)
                    return discard(fail(error, Status::truncated, "truncated: %zu bytes, %s needs %llu", size,
                                        prefix ? "the base mesh" : "the asset", (unsigned long long)needed));
                asset->received = size;
                s = decodeBaseSection(*asset, bytes, size, error);
                if (s == Status::ok)
                    s = decodeAvailable(*asset, bytes, size, error);
                if (s != Status::ok)
                    return discard(s);
            }
            catch (...)
            {
                discard(Status::out_of_memory);
                throw;
            }
            *out = asset;
            return Status::ok;
        });
}

Status streamAsset(Asset* asset, const void* data, size_t size, ErrorInfo* error)
{
    if (error)
        *error = ErrorInfo{};
    if (!asset || !data)
        return fail(error, Status::invalid_argument, "no asset or no data");
    if (size > asset->header.file_size)
        return fail(error, Status::trailing_bytes, "%llu bytes after the last section",
                    (unsigned long long)(size - asset->header.file_size));
    // The header and table must be the ones this asset was loaded from.
    const size_t table_end =
        sizeof(format::Header) + format::tableBytes(asset->header.level_count, asset->header.flags);
    bool same = size >= table_end && std::memcmp(data, &asset->header, sizeof(format::Header)) == 0;
    for (uint32_t s = 0; same && s < asset->table.size(); ++s)
    {
        const detail::Section given = sectionAt(static_cast<const uint8_t*>(data), asset->header, s);
        const detail::Section& loaded = asset->table[s];
        same = given.offset == loaded.offset && given.size == loaded.size && given.crc == loaded.crc &&
               given.step == loaded.step;
    }
    if (!same)
        return fail(error, Status::invalid_argument, "the data is not the asset that was loaded");
    if (size < asset->received)
        return fail(error, Status::invalid_argument, "%zu bytes, fewer than the %llu given before", size,
                    (unsigned long long)asset->received);
    asset->received = size;
    return guarded(error,
                   [&] { return decodeAvailable(*asset, static_cast<const uint8_t*>(data), size, error); });
}

void destroyAsset(Asset* asset)
{
    if (!asset)
        return;
    asset->~Asset();
    detail::deallocate(asset);
}

Status peekAsset(const void* data, size_t size, AssetInfo* info, ErrorInfo* error)
{
    if (error)
        *error = ErrorInfo{};
    if (!info)
        return fail(error, Status::invalid_argument, "no output pointer");
    format::Header h;
    const Status s = readTable(static_cast<const uint8_t*>(data), size, h, nullptr, error);
    if (s != Status::ok)
        return s;
    *info = infoFromHeader(h);
    return Status::ok;
}

uint64_t levelPrefixBytes(const void* data, size_t size, uint32_t level)
{
    format::Header h;
    if (readTable(static_cast<const uint8_t*>(data), size, h, nullptr, nullptr) != Status::ok ||
        level > h.level_count)
        return 0;
    format::SectionEntry entry;
    std::memcpy(&entry, static_cast<const uint8_t*>(data) + sizeof(h) + size_t(level) * sizeof(entry),
                sizeof(entry));
    return uint64_t(entry.offset) + entry.size;
}

uint32_t levelChunkPrefixBytes(const void* data, size_t size, uint32_t level, uint64_t* prefix_bytes,
                               uint32_t capacity)
{
    const uint8_t* bytes = static_cast<const uint8_t*>(data);
    format::Header h;
    if (readTable(bytes, size, h, nullptr, nullptr) != Status::ok || level > h.level_count)
        return 0;
    const detail::Section entry = sectionAt(bytes, h, level);
    if (!entry.chunked)
    {
        if (capacity > 0 && prefix_bytes)
            prefix_bytes[0] = entry.offset + entry.size;
        return 1;
    }
    uint32_t n;
    format::ChunkEntry e[format::kMaxChunks];
    if (readChunkDirectory(entry, bytes, size, &n, e, level > 0) != Directory::ok || (level == 0 && n != 2))
        return 0; // as the loader would find it: not there yet, or refused (a base has 2 chunks)
    uint64_t at =
        entry.offset + (level == 0 ? format::kBaseChunkDirectoryBytes : format::chunkDirectoryBytes(n));
    for (uint32_t k = 0; k < n; ++k)
    {
        at += e[k].size;
        if (k < capacity && prefix_bytes)
            prefix_bytes[k] = at;
    }
    return n;
}

AssetInfo getAssetInfo(const Asset* asset)
{
    AssetInfo info{};
    if (!asset)
        return info;
    info = infoFromHeader(asset->header);
    info.levels_loaded = asset->levels_loaded;
    info.levels_complete = asset->levels_complete;
    info.revision = asset->revision;
    return info;
}

size_t levelVertexCount(const Asset* asset, uint32_t level)
{
    return asset && level <= asset->levels_loaded ? asset->levels[level].vertex_count : 0;
}

size_t levelTriangleCount(const Asset* asset, uint32_t level)
{
    return asset && level <= asset->levels_loaded ? asset->levels[level].triangleCount() : 0;
}

const uint32_t* levelIndices(const Asset* asset, uint32_t level)
{
    return asset && level <= asset->levels_loaded ? asset->levels[level].faces.data() : nullptr;
}

bool getLevelInfo(const Asset* asset, uint32_t level, LevelInfo* info)
{
    if (!asset || !info || level > asset->levels_loaded)
        return false;
    *info = asset->level_info[level];
    return true;
}

const float* assetPositions(const Asset* asset)
{
    static_assert(sizeof(Vec3) == 12, "positions are packed x, y, z floats");
    return asset ? &asset->positions.data()->x : nullptr;
}

const float* vertexErrorBounds(const Asset* asset)
{
    return asset ? asset->errors.data() : nullptr;
}

} // namespace wavelod
