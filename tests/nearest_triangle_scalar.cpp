// The lane-by-lane build of nearest_triangle.h, which compilers without vector extensions use:
// nearest_triangle_test.cpp checks it against the vector build bit for bit.
#define WAVELOD_SCALAR_LANES
#include "nearest_triangle.h"

namespace wavelod
{

float scalarNearestTriangle(const std::array<glm::vec3, 3>* triangles, size_t count, const glm::vec3& p,
                            uint32_t& index)
{
    NearestTriangle set;
    set.assign(triangles, count);
    return set.nearest(p, index);
}

} // namespace wavelod
