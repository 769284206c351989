// The indexed triangle mesh every cooker stage reads and writes: positions and a flat index list,
// three indices per triangle, counter-clockwise front faces. Attributes other than positions are
// not carried (the LOD pipeline works on geometry only).
#pragma once

#include <glm/vec3.hpp>

#include <cstddef>
#include <cstdint>
#include <vector>

namespace wavelod
{

struct Mesh
{
    std::vector<glm::vec3> positions;
    std::vector<uint32_t> indices; // 3 per triangle

    size_t vertexCount() const { return positions.size(); }
    size_t triangleCount() const { return indices.size() / 3; }
};

struct Bounds
{
    glm::vec3 min{0.0f};
    glm::vec3 max{0.0f};
    bool empty = true;

    void extend(const glm::vec3& p);
    glm::vec3 size() const { return empty ? glm::vec3(0.0f) : max - min; }
    double diagonal() const;
};

// Bounds of the vertices that triangles refer to (unreferenced vertices do not count).
Bounds computeBounds(const Mesh& mesh);

// Merges vertices with bit-identical positions (after turning -0 into +0), drops vertices no
// triangle refers to and rewrites the indices. Returns the number of vertices removed. A mesh
// without triangles (a point cloud) is left as it is.
size_t weldByPosition(Mesh& mesh);

// Sum of triangle areas.
double surfaceArea(const Mesh& mesh);

} // namespace wavelod
