#include "fixtures.h"

#include <glm/geometric.hpp>
#include <glm/gtc/constants.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <utility>
#include <vector>

namespace wavelod::test
{

Mesh gridPlane(int n, float size, float z)
{
    Mesh m;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            m.positions.emplace_back(size * float(i) / float(n), size * float(j) / float(n), z);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            uint32_t a = uint32_t(j * (n + 1) + i), b = a + 1, c = a + uint32_t(n + 1), d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    return m;
}

Mesh icosphere(int levels, float radius)
{
    const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
    Mesh m;
    m.positions = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
    m.indices = {0, 11, 5,  0, 5,  1, 0, 1, 7, 0, 7,  10, 0, 10, 11, 1, 5, 9, 5, 11,
                 4, 11, 10, 2, 10, 7, 6, 7, 1, 8, 3,  9,  4, 3,  4,  2, 3, 2, 6, 3,
                 6, 8,  3,  8, 9,  4, 9, 5, 2, 4, 11, 6,  2, 10, 8,  6, 7, 9, 8, 1};
    for (int level = 0; level < levels; ++level)
    {
        std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoints;
        auto midpoint = [&](uint32_t a, uint32_t b)
        {
            auto key = std::minmax(a, b);
            auto it = midpoints.find(key);
            if (it != midpoints.end())
                return it->second;
            uint32_t index = uint32_t(m.positions.size());
            m.positions.push_back((m.positions[a] + m.positions[b]) * 0.5f);
            midpoints[key] = index;
            return index;
        };
        std::vector<uint32_t> indices;
        for (size_t i = 0; i < m.indices.size(); i += 3)
        {
            uint32_t a = m.indices[i], b = m.indices[i + 1], c = m.indices[i + 2];
            uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
            indices.insert(indices.end(), {a, ab, ca, b, bc, ab, c, ca, bc, ab, bc, ca});
        }
        m.indices.swap(indices);
    }
    for (glm::vec3& p : m.positions)
        p = glm::normalize(p) * radius;
    return m;
}

Mesh torus(int u, int v, float R, float r)
{
    Mesh m;
    const float two_pi = glm::two_pi<float>();
    for (int i = 0; i < u; ++i)
        for (int j = 0; j < v; ++j)
        {
            float a = two_pi * float(i) / float(u), b = two_pi * float(j) / float(v);
            m.positions.emplace_back((R + r * std::cos(b)) * std::cos(a), (R + r * std::cos(b)) * std::sin(a),
                                     r * std::sin(b));
        }
    for (int i = 0; i < u; ++i)
        for (int j = 0; j < v; ++j)
        {
            uint32_t a = uint32_t(i * v + j), b = uint32_t(((i + 1) % u) * v + j);
            uint32_t c = uint32_t(((i + 1) % u) * v + (j + 1) % v), d = uint32_t(i * v + (j + 1) % v);
            m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
        }
    return m;
}

Mesh openCylinder(int around, int along, float radius, float height)
{
    Mesh m;
    const float two_pi = glm::two_pi<float>();
    for (int k = 0; k <= along; ++k)
        for (int i = 0; i < around; ++i)
        {
            float a = two_pi * float(i) / float(around);
            m.positions.emplace_back(radius * std::cos(a), radius * std::sin(a),
                                     height * float(k) / float(along));
        }
    for (int k = 0; k < along; ++k)
        for (int i = 0; i < around; ++i)
        {
            uint32_t a = uint32_t(k * around + i), b = uint32_t(k * around + (i + 1) % around);
            uint32_t c = b + uint32_t(around), d = a + uint32_t(around);
            m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
        }
    return m;
}

Mesh cube(float s)
{
    Mesh m;
    m.positions = {{0, 0, 0}, {s, 0, 0}, {s, s, 0}, {0, s, 0}, {0, 0, s}, {s, 0, s}, {s, s, s}, {0, s, s}};
    m.indices = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                 1, 2, 6, 1, 6, 5, 2, 3, 7, 2, 7, 6, 3, 0, 4, 3, 4, 7};
    return m;
}

Mesh bowTie()
{
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 1, 0}, {1, -1, 0}, {-1, 1, 0}, {-1, -1, 0}};
    m.indices = {0, 2, 1, 0, 3, 4};
    return m;
}

Mesh fin()
{
    Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0.5f, 1, 0}, {0.5f, -1, 0}, {0.5f, 0, 1}};
    m.indices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    return m;
}

Mesh merged(const Mesh& a, const Mesh& b)
{
    Mesh m = a;
    uint32_t base = uint32_t(m.positions.size());
    m.positions.insert(m.positions.end(), b.positions.begin(), b.positions.end());
    for (uint32_t i : b.indices)
        m.indices.push_back(base + i);
    return m;
}

std::string bunnyPath()
{
    return WAVELOD_BUNNY_PATH;
}
std::string fandiskPath()
{
    return WAVELOD_FANDISK_PATH;
}
std::string assimpModelsDir()
{
    return WAVELOD_ASSIMP_MODELS_DIR;
}
std::string camelPath()
{
    return WAVELOD_CAMEL_PATH;
}
std::string cowPath()
{
    return WAVELOD_COW_PATH;
}
std::string dragonPath()
{
    return WAVELOD_DRAGON_PATH;
}

std::string testDataPath(const std::string& name)
{
    return std::string(WAVELOD_TEST_DATA_DIR) + "/" + name;
}

std::string scratchDirectory(const std::string& name)
{
    // Removed by a static's destructor: at the end of main, also after a failed REQUIRE.
    struct Made
    {
        std::vector<std::filesystem::path> dirs;
        ~Made()
        {
            for (const auto& d : dirs)
            {
                std::error_code ignored;
                std::filesystem::remove_all(d, ignored);
            }
        }
    };
    static Made made;
    const std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("wavelod-" + name + "-" + std::to_string(getpid()));
    if (std::find(made.dirs.begin(), made.dirs.end(), dir) == made.dirs.end())
    {
        std::filesystem::create_directories(dir);
        made.dirs.push_back(dir);
    }
    return dir.string();
}

} // namespace wavelod::test
