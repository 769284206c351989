// Small meshes the tests build themselves, each with a known topology and geometry, and the
// paths of the real meshes the setup script installs.
#pragma once

#include "mesh.h"

#include <string>

namespace wavelod::test
{

// Square grid of (n+1)^2 vertices over [0,size]^2 at height z, normals +z. Open, one boundary loop.
Mesh gridPlane(int n, float size = 1.0f, float z = 0.0f);

// Icosahedron subdivided `levels` times 1->4 with vertices pushed onto the sphere. Closed, genus 0.
Mesh icosphere(int levels, float radius = 1.0f);

// Torus of major radius R and minor radius r, u x v quads split in two. Closed, genus 1.
Mesh torus(int u, int v, float R = 1.0f, float r = 0.3f);

// Cylinder side without caps, `around` x `along` quads. Open, two boundary loops, genus 0.
Mesh openCylinder(int around, int along, float radius = 1.0f, float height = 2.0f);

// Unit cube, 8 vertices, 12 triangles. Closed, genus 0.
Mesh cube(float size = 1.0f);

// Two triangles that share only a vertex (a bow tie): one non-manifold vertex.
Mesh bowTie();

// Three triangles on one edge: one non-manifold edge.
Mesh fin();

// Appends b to a (its own component).
Mesh merged(const Mesh& a, const Mesh& b);

// Real data from Debian packages (see scripts/setup); the tests fail if they are missing.
std::string bunnyPath();   // glmark2-data: the Stanford bunny, OBJ
std::string fandiskPath(); // libcgal-demo data.tar.gz, extracted at configure time: fandisk.off
std::string camelPath();   // the same archive's camel.off
std::string cowPath();     // cow.off
std::string dragonPath();  // and ChineseDragon-10kv.off
std::string testDataPath(const std::string& name); // tests/data: small meshes that found defects
std::string assimpModelsDir();                     // assimp-testmodels

// A directory of this test process's own under the system's temporary directory (`name` and the
// process id), created on the first call and removed with everything in it when the process exits.
std::string scratchDirectory(const std::string& name);

} // namespace wavelod::test
