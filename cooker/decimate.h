// The base mesh: topology-preserving vertex decimation after Schroeder, Zarge and Lorensen,
// "Decimation of Triangle Meshes" (SIGGRAPH 1992), as section 2.2 of the wavelet LOD paper uses
// it, with each base triangle carrying its *triangle cover set*: the initial triangles it stands
// for, merged by union whenever triangles are replaced.
//
//   classify v:  simple | boundary | interior edge | corner | complex
//   seed(v)   =  distance to the fan's average plane (simple), or to the line through its two
//                boundary / feature neighbours (boundary, interior edge): the queue's first key
//   error(v)  =  the measured error of removing v: the largest distance from the new patch of
//                the input vertices removed so far over v's fan (and v), and from the new
//                triangles to the old fan; vertices leave the queue in this order
//   bound     =  per triangle, accumulated over removals: a bound of its distance to the input
//                (sampled, not proven: docs/decimation.md)
//   remove v  =  delete its fan, fill the hole by recursive loop splitting (along the feature
//                line first for an interior-edge vertex, so creases survive as base edges)
//
//         a2 ---- a1               a2 ---- a1
//        /  \    /  \             /    _/   \ .
//      a3 -- v ---- a0    ==>    a3 __/ ---- a0    (one removal: k triangles -> k-2)
//        \  /    \  /             \    \_   / .
//         a4 ---- a5               a4 ---- a5
//
// Corners and complex (non-manifold) vertices are never removed; a removal is refused when it
// would change the topology, create a non-manifold or duplicate edge or face, turn a new
// triangle too far from the old triangle it replaces, or make a sliver.
#pragma once

