// The .wlod asset format, version 5. docs/format.md is the specification; this header is the same
// layout in code, and the static_asserts below hold it to the bytes the document describes.
//
//   Header            80 bytes, at offset 0
//   SectionEntry[n]   12 bytes each, right after the header (n = 1 + Header::level_count)
//   uint8_t[L]        with kFlagLevelSteps: each level's step code (levelStep), L = level_count
//   section 0         the base mesh (in two chunks when Header::base_refinement_bits > 0)
//   section 1..L      the coefficients of level 1..L, coarse to fine (a level may come in
//                     chunks, each a prefix point: Header::chunked_levels)
//
// Sections follow the table back to back, in table order, with no gaps; the file ends with the
// last one. So a reader that has the first `offset + size` bytes of level j's entry can rebuild
// levels 0..j (wavelod::loadAsset with kLoadPrefix, or streamAsset as more bytes arrive); the
// header still describes the whole asset, so such a prefix loaded as a whole file is `truncated`.
// All integers and floats are little-endian; the header holds the CRC-32 of itself and of the
// table (with the step codes), and each table entry the CRC-32 of its section's bytes.
#pragma once

#include <cstddef>
#include <cstdint>

namespace wavelod::format
{

constexpr char kMagic[4] = {'W', 'L', 'O', 'D'};
// Version 5 (2026-12-25): a chunk's entry says where in its level's coding order the chunk ends
// (ChunkEntry::end), so that the cooker cuts a level where its bytes say, not at equal counts of
// vertices. Version 4: every coded stream ends in fewer bytes (format.md, "Encoder": no leading
// zero byte, and the flush without its trailing zeros). Version 3: a compact header and table
// (80 + 12 bytes a section instead of 96 + 32), and the base section codes a face's third vertex
// among the open sides' ends (format.md, "Base section"). Versions 1 to 4 are refused as
// unknown_version.
constexpr uint16_t kVersionMajor = 5; // a reader refuses any other major version
// A minor version adds flag bits: a change to the reconstruction that a reader of an older minor
// version refuses (as an unknown flag), while a file without them reads as before. Anything else
// takes a new major version. 5.1 (2026-12-25): per-level coefficient steps (kFlagLevelSteps).
constexpr uint16_t kVersionMinor = 1;

constexpr uint32_t kMaxLevels = 12;                       // finer levels than this are refused
constexpr uint32_t kMaxBaseTriangles = uint32_t(1) << 22; // 4M
constexpr uint32_t kMaxTriangles = uint32_t(1) << 27;     // finest level, 128M (about 6 GB decoded)
constexpr uint32_t kMaxPositionBits = 24;                 // base grid coordinates are below 2^24
constexpr uint32_t kMaxRefinementBits = 8;                // Header::base_refinement_bits
// Every decoded coordinate lies within +-kMaxCoordinate (the base grid's reach and each level's
// vertices are refused past it), so that squared distances and cross products stay finite.
constexpr float kMaxCoordinate = 1.0e18f;

// A chunked level section (its bit set in Header::chunked_levels) starts with its chunk count
// (2..kMaxChunks, at most the level's new vertices), then one ChunkEntry per chunk, then the CRC-32
// of the count and the entries: 8 + 12n bytes, then the chunks. Chunk k codes the new vertices at
// places ChunkEntry::end of chunk k - 1 (0 for the first) to its own end in coding order; its size
// and CRC-32 are in its entry. The base section in two chunks (Header::base_refinement_bits) has
// the same directory with BaseChunkEntry entries: 24 bytes.
constexpr uint32_t kMaxChunks = 64;

struct ChunkEntry
{
    uint32_t size; // bytes
    uint32_t crc;  // CRC-32 of the chunk's bytes
    // The place in coding order after the chunk's last vertex, rising from chunk to chunk (each
    // chunk holds at least one vertex), the last chunk's the level's new vertex count.
    uint32_t end;
};

// The base section's chunks are its coarse positions and their refinement, not runs of vertices.
struct BaseChunkEntry
{
    uint32_t size; // bytes
    uint32_t crc;  // CRC-32 of the chunk's bytes
};

// A directory of `chunks` entries of `entry` bytes: a level's (ChunkEntry) unless told otherwise.
constexpr size_t chunkDirectoryBytes(uint32_t chunks, size_t entry = sizeof(ChunkEntry))
{
    return 8 + size_t(chunks) * entry;
}
constexpr size_t kBaseChunkDirectoryBytes = chunkDirectoryBytes(2, sizeof(BaseChunkEntry));

enum HeaderFlags : uint16_t
{
    kFlagButterfly = 1u << 0, // new vertices are predicted by the butterfly stencil (else the midpoint)
    kFlagCurves = 1u << 1,    // crease and boundary edges by the four-point rule along their curve
    // Each level codes its coefficients with the edges whose ends and wings had the larger
    // coefficients first (format.md, "Coding order"), else in edge order.
    kFlagOrderedLevels = 1u << 2,
    // The section table is followed by one byte per level, its step code: level j's coefficients
    // are multiples of levelStep(coefficient_step, code[j - 1]) (format.md, "Level steps"), so
    // that the cooker may quantize coarse levels more coarsely. Without it every level has
    // coefficient_step.
    kFlagLevelSteps = 1u << 3,
};

// A level's quantization step from the header's and the level's code: (8 + code) / 8 times it,
// so from 1 to 32.875 times in eighths. The factor is exact in a float, so the one rounding is
// the product's: every reader computes the same float, and code 0 gives coefficient_step itself.
constexpr float levelStep(float coefficient_step, uint8_t code)
{
    return coefficient_step * (float(8u + code) * 0.125f);
}

struct Header
{
    char magic[4];          // "WLOD"
    uint16_t version_major; // kVersionMajor
    uint16_t version_minor; // kVersionMinor
    uint32_t file_size;     // bytes of the whole asset, all levels
    uint32_t header_crc;    // CRC-32 of this header with header_crc set to zero
    uint32_t table_crc;     // CRC-32 of the section table
    float bounds_min[3];    // origin of the base position grid (the input's bounding box)
    float bounds_max[3];
    float position_step;    // base positions are bounds_min + q * position_step, q < 2^position_bits
    float coefficient_step; // a quantized coefficient q means the displacement q * coefficient_step
    uint32_t base_vertex_count;
    uint32_t base_triangle_count;
    uint32_t base_edge_count;    // edges of the base mesh: the new vertices of level 1
    uint32_t input_vertex_count; // of the mesh that was cooked (for statistics only)
    uint32_t input_triangle_count;
    uint8_t level_count;     // levels above the base, each 4x the triangles of the one before
    uint8_t position_bits;   // bits of a base grid coordinate
    uint16_t flags;          // HeaderFlags
    uint16_t chunked_levels; // bit j - 1 set: level j's section is in chunks
    // r: the base section codes its positions on a grid 2^r times coarser first, then the r low
    // bits of every coordinate (two chunks: the first a prefix point); 0 for one stream.
    uint8_t base_refinement_bits;
    uint8_t reserved; // zero (refused otherwise: no version gives it a meaning yet)
};

// Section s holds the base mesh (s = 0) or level s; its kind and item count follow from the header.
struct SectionEntry
{
    uint32_t offset; // from the start of the file
    uint32_t size;   // bytes
    uint32_t crc;    // CRC-32 of the section's bytes
};

// Bytes of the section table and what follows it up to section 0: 12 per section, and with
// kFlagLevelSteps one step code per level.
constexpr size_t tableBytes(uint32_t level_count, uint16_t flags)
{
    return (size_t(level_count) + 1) * sizeof(SectionEntry) + ((flags & kFlagLevelSteps) ? level_count : 0u);
}

static_assert(sizeof(Header) == 80, "Header is 80 bytes (docs/format.md)");
static_assert(offsetof(Header, file_size) == 8, "docs/format.md: file_size at offset 8");
static_assert(offsetof(Header, table_crc) == 16, "docs/format.md: table_crc at offset 16");
static_assert(offsetof(Header, bounds_min) == 20, "docs/format.md: bounds_min at offset 20");
static_assert(offsetof(Header, position_step) == 44, "docs/format.md: position_step at offset 44");
static_assert(offsetof(Header, base_edge_count) == 60, "docs/format.md: base_edge_count at offset 60");
static_assert(offsetof(Header, level_count) == 72, "docs/format.md: level_count at offset 72");
static_assert(offsetof(Header, base_refinement_bits) == 78, "docs/format.md: base_refinement_bits at 78");
static_assert(offsetof(Header, reserved) == 79, "docs/format.md: reserved at offset 79");
static_assert(sizeof(SectionEntry) == 12, "SectionEntry is 12 bytes (docs/format.md)");
static_assert(sizeof(ChunkEntry) == 12, "ChunkEntry is 12 bytes (docs/format.md)");
static_assert(sizeof(BaseChunkEntry) == 8, "BaseChunkEntry is 8 bytes (docs/format.md)");
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the .wlod reader and writer copy little-endian structs directly; port them for big-endian hosts"
#endif

} // namespace wavelod::format
