// Mesh statistics: topology of shapes whose answers are known, and of the real meshes.
#include "fixtures.h"

#include "io/mesh_io.h"
#include "mesh_report.h"

#include <doctest/doctest.h>

using namespace wavelod;

TEST_CASE("mesh report: a sphere is closed, manifold, genus 0")
{
    MeshReport r = analyzeMesh(test::icosphere(3));
    CHECK(r.triangles == 20 * 64);
    CHECK(r.isClosed());
    CHECK(r.isManifold());
    CHECK(r.isConsistentlyOriented());
    CHECK(r.components == 1);
    CHECK(r.euler_characteristic == 2);
    REQUIRE(r.genus);
    CHECK(*r.genus == 0);
    CHECK(r.area == doctest::Approx(4.0 * 3.14159265).epsilon(0.02));
}

TEST_CASE("mesh report: a torus has genus 1")
{
    MeshReport r = analyzeMesh(test::torus(24, 12));
    CHECK(r.euler_characteristic == 0);
    REQUIRE(r.genus);
    CHECK(*r.genus == 1);
    CHECK(r.isClosed());
}

TEST_CASE("mesh report: boundary loops, components and genus together")
{
    // An open cylinder (two loops), a torus and a plane (one loop): 3 components, 3 loops, genus 1.
    Mesh m = test::merged(test::merged(test::openCylinder(16, 4), test::torus(16, 8)), test::gridPlane(4));
    MeshReport r = analyzeMesh(m);
    CHECK(r.components == 3);
    CHECK(r.boundary_loops == 3);
    CHECK(r.boundary_edges == 16 * 2 + 16);
    REQUIRE(r.genus);
    CHECK(*r.genus == 1);
}

TEST_CASE("mesh report: non-manifold vertices and edges are found")
{
    MeshReport bow = analyzeMesh(test::bowTie());
    CHECK(bow.non_manifold_vertices == 1);
    CHECK(bow.non_manifold_edges == 0);
    CHECK(!bow.genus);

    MeshReport fin = analyzeMesh(test::fin());
    CHECK(fin.non_manifold_edges == 1);
    CHECK(!fin.isManifold());
}

TEST_CASE("mesh report: degenerate triangles, unused vertices and flipped faces")
{
    Mesh m = test::cube();
    m.positions.push_back({9, 9, 9});             // unused
    m.indices.insert(m.indices.end(), {0, 0, 1}); // repeated corner
    std::swap(m.indices[1], m.indices[2]);        // flip one triangle
    MeshReport r = analyzeMesh(m);
    CHECK(r.degenerate_triangles == 1);
    CHECK(r.unreferenced_vertices == 1);
    CHECK(r.misoriented_edges == 3);
    CHECK(r.bounds.max == glm::vec3(1, 1, 1)); // the unused vertex does not count
}

TEST_CASE("mesh report: the bunny and fandisk are closed genus-0 manifolds")
{
    for (const std::string& path : {test::bunnyPath(), test::fandiskPath()})
    {
        CAPTURE(path);
        MeshReport r = analyzeMesh(readMesh(path));
        CHECK(r.isClosed());
        CHECK(r.isManifold());
        CHECK(r.isConsistentlyOriented());
        CHECK(r.components == 1);
        REQUIRE(r.genus);
        CHECK(*r.genus == 0);
        CHECK(r.degenerate_triangles == 0);
    }
}
