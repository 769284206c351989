// Wavefront OBJ: `v` positions and `f` polygons (fan-triangulated), with 1-based or negative
// (relative) indices in any of the v, v/t, v//n, v/t/n forms. Other statements are ignored;
// normals, texture coordinates, lines and points are counted in the import report.
#include "mesh_io.h"

#include "../error.h"
#include "text.h"

#include <cmath>
#include <string>

namespace wavelod
{

namespace
{

// Parses the position part of a face corner ("12", "-3/4", "7//2") into a 0-based index.
bool parseCorner(std::string_view token, size_t vertex_count, int64_t& index)
{
    size_t slash = token.find('/');
    if (slash != std::string_view::npos)
        token = token.substr(0, slash);
    int64_t value;
    if (!parseNumber(token, value) || value == 0)
        return false;
    index = value > 0 ? value - 1 : int64_t(vertex_count) + value;
    return true;
}

} // namespace

Mesh parseObj(std::string_view data, const std::string& path, ImportReport& report)
{
    if (data.size() >= 2 && ((uint8_t(data[0]) == 0xfe && uint8_t(data[1]) == 0xff) ||
                             (uint8_t(data[0]) == 0xff && uint8_t(data[1]) == 0xfe)))
        fail(path, "the file is UTF-16 text; OBJ files are read as ASCII or UTF-8");
    Mesh mesh;
    TextCursor cursor(data);
    size_t normals = 0, texcoords = 0, lines = 0, points = 0, small_faces = 0;
    std::vector<int64_t> corners;

    auto where = [&](size_t line)
    {
        return path + ":" + std::to_string(line);
    };

    while (!cursor.atEnd())
    {
        size_t line_number = cursor.line();
        std::string_view line = cursor.nextLine();
        std::string_view keyword = takeToken(line);
        if (keyword.empty() || keyword.front() == '#')
            continue;

        if (keyword == "v")
        {
            float xyz[3];
            for (float& c : xyz)
                if (!parseNumber(takeToken(line), c))
                    fail(where(line_number), "vertex needs three numeric coordinates");
            if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
                fail(where(line_number), "vertex coordinate is not a finite number");
            mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
        }
        else if (keyword == "f")
        {
            corners.clear();
            for (std::string_view token = takeToken(line); !token.empty(); token = takeToken(line))
            {
                int64_t index;
                if (!parseCorner(token, mesh.positions.size(), index))
                    fail(where(line_number), "bad face index '" + std::string(token) + "'");
                if (index < 0)
                    fail(where(line_number),
                         "relative face index '" + std::string(token) + "' points before the first vertex");
                corners.push_back(index);
            }
            if (corners.size() < 3)
            {
                ++small_faces;
                continue;
            }
            for (size_t i = 1; i + 1 < corners.size(); ++i)
            {
                mesh.indices.push_back(uint32_t(std::min<int64_t>(corners[0], UINT32_MAX)));
                mesh.indices.push_back(uint32_t(std::min<int64_t>(corners[i], UINT32_MAX)));
                mesh.indices.push_back(uint32_t(std::min<int64_t>(corners[i + 1], UINT32_MAX)));
            }
        }
        else if (keyword == "vn")
            ++normals;
        else if (keyword == "vt")
            ++texcoords;
        else if (keyword == "l")
            ++lines;
        else if (keyword == "p")
            ++points;
    }

    // Positive indices may name vertices defined further down, so the range check comes last.
    for (size_t i = 0; i < mesh.indices.size(); ++i)
        if (mesh.indices[i] >= mesh.positions.size())
            fail(path, "face " + std::to_string(i / 3) + " refers to vertex " +
                           std::to_string(mesh.indices[i] + 1ull) + " but the file has " +
                           std::to_string(mesh.positions.size()));

    if (normals)
        report.dropped_attributes.push_back("normals");
    if (texcoords)
        report.dropped_attributes.push_back("texture coordinates");
    if (lines)
        report.warnings.push_back(path + ": skipped " + std::to_string(lines) + " line element(s)");
    if (points)
        report.warnings.push_back(path + ": skipped " + std::to_string(points) + " point element(s)");
    if (small_faces)
        report.warnings.push_back(path + ": skipped " + std::to_string(small_faces) +
                                  " face(s) with fewer than three vertices");
    return mesh;
}

std::string encodeObj(const Mesh& mesh)
{
    std::string out;
    out.reserve(mesh.positions.size() * 36 + mesh.indices.size() * 8 + 64);
    out += "# written by wavelod\n";
    char buffer[128];
    for (const glm::vec3& p : mesh.positions)
    {
        // %.9g round-trips every float exactly.
        int n = std::snprintf(buffer, sizeof(buffer), "v %.9g %.9g %.9g\n", p.x, p.y, p.z);
        out.append(buffer, size_t(n));
    }
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
    {
        int n = std::snprintf(buffer, sizeof(buffer), "f %u %u %u\n", mesh.indices[i] + 1,
                              mesh.indices[i + 1] + 1, mesh.indices[i + 2] + 1);
        out.append(buffer, size_t(n));
    }
    return out;
}

} // namespace wavelod
