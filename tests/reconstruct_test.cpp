// The initial mesh from range images: the marching cubes table, accuracy against the ground truth
// of the virtual scanner, open where unseen, closed and of the right genus where seen all round.
#include "fixtures.h"

#include "bvh.h"
#include "distance.h"
#include "error.h"
#include "io/mesh_io.h"
#include "mesh_report.h"
#include "range_image.h"
#include "reconstruct.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cmath>

using namespace wavelod;

namespace
{

std::vector<ScanView> fullCoverage()
{
    std::vector<ScanView> views = ringViews(16);
    for (const char* extra : {"top", "bottom", "up60", "down60"})
        views.push_back(parseViews(extra)[0]);
    return views;
}

// Distances from the reconstruction to the original (every point of the output should lie on the
// scanned surface) and from the original's seen part to the reconstruction.
struct Accuracy
{
    double rms = 0.0, hausdorff = 0.0;
};

Accuracy measure(const Mesh& original, const Mesh& reconstruction)
{
    DistanceOptions options;
    options.samples = 200000;
    DistanceReport r = compareMeshes(original, reconstruction, options);
    return {r.backward.rms, r.backward.max};
}

} // namespace

TEST_CASE("reconstruct: the generated case table makes a closed, outward-facing sphere")
{
    // At a coarse voxel a sphere runs through many cube cases; it must come out closed,
    // manifold, one piece of genus 0, facing outwards, with the right volume.
    Mesh sphere = test::icosphere(5, 1.0f);
    ScanOptions options;
    options.width = options.height = 128;
    ScanSet scans = scanMesh(sphere, fullCoverage(), options);
    ReconstructOptions ro;
    ro.voxel = 0.06f;
    Mesh m = reconstructFromScans(scans, ro);
    MeshReport r = analyzeMesh(m);
    CHECK(r.isClosed());
    CHECK(r.isManifold());
    CHECK(r.isConsistentlyOriented());
    REQUIRE(r.genus);
    CHECK(*r.genus == 0);
    CHECK(r.components == 1);
    // Outward normals: the signed volume is positive.
    double volume = 0.0;
    for (size_t t = 0; t < m.triangleCount(); ++t)
        volume += glm::dot(glm::dvec3(m.positions[m.indices[t * 3]]),
                           glm::cross(glm::dvec3(m.positions[m.indices[t * 3 + 1]]),
                                      glm::dvec3(m.positions[m.indices[t * 3 + 2]]))) /
                  6.0;
    CHECK(volume == doctest::Approx(4.0 / 3.0 * M_PI).epsilon(0.03));
}

TEST_CASE("reconstruct: 8 views of the bunny and fandisk at 512x512 are within a fraction of a voxel")
{
    for (const std::string& path : {test::bunnyPath(), test::fandiskPath()})
    {
        CAPTURE(path);
        Mesh original = readMesh(path);
        const float voxel = float(computeBounds(original).diagonal()) / 256.0f;
        ScanSet scans = scanMesh(original, ringViews(8), ScanOptions{});
        ReconstructOptions options;
        options.voxel = voxel;
        ReconstructReport report;
        Mesh m = reconstructFromScans(scans, options, &report);
        Accuracy a = measure(original, m);
        MESSAGE(path << ": voxel " << voxel << ", RMS " << a.rms / voxel << " voxel, Hausdorff "
                     << a.hausdorff / voxel << " voxel, " << m.triangleCount() << " triangles in "
                     << report.seconds << " s");
        CHECK(a.rms < 0.5 * voxel);
        CHECK(a.hausdorff < 3.0 * voxel);
        MeshReport topology = analyzeMesh(m);
        CHECK(topology.non_manifold_edges == 0);
        CHECK(topology.degenerate_triangles == 0);

        // With noise of 0.2 voxel along the rays the RMS stays under one voxel.
        ScanOptions noisy;
        noisy.noise = 0.2f * voxel;
        Mesh n = reconstructFromScans(scanMesh(original, ringViews(8), noisy), options);
        Accuracy b = measure(original, n);
        MESSAGE("  with noise 0.2 voxel: RMS " << b.rms / voxel << " voxel, Hausdorff " << b.hausdorff / voxel
                                               << " voxel");
        CHECK(b.rms < 1.0 * voxel);
    }
}

