// Distance between two surfaces, measured the way Metro does (Cignoni, Rocchini, Scopigno 1998):
// area-weighted samples on one surface, the exact closest point on the other through a BVH, in
// both directions. Every quality figure of the project is reported with it.
#pragma once

#include "bvh.h"
#include "mesh.h"

#include <cstdint>

namespace wavelod
{

struct DistanceOptions
{
    size_t samples = 1000000;    // area samples on each surface
    uint64_t seed = 1;           // same seed, same meshes -> same figures, whatever the thread count
    bool sample_vertices = true; // also measure every vertex (counts towards the maximum only)
    unsigned threads = 0;        // 0: all hardware threads
};

// Distances from the samples of one surface to the other surface.
struct SideDistance
{
    double max = 0.0;
    double mean = 0.0;
    double rms = 0.0;
    size_t samples = 0;     // area samples (the mean and RMS are over these)
    glm::vec3 max_at{0.0f}; // where on the sampled surface the maximum was found
};

struct DistanceReport
{
    SideDistance forward;   // samples on the reference, distance to the candidate
    SideDistance backward;  // samples on the candidate, distance to the reference
    double diagonal = 0.0;  // of the reference's bounding box
    double hausdorff = 0.0; // max of both sides
    double mean = 0.0;      // over the samples of both sides
    double rms = 0.0;       // over the samples of both sides

    double relative(double value) const { return diagonal > 0.0 ? value / diagonal : 0.0; }
    double psnr() const; // 20 log10(diagonal / rms); +inf for identical surfaces
};

// One direction: samples on `from`, distances to the surface indexed by `to`.
SideDistance measureDistance(const Mesh& from, const TriangleBvh& to, const DistanceOptions& options);

// Both directions. Throws Error when either mesh has no triangles.
DistanceReport compareMeshes(const Mesh& reference, const Mesh& candidate,
                             const DistanceOptions& options = {});

} // namespace wavelod
