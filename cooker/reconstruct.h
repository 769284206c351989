// The initial mesh from range images (the paper's section 2.1): per lattice point a tangent plane
// whose normal is the mean of the normals of its (up to) four lattice triangles, a signed distance
// at voxel corners from the tangent planes of nearby points of all images, integrated with weights
// in the manner of Curless and Levoy's VRIP (SIGGRAPH 1996), and marching cubes over the zero set.
//
// Only a band of corners around the points is stored (a hash of corner -> weighted distance), so
// memory grows with the surface, not the volume, and space no scan saw is left empty rather than
// filled with false surface. Marching cubes uses a case table generated from one ambiguity rule on
// the cube faces (the inside corners of an ambiguous face are cut off separately), which both
// cubes sharing a face apply alike: the output is watertight and edge-manifold wherever the band
// is closed.
#pragma once

#include "mesh.h"
#include "range_image.h"

namespace wavelod
{

struct ReconstructOptions
{
    float voxel = 0.0f;      // voxel size in the scans' units; 0: twice the median point spacing
    float band = 2.0f;       // half-width of the band along each point's normal, in voxels
    float footprint = 1.25f; // a point reaches corners this far from its normal line, in voxels
    float max_edge =
        4.0f; // lattice triangles with an edge over max_edge x the local spacing span a depth jump
    float min_weight = 0.05f;   // corners with less accumulated weight are treated as unseen
    float border_pixels = 4.0f; // the weight ramps up over this many pixels from an image's edge or hole
    unsigned threads = 0;       // 0: all hardware threads
};

struct ReconstructReport
{
    float voxel = 0.0f;
    size_t points = 0;         // valid lattice points used
    size_t skipped_points = 0; // valid points without a usable lattice triangle
    size_t corners = 0;        // band corners stored
    size_t cubes = 0;          // cubes with all eight corners seen
    size_t triangles = 0;
    double seconds = 0.0;
};

// Lattice-point normals of one image, in its scanner frame, oriented toward the scanner (zero for
// invalid points and points without a usable lattice triangle).
std::vector<glm::vec3> latticeNormals(const RangeImage& image, float max_edge);

// Throws Error when the scans hold no usable point.
Mesh reconstructFromScans(const ScanSet& scans, const ReconstructOptions& options,
                          ReconstructReport* report = nullptr);

} // namespace wavelod
