// The loaded asset as the runtime's parts share it: decoded levels and what follows from them.
// Immutable between loads and stream calls, so any number of LOD instances may read it at once.
#pragma once

#include "wavelod/format.h"
#include "wavelod/wavelod.h"

#include "allocator.h"
#include "codec.h"
#include "subdivision.h"

namespace wavelod
{

namespace detail
{
// A section as the reader uses it: its table entry, with what the header says of it.
struct Section
{
    bool chunked;        // a level in chunks (format::Header::chunked_levels)
    uint64_t offset;     // from the start of the file
    uint64_t size;       // bytes
    uint32_t item_count; // vertices it codes: the base's, or the new vertices of its level
    uint32_t crc;        // CRC-32 of its bytes
    float step;          // a level's coefficient step (format::levelStep); 0 for the base
};
} // namespace detail

struct Asset
{
    format::Header header;
    detail::Vector<detail::Section> table;
    detail::Vector<detail::Level> levels; // 0..levels_loaded
    detail::Vector<detail::Vec3> positions;
    detail::Vector<float> errors;
    detail::CodingState state;
    detail::Vector<LevelInfo> level_info;
    detail::Vector<float>
        bounds_scratch; // computeErrorBounds' two floats per finest face (unused with kLoadExactBounds)
    detail::Vector<uint32_t> curve_scratch; // repredict's curve neighbours (with format::kFlagCurves)
    uint32_t levels_loaded = 0;
    // levels_loaded less the levels past the data's: the partial one (kLoadPartialLevels), the
    // smooth one (kLoadSmoothLevel).
    uint32_t levels_complete = 0;
    // The loaded levels from this one up that have no coefficients yet predict from a level below
    // that has moved since (0: none does). repredict places them again; it stays set after a
    // failure there, so that the next call does.
    uint32_t stale_from = 0;
    // The models of the partial level's stream as its decoded chunks left them (codec.h,
    // decodeLevel), so that a stream call decodes only the chunks that are new: one, given at load
    // to an asset with kLoadPartialLevels and chunked levels (about 10 KB), else none.
    uint32_t resume_level = 0;  // the level they belong to (0: none)
    uint32_t resume_chunks = 0; // its chunks decoded
    detail::Vector<detail::LevelModels> resume_models;
    uint32_t revision = 0;           // AssetInfo::revision: counts the changes to the decoded data
    uint64_t received = 0;           // bytes of the file given so far (loadAsset, then streamAsset)
    bool exact_bounds = false;       // kLoadExactBounds: measureErrorBounds instead of computeErrorBounds
    bool partial_levels = false;     // kLoadPartialLevels: the level after the complete ones, predicted
    // kLoadSmoothLevel: one level past the data, predicted. Asked for even where the whole asset's
    // level L + 1 would pass the format's limits (level_limit is then L): a prefix's is within them.
    bool smooth_level = false;
    uint32_t total_vertex_count = 0; // of the whole asset, all levels (from the section table)
    // The levels above the base the asset may reach: the header's, one more with kLoadSmoothLevel.
    uint32_t level_limit = 0;
    // With Header::base_refinement_bits, a prefix may hold only the base's first chunk: the base
    // vertices then sit at the centres of their coarse grid cells until the second arrives.
    bool base_refined = true;
    detail::Vector<uint32_t> base_grid; // the coarse grid coordinates, while not refined

    // For LOD selection (lod.cpp), per vertex of the loaded levels:
    detail::Vector<float> radius;         // distance to the farthest corner of its edge's faces
    detail::Vector<detail::Vec3> normals; // unit, area-weighted over the finest loaded level
    detail::Vector<uint32_t> by_error;    // non-base vertices, largest error bound first
    detail::Vector<uint8_t> vertex_level; // 0 for the base, j for the vertices level j adds
    // 1 for a vertex the selection never takes: on a shared base edge (subdivision.h), or needing
    // one that is; its error bound is 0 (the surface the selection can reach never has it).
    detail::Vector<uint8_t> unused;
    uint32_t unused_count = 0;
    // Per base triangle (patch): a sphere holding the region spheres (radius + error) of every
    // vertex of the patch, for culling whole patches against the view frustum.
    detail::Vector<detail::Vec3> patch_center;
    detail::Vector<float> patch_radius;
    // Per face of every level that has edge vertices (all but the finest loaded), level after level
    // from the base (level j's faces start at base triangles * (4^j - 1) / 3): a sphere holding
    // the region spheres of its three edge vertices and their largest error bound, so that the
    // view-dependent traversal can tell at once that none of the three is wanted.
    struct FaceBound
    {
        detail::Vec3 center;
        float reach; // radius: every edge vertex's region sphere (radius + error) lies inside
        float error; // the largest error bound of the three
    };
    detail::Vector<FaceBound> face_bounds;
    float reach_max = 0.0f;       // the largest reach of any patch sphere, vertex region or face bound
    detail::Vec3 sphere_center{}; // a sphere around the patch spheres
    float sphere_radius = 0.0f;
    detail::Vector<detail::Vec3> morph_origin; // geomorph start: the midpoint of the vertex's edge
    detail::Vector<uint32_t> error_buckets;    // scratch of the by_error counting sort
};

namespace detail
{
// Fills `error` (when given) with the status and a printf-style message; returns the status.
Status fail(ErrorInfo* error, Status status, const char* format, ...);

// Fills radius, normals, by_error and the rest from the loaded levels, within the capacity that
// reserveLodData gave them (no allocation).
void computeLodData(Asset& asset);
// Marks the unused vertices and sets their error bounds to 0 (after computeErrorBounds or
// measureErrorBounds).
void markUnused(Asset& asset);
void reserveLodData(Asset& asset);
} // namespace detail

} // namespace wavelod
