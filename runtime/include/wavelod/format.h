// The .wlod asset format, version 2. docs/format.md is the specification; this header is the same
// layout in code, and the static_asserts below hold it to the bytes the document describes.
//
//   Header            96 bytes, at offset 0
//   SectionEntry[n]   32 bytes each, right after the header (n = Header::section_count)
//   section 0         the base mesh
//   section 1..L      the coefficients of level 1..L, coarse to fine (a level may come in
//                     chunks, each a prefix point: kSectionLevelChunks)
//
// Sections follow the table back to back, in table order, with no gaps; the file ends with the
// last one. So a reader that has the first `offset + size` bytes of level j's entry can rebuild
// levels 0..j (wavelod::loadAsset with kLoadPrefix, or streamAsset as more bytes arrive); the
// header still describes the whole asset, so such a prefix loaded as a whole file is `truncated`.
// All integers and floats are little-endian; the table entry of each section holds the CRC-32 of
// its bytes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace wavelod::format
{

constexpr char kMagic[4] = {'W', 'L', 'O', 'D'};
// Version 2 (2026-12-24): the level streams' scalars take their neighbours' contexts (format.md,
// "Level stream"); version 1 files are refused as unknown_version.
constexpr uint16_t kVersionMajor = 2; // a reader refuses any other major version
// Minor versions stay readable by every reader of the same major version: they may only add what
// such a reader can ignore. Anything that changes the reconstruction takes a flag bit (which
// older readers refuse) or a new major version.
constexpr uint16_t kVersionMinor = 0;

constexpr uint32_t kMaxLevels = 12;                       // finer levels than this are refused
constexpr uint32_t kMaxBaseTriangles = uint32_t(1) << 22; // 4M
constexpr uint32_t kMaxTriangles = uint32_t(1) << 27;     // finest level, 128M (about 6 GB decoded)
constexpr uint32_t kMaxPositionBits = 24;                 // base grid coordinates are below 2^24

enum SectionKind : uint32_t
{
    kSectionBase = 1,  // base mesh: triangles, quantized positions, crease flags
    kSectionLevel = 2, // one level: a coefficient per new vertex
    // One level in chunks: a ChunkDirectory, then its chunks back to back, each a prefix point
    // (docs/format.md, "Chunked levels"). Readers before 2026-12-25 refuse the kind.
    kSectionLevelChunks = 3,
};

// A chunked level section starts with its chunk count (2..kMaxChunks, at most the level's new
// vertices), then one ChunkEntry per chunk, then the CRC-32 of the count and the entries: 8 + 8n
// bytes, then the chunks. Chunk k codes the new vertices count * k / n to count * (k + 1) / n
// (rounded down) in coding order; its size and CRC-32 are in its entry.
constexpr uint32_t kMaxChunks = 64;

struct ChunkEntry
{
    uint32_t size; // bytes
    uint32_t crc;  // CRC-32 of the chunk's bytes
};

constexpr size_t chunkDirectoryBytes(uint32_t chunks)
{
    return 8 + size_t(chunks) * sizeof(ChunkEntry);
}

enum HeaderFlags : uint32_t
{
    kFlagButterfly = 1u << 0, // new vertices are predicted by the butterfly stencil (else the midpoint)
    kFlagCurves = 1u << 1,    // crease and boundary edges by the four-point rule along their curve
    // Each level codes its coefficients with the edges whose ends and wings had the larger
    // coefficients first (format.md, "Coding order"), else in edge order. Readers before
    // 2026-12-25 refuse it.
    kFlagOrderedLevels = 1u << 2,
};

struct Header
{
    char magic[4];          // "WLOD"
    uint16_t version_major; // kVersionMajor
    uint16_t version_minor; // kVersionMinor
    uint32_t header_size;   // sizeof(Header)
    uint32_t section_count; // 1 + level_count
    uint64_t file_size;     // bytes of the whole asset, all levels
    float bounds_min[3];    // origin of the base position grid (the input's bounding box)
    float bounds_max[3];
    float position_step;    // base positions are bounds_min + q * position_step, q < 2^position_bits
    float coefficient_step; // a quantized coefficient q means the displacement q * coefficient_step
    uint32_t reserved;      // zero (refused otherwise: version 2.0 gives it no meaning)
    uint32_t level_count;   // levels above the base, each 4x the triangles of the one before
    uint32_t base_vertex_count;
    uint32_t base_triangle_count;
    uint32_t input_vertex_count; // of the mesh that was cooked (for statistics only)
    uint32_t input_triangle_count;
    uint32_t position_bits;
    uint32_t flags;      // HeaderFlags
    uint32_t table_crc;  // CRC-32 of the section table
    uint32_t header_crc; // CRC-32 of this header with header_crc set to zero
};

struct SectionEntry
{
    uint32_t kind;       // SectionKind
    uint32_t level;      // 0 for the base, j for level j
    uint64_t offset;     // from the start of the file
    uint64_t size;       // bytes
    uint32_t item_count; // vertices the section codes (base vertices, or level j's new vertices)
    uint32_t crc;        // CRC-32 of the section's bytes
};

static_assert(sizeof(Header) == 96, "Header is 96 bytes (docs/format.md)");
static_assert(offsetof(Header, file_size) == 16, "docs/format.md: file_size at offset 16");
static_assert(offsetof(Header, bounds_min) == 24, "docs/format.md: bounds_min at offset 24");
static_assert(offsetof(Header, position_step) == 48, "docs/format.md: position_step at offset 48");
static_assert(offsetof(Header, level_count) == 60, "docs/format.md: level_count at offset 60");
static_assert(offsetof(Header, header_crc) == 92, "docs/format.md: header_crc at offset 92");
static_assert(sizeof(SectionEntry) == 32, "SectionEntry is 32 bytes (docs/format.md)");
static_assert(sizeof(ChunkEntry) == 8, "ChunkEntry is 8 bytes (docs/format.md)");
static_assert(offsetof(SectionEntry, offset) == 8 && offsetof(SectionEntry, crc) == 28,
              "docs/format.md: SectionEntry layout");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the .wlod reader and writer copy little-endian structs directly; port them for big-endian hosts"
#endif

} // namespace wavelod::format
