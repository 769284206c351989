#include "mesh.h"

#include <meshoptimizer.h>

#include <glm/geometric.hpp>

#include <cmath>

namespace wavelod
{

void Bounds::extend(const glm::vec3& p)
{
    if (empty)
    {
        min = max = p;
        empty = false;
        return;
    }
    min = glm::min(min, p);
    max = glm::max(max, p);
}

double Bounds::diagonal() const
{
    if (empty)
        return 0.0;
    glm::dvec3 d = glm::dvec3(max) - glm::dvec3(min);
    return std::sqrt(glm::dot(d, d));
}

Bounds computeBounds(const Mesh& mesh)
{
    Bounds bounds;
    for (uint32_t index : mesh.indices)
        bounds.extend(mesh.positions[index]);
    return bounds;
}

size_t weldByPosition(Mesh& mesh)
{
    const size_t vertex_count = mesh.positions.size();
    if (vertex_count == 0 || mesh.indices.empty())
        return 0; // a point cloud: nothing refers to the vertices, and nothing is merged

    // -0 and +0 compare equal but differ in bits; the remap hashes bits.
    for (glm::vec3& p : mesh.positions)
        p += glm::vec3(0.0f);

    std::vector<unsigned int> remap(vertex_count);
    const size_t unique = meshopt_generateVertexRemap(remap.data(), mesh.indices.data(), mesh.indices.size(),
                                                      mesh.positions.data(), vertex_count, sizeof(glm::vec3));

    std::vector<glm::vec3> positions(unique);
    meshopt_remapVertexBuffer(positions.data(), mesh.positions.data(), vertex_count, sizeof(glm::vec3),
                              remap.data());
    meshopt_remapIndexBuffer(mesh.indices.data(), mesh.indices.data(), mesh.indices.size(), remap.data());
    mesh.positions.swap(positions);
    return vertex_count - unique;
}

double surfaceArea(const Mesh& mesh)
{
    double area = 0.0;
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
    {
        glm::dvec3 a = mesh.positions[mesh.indices[i + 0]];
        glm::dvec3 b = mesh.positions[mesh.indices[i + 1]];
        glm::dvec3 c = mesh.positions[mesh.indices[i + 2]];
        area += 0.5 * glm::length(glm::cross(b - a, c - a));
    }
    return area;
}

} // namespace wavelod
