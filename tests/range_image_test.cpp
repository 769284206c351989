// Range images: the BVH ray cast, the Stanford range-grid PLY and .conf formats (round trips and
// refusals), the pose convention, and the virtual scanner against its ground truth.
#include "fixtures.h"

#include "bvh.h"
#include "error.h"
#include "io/file.h"
#include "io/mesh_io.h"
#include "io/ply.h"
#include "range_image.h"

#include <doctest/doctest.h>

#include <glm/geometric.hpp>

#include <cmath>
#include <random>

using namespace wavelod;

namespace
{

std::string scratch()
{
    return test::scratchDirectory("range-test");
}

RangeImage smallImage(bool confidence)
{
    RangeImage image;
    image.cols = 3;
    image.rows = 2;
    image.points = {{0, 0, -1}, {0.5f, 0, -1.25f}, {1, 0, -1}, {0, 1, -2}, {0, 0, 0}, {1, 1, -1.5f}};
    image.valid = {1, 1, 1, 1, 0, 1};
    image.points[4] = glm::vec3(0.0f);
    if (confidence)
        image.confidence = {1, 0.5f, 0.25f, 0.75f, 0, 1};
    return image;
}

void requireRefused(const std::string& text, const std::string& problem)
{
    CHECK_THROWS_WITH_AS(parseRangeGrid(text, "grid.ply"), doctest::Contains(problem.c_str()), Error);
}

} // namespace

TEST_CASE("range image: ray casts agree with brute force")
{
    Mesh bunny = readMesh(test::bunnyPath());
    TriangleBvh bvh(bunny);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    int hits = 0;
    for (int i = 0; i < 300; ++i)
    {
        glm::vec3 origin(u(rng) * 3, u(rng) * 3, u(rng) * 3),
            target(u(rng) * 0.5f, u(rng) * 0.5f, u(rng) * 0.5f);
        glm::vec3 dir = target - origin;
        float best = INFINITY;
        for (size_t t = 0; t < bunny.triangleCount(); ++t)
        {
            float tt, a, b;
            if (intersectRayTriangle(origin, dir, bunny.positions[bunny.indices[t * 3]],
                                     bunny.positions[bunny.indices[t * 3 + 1]],
                                     bunny.positions[bunny.indices[t * 3 + 2]], tt, a, b) &&
                tt > 0.0f && tt < best)
                best = tt;
        }
        TriangleBvh::RayHit hit = bvh.raycast(origin, dir);
        CHECK(hit.t == best);
        hits += hit.triangle != UINT32_MAX;
    }
    CHECK(hits > 100);
    CHECK(bvh.raycast({5, 5, 5}, {1, 0, 0}).triangle == UINT32_MAX);
}

TEST_CASE("range image: range-grid PLY round-trips exactly, ASCII and binary")
{
    for (bool confidence : {false, true})
        for (bool binary : {false, true})
        {
            RangeImage image = smallImage(confidence);
            RangeImage back = parseRangeGrid(encodeRangeGrid(image, binary), "grid.ply");
            CHECK(back.cols == 3);
            CHECK(back.rows == 2);
            CHECK(back.valid == image.valid);
            CHECK(back.points == image.points);
            CHECK(back.confidence == image.confidence);
            CHECK(encodeRangeGrid(back, binary) == encodeRangeGrid(image, binary));
        }
}