#include "mesh.h"

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace wavelod
{

struct DecimateOptions
{
    // Stop criteria; decimation stops at the first one met. 0 disables a criterion.
    size_t target_triangles = 0;
    double target_ratio = 0.0; // of the input's (cleaned) triangle count
    // The ratio's count at most this (0: no cap); the cook's default base (CookOptions).
    size_t max_ratio_triangles = 0;
    double max_error = 0.0; // error bound, relative to the input's bounding-box diagonal

    // An edge whose dihedral angle exceeds this (degrees) is a feature edge and survives as a
    // chain of base edges.
    double feature_angle = 30.0;
    // A new triangle may turn at most this far (degrees) from the old triangle nearest its centroid
    // (the one it replaces there; the fan's average plane would refuse every removal along a crease).
    double max_normal_angle = 80.0;
    // Smallest allowed new-triangle quality, 4 sqrt(3) area / (sum of squared edge lengths):
    // 1 for an equilateral triangle, 0 for a degenerate one.
    double min_triangle_quality = 0.01;

    // Threads for the removal loop (0: all hardware threads; 1: this thread only). A second
    // thread removes half of the mesh beside the first in the regional rounds, and elsewhere
    // plans removals ahead and merges the cover sets; the result is the same for any count.
    unsigned threads = 0;

    // Meshes with at least this many vertices remove their small errors region by region, for the
    // caches and the second core (docs/decimation.md, "Speed"): while the mesh has more than 16
    // times the target's triangles (and 1/32 of the input's), the keys below a rising threshold
    // are taken block by block of 1,024 vertices in Morton order; in a block, each vertex whose
    // key is the smallest of its neighbourhood is measured, and goes if its error still is below
    // the threshold and the smallest. Each round takes the two halves of the vertex order apart
    // first (the vertices whose neighbours are all in their own half), then what is left along
    // the cut. The threshold grows by sqrt(2) each round. After that, and on smaller meshes,
    // removals follow the key alone. 0: always; SIZE_MAX: never.
    size_t regional_min_vertices = size_t(1) << 18;

    // Called now and then with the fraction of the work done (0 to 1), for a progress display.
    std::function<void(double)> progress;
};

enum class VertexClass : uint8_t
{
    Simple,       // a closed fan with no feature edge, or one (the loose end of a crease)
    Boundary,     // an open fan, no feature edges
    InteriorEdge, // a closed fan with exactly two feature edges
    Corner,       // three or more feature edges, or a boundary vertex with a feature edge
    Complex,      // the triangles around it do not form one fan (non-manifold)
};

enum class Refusal : uint8_t
{
    Topology,      // the hole is too small to fill without changing topology
    DuplicateEdge, // a new edge (or face) already exists elsewhere: it would be non-manifold
    NormalFlip,    // a new triangle faces away from the fan, or turns more than max_normal_angle from the old
                   // triangle nearest its centroid
    Quality,       // a new triangle is below min_triangle_quality
    NoSplit,       // no split plane divides the hole's loop cleanly
    ErrorLimit,    // the removal's error bound exceeds max_error
    NotRemovable,  // (internal) a corner or complex vertex; never counted
};
constexpr size_t kRefusalCount = 6;
const char* refusalName(Refusal refusal);

enum class StopReason : uint8_t
{
    TargetTriangles, // reached the target triangle count (or ratio)
    MaxError,        // every remaining removal would exceed the error bound
    NoCandidates,    // no vertex can be removed any more
};
const char* stopReasonName(StopReason reason);

// Cover sets of the base triangles, stored as sorted index ranges. A cover holds the union of the
// covers of the triangles its base triangle replaced (the paper's rule), closed over the
// triangle's barycentric grid of step 1/4: the input triangle nearest to each of those 15 points
// belongs to the cover too. The input triangles are put
// in a spatial (Morton) order of their centroids; a cover set is a list of ranges of positions in
// that order. Covers are spatially compact, so a set of thousands of triangles takes a few dozen
// ranges, and covers of neighbouring base triangles overlap without being copied index by index.
struct CoverSets
{
    struct Range
    {
        uint32_t begin, end; // positions in `order`, end exclusive
    };

    std::vector<uint32_t> order;         // position -> input triangle index
    std::vector<uint32_t> position;      // input triangle -> position (UINT32_MAX if dropped on clean-up)
    std::vector<uint32_t> range_offsets; // base triangle t's ranges are ranges[range_offsets[t] .. [t+1])
    std::vector<Range> ranges;
    std::vector<Bounds> bounds; // per base triangle: the box of its covered input triangles

    size_t triangleCount() const { return bounds.size(); }
    size_t size(size_t t) const; // input triangles covered by base triangle t
    size_t total() const;        // sum of size(t) over all base triangles
    bool contains(size_t t, uint32_t input_triangle) const;

    // Calls f(input_triangle) for every input triangle of t's cover set.
    template <typename F> void forEach(size_t t, F&& f) const
    {
        for (uint32_t r = range_offsets[t]; r < range_offsets[t + 1]; ++r)
            for (uint32_t p = ranges[r].begin; p < ranges[r].end; ++p)
                f(order[p]);
    }
};

struct BaseMesh
{
    Mesh mesh;                                 // compact: only the base vertices, renumbered
    std::vector<uint32_t> source_vertex;       // base vertex -> input vertex (positions are exact copies)
    std::vector<float> triangle_error;         // per base triangle: bound of its distance to the input
    std::vector<uint32_t> feature_edges;       // pairs of base vertices: the crease edges
    std::vector<uint32_t> input_feature_edges; // pairs of input vertices: the input's crease edges
    CoverSets covers;
};

struct DecimateReport
{
    size_t input_vertices = 0, input_triangles = 0;
    size_t dropped_degenerate = 0, dropped_duplicate = 0; // input triangles removed before decimation
    size_t base_vertices = 0, base_triangles = 0;
    size_t removed_vertices = 0;
    size_t refused[kRefusalCount] = {};
    size_t vertex_classes[5] = {};  // of the cleaned input, indexed by VertexClass
    size_t feature_edges = 0;       // in the input
    double error_bound = 0.0;       // largest base triangle error bound (absolute): the base mesh's
                                    // two-sided Hausdorff distance to the input is at most this
    double diagonal = 0.0;          // of the input
    size_t cover_total = 0;         // sum of the cover set sizes
    size_t cover_ranges = 0;        // index ranges that store them
    size_t cover_closure_added = 0; // input triangles added by the grid closure (see CoverSets)
    size_t cover_searches = 0;      // grid points of the closure searched for (the others lie on their cover)
    StopReason stop = StopReason::NoCandidates;
    size_t plans = 0;             // removals worked out (measured), applied or not
    size_t regional_rounds = 0;   // rounds of region-by-region removal (see regional_min_vertices)
    size_t regional_removed = 0;  // vertices removed in them
    double seconds = 0.0;         // in all, and per stage:
    double setup_seconds = 0.0;   // clean-up, feature edges, classification
    double removal_seconds = 0.0; // the removal loop
    double cover_seconds = 0.0;   // the base mesh's extraction and its cover sets
};

// Decimates `input` to a base mesh. Throws Error when the input has no usable triangle (empty or
// all degenerate). Degenerate (repeated-corner) and duplicate triangles are dropped first;
// non-manifold parts are kept as complex vertices.
BaseMesh decimate(const Mesh& input, const DecimateOptions& options, DecimateReport* report = nullptr);

// The class of every vertex of `mesh` with the given feature angle, after the same clean-up as
// decimate() (for tests and reports). Vertices no triangle uses are Complex.
std::vector<VertexClass> classifyVertices(const Mesh& mesh, double feature_angle);

} // namespace wavelod
