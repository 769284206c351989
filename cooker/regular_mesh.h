// The regular mesh and its wavelet coefficients (the paper's section 3.2): the base mesh split
// 1->4 level by level; each new vertex is predicted from its edge (the averaging step) and then
// moved along the line through the prediction parallel to the mean normal of the edge's two
// triangles, to the nearest intersection with a triangle of the base triangle's cover set that
// faces the same way (Fig. 4). The displacement is the coefficient: a scalar along that normal
// where the line finds the surface, a full vector to the closest covered point where it does not.
//
// The search goes through the cover set only: one BVH over the initial mesh, every query filtered
// by cover membership, so a level costs O(n log n).
//
// Connectivity, prediction and normals are the runtime's own (runtime/src/subdivision.h), and with a
// coefficient step the analysis runs in a closed loop with the runtime's reconstruction: every
// vertex is placed where the runtime will put it, quantization included (docs/format.md,
// "Floating point and the closed loop").
#pragma once

#include "decimate.h"
#include "mesh.h"

#include "subdivision.h"

#include <array>
#include <cstdint>
#include <vector>

namespace wavelod
{

// The averaging step. The butterfly stencil is the default because it measurably lowers the
// coefficient energy (the sum of squared displacements): by 32 % on the bunny and 41 % on fandisk,
// where the crease curves' rule does most of it (the figure moves with the base mesh: 23-38 % on
// fandisk's earlier ones), with a lower RMS distance at the finest level
// (tests/regular_mesh_test.cpp checks both).
enum class Prediction : uint8_t
{
    Midpoint,  // the edge's midpoint: all the weight on the edge
    Butterfly, // the 8-point butterfly stencil (Dyn, Levin, Gregory 1990), weights 1/2, 1/8, -1/16;
               // the midpoint where it would reach across a crease; creases and boundaries follow
               // their curve (RegularMeshOptions::curves)
};

struct RegularMeshOptions
{
    Prediction prediction = Prediction::Butterfly;
    // With the butterfly: crease and boundary edges take the four-point rule along their curve
    // (detail::predictVertex, the format's kFlagCurves) rather than their midpoint.
    bool curves = true;
    // 0: the first level whose triangle count reaches the initial mesh's, or the last one before a
    // level that would move the surface away from the input (RegularMeshReport::dropped_level).
    int levels = 0;
    size_t max_triangles = size_t(1) << 24; // a cap on the finest level (memory)
    // A hit farther from the prediction than this many times the edge's length is implausible;
    // the vertex then takes a vector coefficient to the closest covered point.
    float max_hit_distance = 1.0f;
    // A hit farther than this many times the closest covered point that faces the same way (plus
    // quantization's slack) has found another part of the surface (across a notch, down a wall):
    // the vertex takes a vector coefficient to the closest covered point instead. 0: any hit;
    // otherwise at least 1 (below it every hit is farther than the closest point).
    float max_hit_over_closest = 2.0f;
    // Closed-loop quantization (the asset): each coefficient is rounded to this step and the vertex
    // placed where the runtime will put it before the finer levels are predicted from it. 0 keeps
    // the analysis in floating point.
    float coefficient_step = 0.0f;
    // Coarse levels quantized more coarsely (the format's kFlagLevelSteps): with L levels planned,
    // level j < L - 1 takes coefficient_step times coarse_step_growth^(L - 1 - j), at most twice it,
    // rounded to the format's eighths (format::levelStep); the two finest keep coefficient_step. A
    // coarse level's rounding is made up by the levels below, which predict from its quantized
    // vertices, and its bytes come first in every prefix: on the bunny (4 levels: 2 and 1.375 times
    // for levels 1 and 2) the prefixes of levels 1-3 take 3-9 % fewer bytes, the whole asset 0.1 %
    // more, at the same PSNR (docs/benchmarks.md). On a smooth shape the finer levels pay more than
    // that, and cookAsset cooks on one step instead (CookReport::coarse_steps). More than twice costs
    // the finer levels more than it saves (the bunny with 3 and 2 times: its finest level 1 % larger
    // and 0.15 dB farther). 1: one step for every level.
    double coarse_step_growth = 1.4142135623730951;
};

// The step code of level j (1-based) of `levels` planned with the given growth: see
// RegularMeshOptions::coarse_step_growth.
uint8_t coarseStepCode(double growth, int levels, int j);

enum class CoefficientKind : uint8_t
{
    Normal, // displacement = scalar * normal
    Vector, // displacement = vector (no plausible hit along the normal)
};

struct Coefficient
{
    CoefficientKind kind = CoefficientKind::Normal;
    float scalar = 0.0f;
    glm::vec3 vector{0.0f};
    std::array<int32_t, 3> quantized{}; // with a coefficient step: scalar in [0], vector in [0..2]
};

struct RegularLevel
{
    std::vector<std::array<uint32_t, 2>> edges; // new vertex i sits on the previous level's edge (a, b)
    std::vector<glm::vec3> normals;             // unit mean normal of each new vertex's edge
    std::vector<Coefficient> coefficients;
    std::vector<uint32_t> indices;    // the level's triangles, into RegularMesh::positions
    std::vector<uint32_t> face_owner; // base triangle each triangle lies in
    size_t scalar_count = 0;
    uint8_t step_code = 0; // its coefficients' step: format::levelStep(coefficient_step, step_code)
    float step = 0.0f;     // that step (0 without a coefficient step)
};

struct RegularMesh
{
    std::vector<glm::vec3> positions; // base vertices, then each level's new vertices in order
    std::vector<uint32_t> base_indices;
    std::vector<RegularLevel> levels;
    std::vector<detail::Level> topology; // the runtime's connectivity of levels 0..L (edges below L)

