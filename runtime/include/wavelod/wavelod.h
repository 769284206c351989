// wavelod runtime: loads a .wlod asset (cooked by `wavelod cook`) and rebuilds its levels of detail.
//
// Contract, for every function here:
// - No exception leaves the library; bad *data* is a Status with a message, a caller mistake
//   (null pointer, level out of range) is Status::invalid_argument or an assertion.
// - Untrusted input is safe: every count, offset and stream of an asset is checked before it is
//   used, and no allocation is sized by a count the file could not back with its own bytes
//   (but for the level a caller asks for with kLoadSmoothLevel, four times the finest declared).
// - Memory is taken only while loading, streaming in a level or making a Lod (createLod), through
//   the allocator hook below; the selections, emissions and queries never allocate.
// - An Asset is immutable once loaded (or between stream calls): any number of threads may read it.
//
// Positions are in the units of the cooked mesh. Error bounds are distances in the same units.
#pragma once

#include <cstddef>
#include <cstdint>

namespace wavelod
{

enum class Status : uint8_t
{
    ok = 0,
    bad_magic,         // the data does not start with "WLOD"
    unknown_version,   // a major version this runtime cannot read
    truncated,         // fewer bytes than the header and section table promise
    checksum_mismatch, // the CRC-32 of the header, the table or a section differs
    trailing_bytes,    // bytes after the last section
    malformed,         // a count, offset, bound or coded stream that no cooker writes
    out_of_memory,     // the allocator hook returned null
    invalid_argument,  // a caller mistake: a null pointer, a level that is not loaded
};

// A short, stable name for a status ("truncated"), for logs and tests.
const char* statusName(Status status);

struct ErrorInfo
{
    Status status = Status::ok;
    char message[200] = {}; // one line, e.g. "level 3 section: checksum mismatch"
};

// Routes every allocation of the library (loading, streaming and createLod; frames allocate
// nothing) through the given functions; passing nulls restores operator new and delete. The hook
// is global and unsynchronized: set it while no other thread uses the library, before loading any
// asset, and keep it until every Asset and Lod made under it is destroyed (they are freed through
// whichever hook is set at that moment).
void setAllocator(void* (*allocate)(size_t), void (*deallocate)(void*));

struct Asset; // opaque; many renderer instances may share one

enum LoadFlags : uint32_t
{
    kLoadPrefix = 1u << 0, // accept a prefix of the file: decode the levels it holds completely
    // Measure the vertices' error bounds (vertexErrorBounds, the view-dependent and budget
    // selections) instead of summing each level's largest displacement: the largest distance of
    // every way the crack fix draws a face from the finest loaded surface, exactly. Smaller, so the
    // selections use the tolerance fully: on the bunny, 1.6-2.6 times fewer triangles for the same
    // pixel tolerance, the measured worst screen error 0.77-0.99 of a 1 px tolerance instead of
    // 0.54-0.99. Still a bound (up to float rounding, about 1e-7 of the size). Costs every finer vertex
    // visited once per level above it, at load and at every streamed level (docs/runtime.md, "Error bounds").
    kLoadExactBounds = 1u << 1,
    // With kLoadPrefix (and streamAsset): also load the level after the last complete one, its
    // vertices at their predictions (the subdivision's smoothing, zero coefficients) until their
    // coefficients arrive. The prefix then draws a surface one level finer for the same bytes
    // (bunny: 50.3 dB instead of 48.2 from the base section; docs/runtime.md, "Loading and
    // streaming"). When its section arrives its vertices move to their coded places: after a
    // stream call that changed the asset (AssetInfo::revision), upload positions and normals again.
    kLoadPartialLevels = 1u << 2,
    // Draw one level more than the data reaches, at its predictions alone: the subdivision's
    // smoothing of the finest level drawn, with four times its triangles. Of the whole asset, level
    // L + 1, for views closer than the data (bunny: 81.1 dB from the input instead of 79.6); of a
    // prefix, the level after the last drawn (with kLoadPartialLevels, the one after the partial
    // level), placed again whenever the level below it moves (bunny: 0.5-2 dB more at every prefix
    // point; docs/runtime.md). Its vertices select, bound and render like any other. Not added
    // past the format's limits (format::kMaxLevels levels, format::kMaxTriangles triangles):
    // AssetInfo::levels_loaded tells.
    kLoadSmoothLevel = 1u << 3,
};

// Parses, checks and decodes an asset from memory. The data is not referenced after return.
// Without kLoadPrefix the size must be the asset's size exactly (truncated / trailing_bytes
// otherwise); with it, any size that holds the header, the section table and the base section
// (with kLoadPartialLevels too, its first chunk when its positions come coarse first).
// On success *asset owns the decoded levels; on failure it is null and `error` (optional) says why.
// Memory for every level the table declares is reserved with the base (about 45 bytes per
// triangle of the finest declared level, or of the smooth level with kLoadSmoothLevel; createLod
// then sizes a Lod for all of it, about 35 more),
// so that streaming never fails half-way. With kLoadPrefix the later sections are not there yet to
// back those counts: a client streaming from a source it does not trust should peekAsset first and
// check file_size and the finest triangle count (base_triangle_count * 4^level_count) against what
// it expects.
Status loadAsset(const void* data, size_t size, uint32_t flags, Asset** asset, ErrorInfo* error);

// Streaming: `data` is the asset's first `size` bytes as received so far (growing between calls:
// fewer bytes than a call before, or than the load, is invalid_argument); decodes every level that
// is now complete (with kLoadPartialLevels, every chunk). A no-op when nothing new is complete.
Status streamAsset(Asset* asset, const void* data, size_t size, ErrorInfo* error);

void destroyAsset(Asset* asset);

struct AssetInfo
{
    uint32_t level_count;   // levels above the base in the whole asset
    uint32_t levels_loaded; // levels drawn: those decoded so far (level_count unless loaded from a
                            // prefix), and those past them at their predictions (kLoadPartialLevels'
                            // partial level, kLoadSmoothLevel's one more)
    uint32_t base_vertex_count, base_triangle_count;
    uint32_t input_vertex_count, input_triangle_count; // of the mesh that was cooked
    float bounds_min[3], bounds_max[3];
    float coefficient_step; // the header's quantization step of the coefficients: every level's,
                            // unless the asset quantizes levels otherwise (LevelInfo::
                            // coefficient_step); the cooker keeps it for the finest level
    uint64_t file_size;     // of the whole asset
    // Of levels_loaded, those whose every coefficient has arrived: levels_loaded less one for a
    // partial level (kLoadPartialLevels) and one for the smooth level (kLoadSmoothLevel).
    uint32_t levels_complete;
    // Counts the changes to the decoded data (load, then every stream call that changed it):
    // positions, normals and error bounds are the same while it is.
    uint32_t revision;
};

// Reads only the header and the section table: enough to plan a streamed download.
Status peekAsset(const void* data, size_t size, AssetInfo* info, ErrorInfo* error);

// Bytes of the asset's prefix that hold levels 0..level (what loadAsset with kLoadPrefix needs to
// rebuild `level`); 0 when level > level_count. `data` as for peekAsset.
uint64_t levelPrefixBytes(const void* data, size_t size, uint32_t level);

// The prefix points inside level `level` (0..level_count), which a stream with kLoadPartialLevels
// draws: the bytes of the prefix that ends with each of the level's chunks, the last one
// levelPrefixBytes(level). Returns the chunk count (1 for a level in one stream; the base has 2
// when its positions come coarse first) and writes up to `capacity` of them; 0 when the level
// does not exist or `data` does not hold its chunk directory (the first 8 + 12n bytes of its
// section, 24 for the base) or that directory is damaged.
uint32_t levelChunkPrefixBytes(const void* data, size_t size, uint32_t level, uint64_t* prefix_bytes,
                               uint32_t capacity);

AssetInfo getAssetInfo(const Asset* asset);

// Level j (0 = base) of the regular mesh: 4^j times the base's triangles. Its vertices are the
// first levelVertexCount(j) entries of assetPositions: coarse vertices never move (the
// interpolating scheme), so one position array serves every level. 0 for a level not loaded.
size_t levelVertexCount(const Asset* asset, uint32_t level);
size_t levelTriangleCount(const Asset* asset, uint32_t level);
const uint32_t* levelIndices(const Asset* asset, uint32_t level); // 3 per triangle; null if not loaded

struct LevelInfo
{
    uint32_t vertex_count; // of the whole level, coarser vertices included
    uint32_t triangle_count;
    uint64_t section_bytes;    // of this level's section (the base section for level 0)
    uint64_t prefix_bytes;     // of the asset's prefix that ends with this level
    uint32_t new_vertices;     // vertices this level adds (0 for the base)
    uint32_t scalar_count;     // of those, how many moved along their edge's normal (the rest: vectors)
    float max_error_bound;     // largest error bound of this level's new vertices
    uint32_t unused_count;     // of its new vertices, how many no selection takes (on an edge of the
                               // base that three or more triangles share, or needing one: 0 when
                               // the base is manifold; see vertexErrorBounds)
    uint32_t decoded_vertices; // of its new vertices, those whose coefficients have arrived: all but
                               // in a partial level (kLoadPartialLevels), whose others sit at
                               // their predictions. For the base, its vertices in their final
                               // places: all, or 0 while only its coarse chunk has arrived
    uint32_t chunk_count;      // its section's chunks, each a prefix point (levelChunkPrefixBytes):
                               // 1 for a level in one stream; 0 for a predicted level whose chunk
                               // directory has not arrived; for the base 2 when its positions come
                               // coarse first (format.md, "Base refinement"), else 1
    float coefficient_step;    // quantization step of its coefficients (0 for the base, and for
                               // the whole asset's level L + 1, kLoadSmoothLevel's, which has none;
                               // a prefix's predicted levels report the step their data will have)
};

// Statistics of a loaded level; false when `level` is not loaded.
bool getLevelInfo(const Asset* asset, uint32_t level, LevelInfo* info);

const float* assetPositions(const Asset* asset); // x, y, z per vertex of the finest loaded level

// Per vertex, a conservative bound of how far the surface moves when that vertex and all the
// vertices that depend on it are left out (0 for base vertices, which are always present, and for
// the vertices no selection takes: those on an edge of the base that three or more triangles
// share, and those that need them; see docs/runtime.md).
const float* vertexErrorBounds(const Asset* asset);

// Unit vertex normals (x, y, z per vertex), area-weighted over the finest loaded level: one smooth
// shading for every level of detail.
const float* assetNormals(const Asset* asset);

// ---- Level of detail ---------------------------------------------------------------------------
//
// A Lod is one instance's choice of detail over a shared Asset: which vertices of the regular mesh
// are active. A vertex is active only when both triangles of its edge exist (dependency closure);
// a triangle whose three edge vertices are active splits in four, one with one or two active is
// triangulated through them (the crack fix), so neighbours agree on every shared edge: the output
// has no cracks and no T-junctions, for any selection.
//
// Output triangles index the asset's vertex arrays (assetPositions, assetNormals): upload those
// once, and per frame only the index ranges of the patches (emitPatches) that changed.
// createLod allocates everything an instance needs; selecting and emitting never allocate.

struct Lod;

// `asset` must outlive the Lod; an asset that streams in more levels later needs no new Lod.
Status createLod(const Asset* asset, Lod** lod, ErrorInfo* error);
void destroyLod(Lod* lod);

struct LodStats
{
    uint32_t active_vertices; // non-base vertices active after the call
    uint32_t activated;       // by this call
    uint32_t deactivated;     // by this call
    uint32_t triangles;       // the mesh the selection describes
    uint32_t dirty_patches;   // patches whose triangles changed (to re-emit and upload)
};

// The uniform mesh of level J (0 = base; past the finest loaded level: the finest), without the
// vertices no selection takes (vertexErrorBounds): then its triangles are fewer than
// levelTriangleCount's.
LodStats selectLevel(Lod* lod, uint32_t level);

// Uniform LOD: activates vertices in the order of their error bounds, largest first (with what
// each one depends on), while the mesh stays within `max_triangles`. The selection for a smaller
// budget is always a subset of the one for a larger budget. A budget below the base mesh's
// triangle count gives the base mesh (which has more).
LodStats selectByTriangles(Lod* lod, size_t max_triangles);

struct Camera
{
    float view_projection[16]; // column-major (GLM's layout), clip = M * (x, y, z, 1), w > 0 in front
    float viewport_width;      // pixels
    float viewport_height;
    float tolerance;  // pixels: a vertex is refined while its error projects larger
    float hysteresis; // in (0, 1]: an active vertex stays until its error falls below
                      // hysteresis * tolerance (0.8 is a good start); clamped to [0.01, 1],
                      // and NaN means 1 (none)
};

// A Camera from a view-projection matrix (column-major) and a viewport.
inline Camera makeCamera(const float view_projection[16], float viewport_width, float viewport_height,
                         float tolerance, float hysteresis = 0.8f)
{
    Camera c{};
    for (int i = 0; i < 16; ++i)
        c.view_projection[i] = view_projection[i];
    c.viewport_width = viewport_width;
    c.viewport_height = viewport_height;
    c.tolerance = tolerance;
    c.hysteresis = hysteresis;
    return c;
}

// View-dependent LOD: a vertex is active when its error bound, projected at the nearest point of
// its region to the camera, exceeds the tolerance; regions outside the view frustum stay coarse.
// Incremental: each call starts from the last one's selection and decides again only the vertices
// whose answer the camera's motion since may have changed (bounded conservatively, so the result
// is the same as deciding every vertex again); a camera equal to the last call's returns at once.
// A new tolerance or a zoom counts as motion; another hysteresis, another kind of select call in
// between, or a level streamed in since decide everything again. A camera whose matrix, viewport
// or tolerance is not a finite number (or overflows the tests) gives the base mesh; the matrix's
// clip z row (view_projection[2], [6], [10], [14]) is not read, so it may hold anything. A
// tolerance of 0 refines everything in view.
LodStats selectByView(Lod* lod, const Camera& camera);

// Triangles of the current selection, at most lodTriangleBound(asset) of them.
size_t lodTriangleBound(const Asset* asset);

// Writes the selection's triangles, compact, 3 indices each; returns the triangle count. `indices`
// holds at least 3 * lodTriangleBound(asset) entries.
size_t emitTriangles(const Lod* lod, uint32_t* indices);

// Per-patch output for renderers that upload only what changed. The lodPatchCount(asset) patches
// are the faces of one level: the base triangles when there are at least 4,096 of them (or no
// level above them), otherwise the first finer level with that many faces (at most one level
// coarser than the finest), so that a
// small change rewrites a small patch. Patch p owns indices [3 * p * lodPatchCapacity(asset),
// 3 * (p + 1) * lodPatchCapacity(asset)), and its first counts[p] triangles are valid (a patch
// inside a coarser face that is drawn whole holds none: the first patch of that face draws it).
// Rewrites only the patches changed since the last call on this Lod (all of them the first time,
// and after a stream call that changed the asset, whose vertices may have moved), marks them in
// `dirty` (one byte per patch, optional) and returns how many triangles it wrote.
// `indices` holds 3 * lodPatchCapacity * lodPatchCount entries, `counts` lodPatchCount.
size_t lodPatchCount(const Asset* asset);
size_t lodPatchCapacity(const Asset* asset);
size_t emitPatches(Lod* lod, uint32_t* indices, uint32_t* counts, uint8_t* dirty);

// ---- Geomorphs (optional) -----------------------------------------------------------------------
//
// A vertex that becomes active would pop from the flat triangles it splits to its place. With
// geomorphs it starts at its morph origin (the midpoint of its edge: on the surface as it was) and
// a renderer draws mix(origin, position, t) with t rising to 1 over a few frames.

size_t lodVertexBound(const Asset* asset); // vertices of the whole asset, every level

// x, y, z per vertex of the loaded levels (levelVertexCount of the finest loaded level, like
// assetPositions): where a vertex starts (base vertices: their position).
const float* assetMorphOrigins(const Asset* asset);

// Per vertex, t in [0, 1] (lodVertexBound entries). A vertex activated by a select call starts at
// 0; one that is not active holds 1 until its next activation.
const float* lodMorphWeights(const Lod* lod);

// Moves every morphing vertex's t up by `step` (1 ends every morph now). Writes the ids of the
// vertices whose t changed to `changed` when given (room for lodVertexBound entries: what to
// upload) and returns how many there are.
size_t advanceMorph(Lod* lod, float step, uint32_t* changed);

} // namespace wavelod