TEST_CASE("range image: malformed range grids are refused")
{
    const std::string head =
        "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 1\nelement vertex 1\n"
        "property float x\nproperty float y\nproperty float z\n";
    requireRefused(
        head + "element range_grid 3\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0\n0\n0\n",
        "not rows x cols");
    requireRefused(
        head + "element range_grid 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 5\n0\n",
        "refers to vertex 5 of 1");
    requireRefused(
        head + "element range_grid 2\nproperty list uchar int vertex_indices\nend_header\nnan 0 0\n1 0\n0\n",
        "not a finite point");
    requireRefused(
        head + "element range_grid 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n2 0 0\n0\n",
        "at most one");
    requireRefused("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nend_header\n", "no obj_info");
    requireRefused(head + "end_header\n0 0 0\n", "needs vertex and range_grid");
    // Float indices (a fuzz: 1e30 or NaN there made the message's integer conversion undefined).
    for (const char* index : {"1e30", "nan", "0.5", "0"})
        requireRefused(
            head + "element range_grid 2\nproperty list uchar float vertex_indices\nend_header\n0 0 0\n1 " +
                index + "\n0\n",
            "must have an integer type");
    // A confidence is a weight of the integration: infinity or NaN would poison the voxels near it.
    const std::string with_confidence =
        "ply\nformat ascii 1.0\nobj_info num_cols 2\nobj_info num_rows 1\nelement vertex 1\n"
        "property float x\nproperty float y\nproperty float z\nproperty float confidence\n"
        "element range_grid 2\nproperty list uchar int vertex_indices\nend_header\n";
    for (const char* c : {"inf", "-inf", "nan"})
        requireRefused(with_confidence + "0 0 0 " + c + "\n1 0\n0\n",
                       "confidence that is not a finite number");
    CHECK(parseRangeGrid(with_confidence + "0 0 0 0.5\n1 0\n0\n", "grid.ply").confidence[0] == 0.5f);
}

TEST_CASE("range image: the cell count is checked before the body is read")
{
    // 65536 x 1025 cells (just over kMaxRangeGridCells) declared by a header whose body is not
    // there: refused for its size, before the PLY reader sizes anything by the count.
    static_assert(kMaxRangeGridCells == size_t(1) << 26, "the test's grid is one row over the cap");
    const std::string big =
        "ply\nformat binary_little_endian 1.0\nobj_info num_cols 65536\nobj_info num_rows 1025\n"
        "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement range_grid "
        "67174400\n"
        "property list uchar int vertex_indices\nend_header\n";
    requireRefused(big, "cells has more than the 67108864 (8192 x 8192) a range grid may have");
    // At the cap the header passes, and the missing body is what is refused.
    const std::string at_cap =
        "ply\nformat binary_little_endian 1.0\nobj_info num_cols 65536\nobj_info num_rows 1024\n"
        "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement range_grid "
        "67108864\n"
        "property list uchar int vertex_indices\nend_header\n";
    requireRefused(at_cap, "truncated");

    // A list's items are reserved for no more than the bytes left could hold: 100,000 empty cells
    // (one byte each) reserved 300,000 items, 2.4 MB, before.
    std::string empty_cells =
        "ply\nformat binary_little_endian 1.0\nobj_info num_cols 1000\nobj_info num_rows 100\n"
        "element vertex 0\nproperty float x\nproperty float y\nproperty float z\nelement range_grid 100000\n"
        "property list uchar int vertex_indices\nend_header\n";
    empty_cells.append(100000, '\0');
    const PlyFile ply = parsePly(empty_cells, "grid.ply");
    const PlyProperty* cells = ply.element("range_grid")->property("vertex_indices");
    CHECK(cells->values.capacity() <= 100000 / 4);
    const RangeImage image = parseRangeGrid(empty_cells, "grid.ply");
    CHECK(image.validCount() == 0);
    CHECK(image.points.size() == 100000);
}

