// Mesh distance against cases whose answers are known.
#include "fixtures.h"

#include "distance.h"
#include "error.h"
#include "io/mesh_io.h"

#include <doctest/doctest.h>

#include <cmath>
#include <random>

using namespace wavelod;

TEST_CASE("distance: two parallel planes are their offset apart everywhere")
{
    Mesh a = test::gridPlane(10, 1.0f, 0.0f);
    Mesh b = test::gridPlane(7, 1.0f, 0.25f); // another tessellation of the same square
    DistanceOptions options;
    options.samples = 20000;
    DistanceReport r = compareMeshes(a, b, options);
    CHECK(r.hausdorff == doctest::Approx(0.25).epsilon(1e-5));
    CHECK(r.mean == doctest::Approx(0.25).epsilon(1e-5));
    CHECK(r.rms == doctest::Approx(0.25).epsilon(1e-5));
    CHECK(r.forward.samples == 20000);
    CHECK(r.diagonal == doctest::Approx(std::sqrt(2.0)));
    CHECK(r.psnr() == doctest::Approx(20.0 * std::log10(std::sqrt(2.0) / 0.25)).epsilon(1e-4));
}

TEST_CASE("distance: a sphere and its offset")
{
    // Radius 1 against radius 1.1: 0.1 apart, up to the chord error of the tessellation, which at
    // 5 levels (edge ~ 0.038) is under 2e-4 of the radius.
    Mesh inner = test::icosphere(5, 1.0f);
    Mesh outer = test::icosphere(4, 1.1f);
    DistanceOptions options;
    options.samples = 100000;
    DistanceReport r = compareMeshes(inner, outer, options);
    CHECK(r.mean == doctest::Approx(0.1).epsilon(0.01));
    CHECK(r.rms == doctest::Approx(0.1).epsilon(0.01));
    CHECK(r.hausdorff < 0.1 + 0.003);
    CHECK(r.hausdorff > 0.1 - 0.003);
}

TEST_CASE("distance: a mesh against itself is zero")
{
    Mesh bunny = readMesh(test::bunnyPath());
    DistanceOptions options;
    options.samples = 200000;
    DistanceReport r = compareMeshes(bunny, bunny, options);
    // Zero up to float rounding of the sample points (about 1e-7 of the diagonal).
    CHECK(r.relative(r.hausdorff) < 1e-6);
    CHECK(r.relative(r.rms) < 1e-7);
}

TEST_CASE("distance: a mesh of needles against itself is zero, at any scale")
{
    // Thin triangles (height 1e-6 to 1/16 of their length) defeat the float closest-point
    // routine's region tests: such a mesh measured 8e-5 of its diagonal away from itself.
    Mesh needles;
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> place(-1.0f, 1.0f), thinness(-6.0f, -1.2f);
    for (uint32_t i = 0; i < 200; ++i)
    {
        const float x = place(rng), z = place(rng);
        const float w = std::pow(10.0f, thinness(rng));
        needles.positions.push_back({x, 0.0f, z});
        needles.positions.push_back({x + 1.0f, 0.3f, z + w});
        needles.positions.push_back({x + 1.0f, 0.3f, z - w});
        needles.indices.insert(needles.indices.end(), {3 * i, 3 * i + 1, 3 * i + 2});
    }
    for (float scale : {1.0f, 1e-20f, 1e20f})
    {
        CAPTURE(scale);
        Mesh m = needles;
        for (glm::vec3& p : m.positions)
            p *= scale;
        DistanceOptions options;
        options.samples = 100000;
        DistanceReport r = compareMeshes(m, m, options);
        CHECK(r.relative(r.hausdorff) < 1e-6);
        CHECK(r.relative(r.rms) < 1e-7);
    }
}

TEST_CASE("distance: one-sided distances see a missing part, and the result ignores thread count")
{
    // A plane against half of it: from the half nothing is far; from the whole, the missing half is.
    Mesh whole = test::gridPlane(8);
    Mesh half;
    half.positions = whole.positions;
    half.indices.assign(whole.indices.begin(), whole.indices.begin() + long(whole.indices.size() / 2));
    DistanceOptions options;
    options.samples = 50000;
    options.threads = 1;
    DistanceReport one = compareMeshes(whole, half, options);
    options.threads = 3;
    DistanceReport three = compareMeshes(whole, half, options);
    CHECK(one.backward.max < 1e-6);
    CHECK(one.forward.max == doctest::Approx(0.5).epsilon(0.01));
    CHECK(one.forward.mean == doctest::Approx(0.125).epsilon(0.02)); // half the samples, at 0.25 on average
    CHECK(one.rms == three.rms);
    CHECK(one.mean == three.mean);
    CHECK(one.hausdorff == three.hausdorff);

    options.seed = 2;
    DistanceReport other_seed = compareMeshes(whole, half, options);
    CHECK(other_seed.forward.mean != one.forward.mean);
    CHECK(other_seed.forward.mean == doctest::Approx(one.forward.mean).epsilon(0.01));
}

TEST_CASE("distance: refuses empty meshes")
{
    CHECK_THROWS_AS(compareMeshes(Mesh{}, test::cube()), Error);
    CHECK_THROWS_AS(compareMeshes(test::cube(), Mesh{}), Error);
}
