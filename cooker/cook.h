// Cooking: an initial mesh to a .wlod asset (runtime/include/wavelod/format.h, docs/format.md).
//
//   decimate -> base mesh in coding order, positions on the grid -> regular mesh and coefficients
//   in a closed loop with the runtime's reconstruction -> error bounds per vertex -> sections
//
// and again, with a larger base (then a level more), while the finest level is farther from the
// input than CookOptions::fidelity; the coarse levels' coarser steps are weighed against a cook
// on one step (CookReport::coarse_steps).
//
// The same input and options give the same bytes (tests/asset_test.cpp checks it).
#pragma once

#include "decimate.h"
#include "mesh.h"
#include "regular_mesh.h"

#include "wavelod/wavelod.h"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace wavelod
{

// The default base's cap (DecimateOptions::max_ratio_triangles). A bigger base only makes the
// asset larger and the far LOD dearer: the 1.1M-triangle bunny cooked at 1% (11,146 base
// triangles) takes 117,974 bytes for 85.2 dB, at 2,006 base triangles 95,397 bytes for 85.0 dB, its
// prefix of 78.7 dB 22,410 bytes (at 1%: 22,433 bytes for 70.9 dB), and its far LOD 2,006
// triangles instead of 11,146 (docs/benchmarks.md, "Cooking a million triangles"). Inputs with
// under 200,000 triangles (once repeats and degenerate ones are dropped) are not affected at 1%.
constexpr size_t kMaxDefaultBaseTriangles = 2000;

struct CookOptions
{
    CookOptions()
    {
        decimate.target_ratio = 0.01;
        decimate.max_ratio_triangles = kMaxDefaultBaseTriangles;
    }

    DecimateOptions decimate; // base size (default 1% of the input's triangles, at most 2,000), feature angle
    RegularMeshOptions regular;
    // Quantization step of base positions and coefficients, relative to the bounding-box diagonal.
    double precision = 1.0 / 4096.0;
    // Cook the levels with both predictions (butterfly and midpoint) and keep the smaller asset,
    // ignoring regular.prediction: the better one depends on the mesh (fandisk at a base of 2-3 %
    // of its triangles codes smaller with midpoints, the bunny always with the butterfly). The
    // cook after the decimation then runs twice, each prediction with its own growth of the base
    // (fidelity, below; the bases are made once): of the two whose finest level is within the
    // fidelity target the smaller, ties keeping the butterfly; if neither is, the closer.
    bool smallest_prediction = false;
    // Levels in chunks, each a prefix point that a stream with kLoadPartialLevels draws (the rest
    // of the level at its predictions): a level comes in one chunk per min_chunk_bytes of its
    // stream, at most max_chunks (1: every level one stream). A chunk costs 12 bytes of directory
    // and its coder's flush, about 1; the surfaces are the same. Eight measured best among 4, 8, 16
    // and 32, and 192 bytes among 64-256 (docs/benchmarks.md).
    uint32_t max_chunks = 8;
    size_t min_chunk_bytes = 192;
    // Each chunk of a level takes this many times the bytes of the one before (1: equal bytes),
    // with fewer chunks where the smallest would be under min_chunk_bytes. A level's first
    // coefficients are its largest, and each draws more of the surface than the ones after it:
    // small first chunks put prefix points where the quality climbs fastest (docs/benchmarks.md,
    // format 5).
    double chunk_growth = 1.25;
    // Code each level's coefficients with the edges whose ends and wings had the larger ones first (the
    // format's kFlagOrderedLevels), so that a level's first chunks bring most of its detail; the
    // surfaces are the same, the bytes a little different (the contexts see other neighbours).
    bool ordered_levels = true;
    // The base section codes its positions on a grid 2^r times coarser first, then the r low bits
    // (two chunks; the first a prefix point that a stream with kLoadPartialLevels draws): r, or -1
    // to choose it, the largest whose coarse cell is at most half the base's sampled RMS distance
    // to the input (RegularMeshReport::level_rms[0]), so that the coarse base is about as close.
    // 0: one chunk.
    int base_refinement_bits = -1;
    // The base grows until the finest level follows the input. When the finest level's RMS distance
    // to the input (the larger of its two sides, sampled: RegularMeshReport::level_rms and the input's
    // side) is over `fidelity` of the diagonal, the cook starts again from a base twice as large
    // (decimate.target_ratio and max_ratio_triangles doubled), up to max_base_growths times, and keeps
    // the closest cook; if none is within it and the levels are automatic, the closest base is cooked
    // once more with a level more. The bunny and fandisk are within it at 1 %; a thin-limbed shape is not:
    // the camel (CGAL's data) at 1 % is 0.0105 of its diagonal from the input (39.5 dB), at 4 % 0.00018. A
    // base given by its triangle count (decimate.target_triangles) is kept as it is.
    double fidelity = 0.0;    // 0: twice the precision (2^-11 of the diagonal by default)
    int max_base_growths = 5; // 0: the base as asked (1 % at most 32 %)
    // Keep the coarse levels' coarser steps (RegularMeshOptions::coarse_step_growth) without
    // checking them against a cook on one step (CookReport::coarse_steps): for tests.
    bool always_coarse_steps = false;
    // Called with the stage name and the fraction of it done, for a progress display.
    std::function<void(const char* stage, double fraction)> progress;
};

struct CookReport
{
    size_t input_vertices = 0, input_triangles = 0;
    size_t base_vertices = 0, base_triangles = 0;
    size_t levels = 0, finest_triangles = 0;
    double scalar_fraction = 0.0;    // of all coefficients
    double error_bound = 0.0;        // largest vertex error bound: how far the base is from the finest level
    double diagonal = 0.0;           // of the input's bounding box
    double coefficient_step = 0.0;   // absolute: of the finest levels (and the base's grid)
    std::vector<double> level_steps; // each level's, 1..L: larger on coarse levels (coarse_step_growth)
    uint32_t base_refinement_bits = 0;
    std::vector<uint64_t> section_bytes; // base, then level 1..L
    uint64_t total_bytes = 0;
    Prediction prediction = Prediction::Butterfly; // the one the asset uses
    uint64_t other_prediction_bytes = 0;           // with smallest_prediction: the other one's size
    // Whether the coarse levels are on coarser steps (RegularMeshOptions::coarse_step_growth): only
    // when the cook with them was about as large and as close as the one without, whose size is
    // then one_step_bytes (coarse_step_bytes: the size with them, when they were left out).
    bool coarse_steps = false;
    uint64_t one_step_bytes = 0, coarse_step_bytes = 0;
    double seconds_base = 0.0, seconds_regular = 0.0, seconds_encode = 0.0, seconds_total = 0.0;
    // Of the total, what the cooks not kept and the checks took: a cook on one step to weigh the
    // coarse steps against, the finest level's distance to the input, the bases that grew.
    double seconds_checks = 0.0;
    DecimateReport decimate;
    RegularMeshReport regular;
    // The finest level's RMS distance to the input over the diagonal: the regular mesh's side (its
    // level check, RegularMeshReport::level_rms), the input's side, and the larger, which the base's
    // growth compares with fidelity_target (CookOptions::fidelity).
    double regular_side_rms = 0.0, input_side_rms = 0.0, finest_rms = 0.0;
    double fidelity_target = 0.0;
    // Every cook tried (CookOptions::fidelity): the base asked for first, then each larger one, and
    // perhaps the closest base again with a level more.
    // A growth whose decimation stopped at the base of the try before (no vertex left that may go)
    // is not cooked again: it is listed with that try's figures and `repeated`.
    struct BaseTry
    {
        double base_ratio = 0.0; // the base asked for (DecimateOptions::target_ratio)
        bool repeated = false;
        bool level_more = false; // the closest base again, with a level more
        size_t base_triangles = 0, levels = 0, bytes = 0;
        double regular_side_rms = 0.0, input_side_rms = 0.0;
        double rms() const { return std::max(regular_side_rms, input_side_rms); }
    };
    std::vector<BaseTry> base_tries;
};

// Throws Error when the input cannot be cooked (no usable triangle, an extent too large for the
// grid at the requested precision). `regular`, when given, receives the regular mesh as cooked
// (of the cook kept): its positions are the ones the runtime rebuilds from the asset, bit for bit.
std::vector<uint8_t> cookAsset(const Mesh& input, const CookOptions& options, CookReport* report = nullptr,
                               RegularMesh* regular = nullptr);

// The uniform mesh of a loaded level of an asset, as the runtime rebuilds it (all the vertices up
// to that level, the level's triangles).
Mesh levelMesh(const Asset* asset, uint32_t level);

// Puts the base mesh in the order the base section codes it: faces along a traversal that keeps
// each next face beside a recent one, each rotated to start on the shared side, vertices numbered
// by first use. The cover sets, errors and feature edges follow their triangles and vertices.
BaseMesh orderForCoding(const BaseMesh& base);

} // namespace wavelod