TEST_CASE("reconstruct: full coverage gives a closed manifold of the input's genus")
{
    Mesh bunny = readMesh(test::bunnyPath());
    Mesh torus = test::torus(96, 48, 1.0f, 0.35f);
    for (const Mesh* input : {&bunny, &torus})
    {
        const float voxel = float(computeBounds(*input).diagonal()) / 256.0f;
        ScanOptions options;
        options.width = options.height = 384;
        ReconstructOptions ro;
        ro.voxel = voxel;
        Mesh m = reconstructFromScans(scanMesh(*input, fullCoverage(), options), ro);
        MeshReport before = analyzeMesh(*input), after = analyzeMesh(m);
        CHECK(after.isClosed());
        CHECK(after.isManifold());
        CHECK(after.isConsistentlyOriented());
        CHECK(after.degenerate_triangles == 0);
        CHECK(after.components == 1);
        REQUIRE(after.genus);
        CHECK(*after.genus == *before.genus);
    }
}

TEST_CASE("reconstruct: the paper's three views leave the unseen back open")
{
    Mesh bunny = readMesh(test::bunnyPath());
    const float voxel = float(computeBounds(bunny).diagonal()) / 200.0f;
    ScanOptions options;
    options.width = options.height = 256;
    ScanSet scans = scanMesh(bunny, paperViews(), options);
    ReconstructOptions ro;
    ro.voxel = voxel;
    Mesh m = reconstructFromScans(scans, ro);
    MeshReport r = analyzeMesh(m);
    CHECK(!r.isClosed()); // the back (and what the three views miss) stays open

    // No triangle lies where no view saw: each is within the band of some scanned point.
    Mesh cloud;
    for (const RangeImage& image : scans.images)
        for (size_t i = 0; i < image.points.size(); ++i)
            if (image.valid[i])
            {
                uint32_t base = uint32_t(cloud.positions.size());
                glm::vec3 p = image.worldPoint(i);
                cloud.positions.insert(cloud.positions.end(), {p, p, p});
                cloud.indices.insert(cloud.indices.end(), {base, base + 1, base + 2});
            }
    TriangleBvh points(cloud);
    size_t far = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t)
    {
        glm::vec3 c = (m.positions[m.indices[t * 3]] + m.positions[m.indices[t * 3 + 1]] +
                       m.positions[m.indices[t * 3 + 2]]) /
                      3.0f;
        far += std::sqrt(points.closestPoint(c).distance_sq) > (ro.band + 2.0f) * voxel;
    }
    CHECK(far == 0);
    // And the reconstruction is accurate where it exists.
    CHECK(measure(bunny, m).rms < 0.5 * voxel);
}

TEST_CASE("reconstruct: lattice normals face the scanner and skip depth jumps")
{
    RangeImage image;
    image.cols = 3;
    image.rows = 3;
    for (uint32_t r = 0; r < 3; ++r)
        for (uint32_t c = 0; c < 3; ++c)
        {
            // A plane facing the scanner, except the right column far behind it (a depth jump).
            float z = c == 2 ? -50.0f : -10.0f;
            image.points.push_back({float(c) * 0.1f, -float(r) * 0.1f, z});
            image.valid.push_back(1);
        }
    std::vector<glm::vec3> n = latticeNormals(image, 4.0f);
    CHECK(n[4].z == doctest::Approx(1.0f)); // centre: toward the scanner at the origin (+z)
    CHECK(n[0].z == doctest::Approx(1.0f));
    CHECK(glm::length(n[5]) == 0.0f); // across the jump only: no usable triangle

    ScanSet empty;
    empty.images.push_back(RangeImage{});
    empty.files.push_back("none.ply");
    CHECK_THROWS_AS(reconstructFromScans(empty, {}), Error);
}