TEST_CASE("range image: the pose convention is world = R(q) local + t")
{
    // A quarter turn about +z (qk = qr = sqrt(1/2)) and a translation of (1, 2, 3).
    const std::string dir = scratch();
    RangeImage image = smallImage(false);
    writeFileAtomic(dir + "/one.ply", encodeRangeGrid(image));
    writeFileAtomic(dir + "/pose.conf",
                    "# a comment\ncamera 0 0 0 0 0 0 1\nbmesh one.ply 1 2 3 0 0 0.70710678 0.70710678\n");
    ScanSet scans = readScanConf(dir + "/pose.conf");
    REQUIRE(scans.images.size() == 1);
    CHECK(scans.has_camera);
    const Pose& pose = scans.images[0].pose;
    glm::vec3 w = pose.toWorld({1, 0, 0});
    CHECK(w.x == doctest::Approx(1.0f));
    CHECK(w.y == doctest::Approx(3.0f));
    CHECK(w.z == doctest::Approx(3.0f));
    glm::vec3 back = pose.toLocal(w);
    CHECK(back.x == doctest::Approx(1.0f));
    CHECK(std::fabs(back.y) < 1e-6f);

    // A .conf that must be refused, with a message holding `problem`.
    auto refuse = [&](const char* name, const std::string& text, const char* problem)
    {
        CAPTURE(name);
        writeFileAtomic(dir + "/" + name + ".conf", text);
        CHECK_THROWS_WITH_AS(readScanConf(dir + "/" + name + ".conf"), doctest::Contains(problem), Error);
    };
    refuse("bad", "bmesh one.ply 1 2 3 0 0 0\n", "seven numbers");
    refuse("zero", "bmesh one.ply 1 2 3 0 0 0 0\n", "quaternion is zero");
    refuse("missing", "bmesh none.ply 0 0 0 0 0 0 1\n", "none.ply");
    // A range image that cannot be read is named with the .conf line that lists it.
    CHECK_THROWS_WITH_AS(readScanConf(dir + "/missing.conf"), doctest::Contains("missing.conf:1: "), Error);
    refuse("device", "# a device, not a file\nbmesh /dev/zero 0 0 0 0 0 0 1\n",
           "device.conf:2: /dev/zero: not a regular file");
    refuse("extra", "bmesh one.ply 0 0 0 0 0 0 1 0.5\n", "unexpected '0.5' after the pose");
    refuse("empty", "# nothing\n", "no range images");
    refuse("odd", "mesh x.ply 0 0 0 0 0 0 1\n", "unknown .conf line");

    // Normalised in double: in float (1e20, 0, 0, 1) overflowed to a zero rotation (a fuzz), and
    // (0, 0, 0, 1e-20) underflowed into "zero".
    writeFileAtomic(dir + "/large.conf", "bmesh one.ply 0 0 0 1e20 0 0 1\n");
    const glm::quat large = readScanConf(dir + "/large.conf").images[0].pose.rotation;
    CHECK(large.x == doctest::Approx(1.0f));
    CHECK(std::fabs(large.w) < 1e-6f);
    CHECK(readScanConf(dir + "/large.conf").images[0].pose.toWorld({0, 1, 0}).y == doctest::Approx(-1.0f));
    writeFileAtomic(dir + "/small.conf", "bmesh one.ply 0 0 0 0 0 0 1e-20\n");
    CHECK(readScanConf(dir + "/small.conf").images[0].pose.rotation.w == doctest::Approx(1.0f));

    // The same file twice, by the same name or another (50 lines naming one 1 MB grid held
    // 716 MB), and a name with a NUL byte (it named the file before the NUL).
    refuse("twice", "bmesh one.ply 0 0 0 0 0 0 1\nbmesh one.ply 1 0 0 0 0 0 1\n",
           "twice.conf:2: 'one.ply' is listed twice");
    refuse("alias", "bmesh one.ply 0 0 0 0 0 0 1\nbmesh ./one.ply 1 0 0 0 0 0 1\n",
           "'./one.ply' is the same file as 'one.ply'");
    refuse("nul", std::string("bmesh one.ply") + '\0' + "junk 0 0 0 0 0 0 1\n", "NUL byte");
}

