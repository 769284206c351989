// Range images: the input of the paper's section 2.1. A range image is a rows x cols lattice of
// 3D points measured by a scanner, each valid or not, in the scanner's frame, with the scanner's
// pose in the world. Read and written in the Stanford range-grid PLY format, with the scans of
// one object listed in a `.conf` file; `scanMesh` is a virtual scanner that makes such images
// from a mesh by ray casting, so every test has range data with a known ground truth.
//
// Pose convention (that of the Stanford 3D Scanning Repository's .conf files):
//
//     bmesh FILE tx ty tz qi qj qk qr      world = R(q) * local + t,   q = qr + qi i + qj j + qk k
//
// The scanner sits at the origin of its frame looking down -z, +y up; a `camera` line, when
// present, is read and written the same way and otherwise ignored.
#pragma once

#include "mesh.h"

#include <glm/gtc/quaternion.hpp>
#include <glm/vec3.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace wavelod
{

struct Pose
{
    glm::vec3 translation{0.0f};
    glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f}; // w, x, y, z

    glm::vec3 toWorld(const glm::vec3& local) const { return rotation * local + translation; }
    glm::vec3 toLocal(const glm::vec3& world) const { return glm::inverse(rotation) * (world - translation); }
};

struct RangeImage
{
    uint32_t cols = 0, rows = 0;
    std::vector<glm::vec3> points; // rows * cols, row-major, in the scanner's frame
    std::vector<uint8_t> valid;    // rows * cols
    std::vector<float> confidence; // empty, or rows * cols
    Pose pose;

    size_t index(uint32_t row, uint32_t col) const { return size_t(row) * cols + col; }
    size_t validCount() const;
    glm::vec3 worldPoint(size_t i) const { return pose.toWorld(points[i]); }
    glm::vec3 scannerPosition() const { return pose.translation; }
};

// The most cells a range grid may have (8192 x 8192; scanners make a few million).
constexpr size_t kMaxRangeGridCells = size_t(1) << 26;

// Range-grid PLY: `obj_info num_cols C`, `obj_info num_rows R`, `element vertex N` (x, y, z and
// an optional confidence), `element range_grid R*C` of `list uchar int vertex_indices` holding 0
// or 1 index, row-major; ASCII or binary. Throws Error naming the file for malformed input: grid
// count not rows x cols or over kMaxRangeGridCells, indices of a float type or out of range, a
// non-finite point or confidence, a cell with several points.
RangeImage parseRangeGrid(std::string_view data, const std::string& path);
RangeImage readRangeGrid(const std::string& path);
std::string encodeRangeGrid(const RangeImage& image, bool binary = true);

struct ScanSet
{
    std::vector<std::string> files; // as written in the .conf, relative to its folder
    std::vector<RangeImage> images;
    bool has_camera = false;
    Pose camera;
};

// Reads a .conf and every range grid it lists (`bmesh` lines; files relative to the .conf). A
// file listed twice (under any name: the same file on disk) is refused.
ScanSet readScanConf(const std::string& path);
// Writes each image as DIR/<files[i]> and the .conf as DIR/NAME.conf; every file appears whole or
// not at all. Returns the .conf's path.
std::string writeScanSet(const std::string& dir, const std::string& name, const ScanSet& scans);

struct ScanView
{
    std::string name;    // "front", "left90", ...
    float azimuth = 0;   // degrees about +y, 0 looking at the object's front (from +z)
    float elevation = 0; // degrees above the horizontal
};

struct ScanOptions
{
    uint32_t width = 512, height = 512;
    float noise = 0.0f;   // standard deviation of Gaussian noise along each ray, in mesh units
    float dropout = 0.0f; // probability that a valid sample is dropped
    uint64_t seed = 1;
    float distance = 2.5f; // scanner distance from the centre, in bounding-sphere radii
};

// The paper's set-up: front, left 90 degrees, right 45 degrees.
std::vector<ScanView> paperViews();
// N views evenly spaced around +y, alternating 25 degrees above and below the horizontal so the
// top and bottom are seen too.
std::vector<ScanView> ringViews(int count);
// Parses "front,left90,right45,back,top,bottom,leftN,rightN,upN,downN" (N in degrees).
// Throws Error for an unknown name.
std::vector<ScanView> parseViews(const std::string& list);

// Ray casts `mesh` from each view (perspective, the bounding sphere filling the image) into a range
// image whose pose places it in the mesh's frame. Deterministic for a seed.
ScanSet scanMesh(const Mesh& mesh, const std::vector<ScanView>& views, const ScanOptions& options);

} // namespace wavelod