    size_t vertexCount(size_t level) const; // vertices up to and including `level` (0 = base)
    Mesh mesh(size_t level) const;          // the regular mesh of `level` (0 = base)
};

struct RegularMeshReport
{
    size_t levels = 0;
    size_t vertices = 0, triangles = 0; // of the finest level
    size_t scalar_coefficients = 0, vector_coefficients = 0;
    double coefficient_energy = 0.0; // sum of squared displacement lengths over all levels
    // Per level 0..L, the sampled distance of its surface to the initial mesh (RMS over the
    // diagonal, area-weighted at the centroids of about 16,384 of its triangles, evenly spread;
    // triangles of base triangles without a cover set left out): a check that
    // each level follows the input more closely than the one before. On a base too coarse for the
    // cover-set search, new vertices can land apart from each other and their triangles cut
    // through space (fandisk at 64 base triangles: level 4 was farther from the input than level 3).
    std::vector<double> level_rms;
    // With automatic levels, the level that was built, found farther from the input than the one
    // before (levelMovesAway), and left out (0: none; level 1 is always kept, farther or not);
    // level_rms then holds the kept levels and dropped_rms its RMS.
    size_t dropped_level = 0;
    double dropped_rms = 0.0;
    double seconds = 0.0;

    double scalarFraction() const
    {
        size_t n = scalar_coefficients + vector_coefficients;
        return n ? double(scalar_coefficients) / double(n) : 1.0;
    }
};

// The level check's rule: a level whose sampled RMS (RegularMeshReport::level_rms) is `rms` lies
// farther from the input than the one before it, at `previous`, by more than rounding.
bool levelMovesAway(double rms, double previous);

// Builds the regular mesh of `base` (decimated from `initial`) and its coefficients.
RegularMesh buildRegularMesh(const Mesh& initial, const BaseMesh& base, const RegularMeshOptions& options,
                             RegularMeshReport* report = nullptr);

} // namespace wavelod

namespace wavelod
{

// The lifted variant of the analysis (section 3.1's filters with alpha from the inner products;
// Lounsbery, DeRose, Warren 1997): instead of keeping the coarse vertices on the surface, each
// coarse vertex absorbs the details it would otherwise lose, v' = v + sum_m alpha(v, m) d_m, with
// alpha making each wavelet orthogonal to its two parents' scaling functions. The scaling
// functions are the piecewise-linear hats of polyhedral subdivision and the inner products the
// exact integrals of hats over the level's triangles; details use the midpoint prediction.
//
// Returns, for every level 0..L, the positions of that level's vertices after lifting from the
// finest level down (level L is the regular mesh itself). Truncating at level j and drawing
// regular.mesh(j)'s triangles on these positions is the lifted scheme's level-j approximation.
std::vector<std::vector<glm::vec3>> liftedLevels(const RegularMesh& regular);

} // namespace wavelod