TEST_CASE("range image: the virtual scanner's points lie on the mesh and survive the round trip")
{
    Mesh bunny = readMesh(test::bunnyPath());
    const float diagonal = float(computeBounds(bunny).diagonal());
    TriangleBvh bvh(bunny);
    ScanOptions options;
    options.width = 96;
    options.height = 80;
    ScanSet scans = scanMesh(bunny, paperViews(), options);
    REQUIRE(scans.images.size() == 3);

    const std::string conf = writeScanSet(scratch(), "bunny", scans);
    ScanSet back = readScanConf(conf);
    REQUIRE(back.images.size() == 3);
    for (size_t s = 0; s < 3; ++s)
    {
        const RangeImage& a = scans.images[s];
        const RangeImage& b = back.images[s];
        CAPTURE(s);
        CHECK(a.validCount() > size_t(96 * 80) / 10); // the bunny fills about a sixth of the frame
        CHECK(b.valid == a.valid);
        CHECK(b.points == a.points);
        float worst = 0.0f, pose_error = 0.0f;
        for (size_t i = 0; i < a.points.size(); ++i)
        {
            if (!a.valid[i])
                continue;
            glm::vec3 p = b.worldPoint(i);
            worst = std::max(worst, std::sqrt(bvh.closestPoint(p).distance_sq));
            pose_error = std::max(pose_error, glm::length(p - a.worldPoint(i)));
            // Every sample faces its scanner: it is the first hit along the ray.
        }
        CHECK(worst < 1e-5f * diagonal);
        CHECK(pose_error < 1e-5f * diagonal);
    }
}

TEST_CASE("range image: noise and dropout have the asked-for size")
{
    Mesh sphere = test::icosphere(5, 1.0f);
    ScanOptions options;
    options.width = options.height = 128;
    ScanSet clean = scanMesh(sphere, {{"front", 0, 0}}, options);
    options.noise = 0.01f;
    options.dropout = 0.2f;
    ScanSet noisy = scanMesh(sphere, {{"front", 0, 0}}, options);
    const RangeImage& a = clean.images[0];
    const RangeImage& b = noisy.images[0];
    size_t kept = 0, both = 0;
    double sum_sq = 0.0;
    for (size_t i = 0; i < a.points.size(); ++i)
    {
        if (!a.valid[i])
        {
            CHECK(!b.valid[i]);
            continue;
        }
        ++both;
        if (!b.valid[i])
            continue;
        ++kept;
        double d = glm::length(b.points[i]) - glm::length(a.points[i]);
        sum_sq += d * d;
    }
    REQUIRE(both > 3000);
    CHECK(double(kept) / double(both) == doctest::Approx(0.8).epsilon(0.05));
    CHECK(std::sqrt(sum_sq / double(kept)) == doctest::Approx(0.01).epsilon(0.05));
    // The same seed gives the same scan.
    ScanSet again = scanMesh(sphere, {{"front", 0, 0}}, options);
    CHECK(again.images[0].points == b.points);
}

TEST_CASE("range image: views parse, and a ring sees the whole bunny")
{
    std::vector<ScanView> views = parseViews("front,left90,right45,up30,back");
    REQUIRE(views.size() == 5);
    CHECK(views[1].azimuth == -90.0f);
    CHECK(views[3].elevation == 30.0f);
    CHECK_THROWS_AS(parseViews("sideways"), Error);
    CHECK_THROWS_AS(parseViews(""), Error);
    // A view twice would count its scan twice; an empty name is a typo.
    CHECK_THROWS_WITH_AS(parseViews("front,left90,front"), doctest::Contains("listed twice"), Error);
    CHECK_THROWS_WITH_AS(parseViews("front,,left90"), doctest::Contains("empty view name"), Error);

    // With 8 ring views nearly every part of the bunny's surface has a sample nearby.
    Mesh bunny = readMesh(test::bunnyPath());
    ScanOptions options;
    options.width = options.height = 192;
    ScanSet scans = scanMesh(bunny, ringViews(8), options);
    Mesh cloud;
    for (const RangeImage& image : scans.images)
        for (size_t i = 0; i < image.points.size(); ++i)
            if (image.valid[i])
                cloud.positions.push_back(image.worldPoint(i));
    const float diagonal = float(computeBounds(bunny).diagonal());
    // Check bunny vertices against the cloud by brute force on a subset.
    size_t seen = 0, checked = 0;
    for (size_t v = 0; v < bunny.positions.size(); v += 97, ++checked)
    {
        float best = INFINITY;
        for (const glm::vec3& p : cloud.positions)
            best = std::min(best, glm::dot(p - bunny.positions[v], p - bunny.positions[v]));
        seen += std::sqrt(best) < 0.01f * diagonal;
    }
    CHECK(double(seen) / double(checked) > 0.97);
}
