// Object File Format as used by CGAL's and Princeton's data sets: a header word ending in "OFF"
// (OFF, COFF, NOFF, CNOFF, STOFF, ...), the counts "V F E", V vertex lines (the first three
// numbers are the position; colours, normals or texture coordinates after them are ignored) and
// F polygon lines "n i0 .. in-1 [colour]". Comments start with '#'. Binary OFF and the 4D/nD
// variants are refused.
#include "mesh_io.h"

#include "../error.h"
#include "text.h"

#include <algorithm>
#include <cmath>

namespace wavelod
{

namespace
{

// Next line that holds something other than whitespace and comments, with the comment removed.
std::string_view nextContentLine(TextCursor& cursor)
{
    while (!cursor.atEnd())
    {
        std::string_view line = cursor.nextLine();
        size_t hash = line.find('#');
        if (hash != std::string_view::npos)
            line = line.substr(0, hash);
        line = trimmed(line);
        if (!line.empty())
            return line;
    }
    return {};
}

} // namespace

Mesh parseOff(std::string_view data, const std::string& path, ImportReport& report)
{
    TextCursor cursor(data);
    auto where = [&]()
    {
        return path + ":" + std::to_string(cursor.line() - 1);
    };

    std::string_view line = nextContentLine(cursor);
    std::string_view header = takeToken(line);
    if (header.size() < 3 || header.substr(header.size() - 3) != "OFF")
        fail(path, "not an OFF file (missing the OFF header)");
    std::string_view prefix = header.substr(0, header.size() - 3);
    if (prefix.find_first_of("4n") != std::string_view::npos)
        fail(path, "4D and nD OFF files are not supported");
    if (prefix.find_first_not_of("STCN") != std::string_view::npos)
        fail(path, "unknown OFF variant '" + std::string(header) + "'");
    if (trimmed(line).substr(0, 6) == "BINARY")
        fail(path, "binary OFF is not supported");
    if (prefix.find('N') != std::string_view::npos)
        report.dropped_attributes.push_back("normals");
    if (prefix.find('C') != std::string_view::npos)
        report.dropped_attributes.push_back("colours");
    if (prefix.find("ST") != std::string_view::npos)
        report.dropped_attributes.push_back("texture coordinates");

    // The counts may follow the header on the same line.
    if (trimmed(line).empty())
        line = nextContentLine(cursor);
    uint64_t vertex_count = 0, face_count = 0;
    if (!parseNumber(takeToken(line), vertex_count) || !parseNumber(takeToken(line), face_count))
        fail(where(), "expected the vertex and face counts");

    // Each vertex line holds at least "0 0 0\n" and each face line "3 0 0 0\n": a count the rest of
    // the file cannot hold is refused before anything is allocated for it.
    if (vertex_count > cursor.remaining() / 6 || face_count > cursor.remaining() / 8)
        fail(path, "header announces " + std::to_string(vertex_count) + " vertices and " +
                       std::to_string(face_count) + " faces, more than the file can hold");

    Mesh mesh;
    mesh.positions.reserve(vertex_count);
    for (uint64_t v = 0; v < vertex_count; ++v)
    {
        line = nextContentLine(cursor);
        float xyz[3];
        for (float& c : xyz)
            if (!parseNumber(takeToken(line), c))
                fail(where(), "vertex " + std::to_string(v) + " needs three numeric coordinates");
        if (!std::isfinite(xyz[0]) || !std::isfinite(xyz[1]) || !std::isfinite(xyz[2]))
            fail(where(), "vertex " + std::to_string(v) + " is not a finite point");
        mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
    }

    mesh.indices.reserve(face_count * 3);
    size_t small_faces = 0;
    std::vector<uint32_t> polygon;
    for (uint64_t f = 0; f < face_count; ++f)
    {
        line = nextContentLine(cursor);
        uint64_t n = 0;
        if (!parseNumber(takeToken(line), n))
            fail(where(), "face " + std::to_string(f) + " needs a vertex count");
        if (n > vertex_count && n > 3)
            fail(where(), "face " + std::to_string(f) + " has more corners (" + std::to_string(n) +
                              ") than the mesh has vertices");
        polygon.clear();
        for (uint64_t k = 0; k < n; ++k)
        {
            uint64_t index;
            if (!parseNumber(takeToken(line), index))
                fail(where(), "face " + std::to_string(f) + " has a missing or bad vertex index");
            if (index >= vertex_count)
                fail(where(), "face " + std::to_string(f) + " refers to vertex " + std::to_string(index) +
                                  " of " + std::to_string(vertex_count));
            polygon.push_back(uint32_t(index));
        }
        if (n < 3)
        {
            ++small_faces;
            continue;
        }
        for (size_t i = 1; i + 1 < polygon.size(); ++i)
        {
            mesh.indices.push_back(polygon[0]);
            mesh.indices.push_back(polygon[i]);
            mesh.indices.push_back(polygon[i + 1]);
        }
    }
    if (small_faces)
        report.warnings.push_back(path + ": skipped " + std::to_string(small_faces) +
                                  " face(s) with fewer than three vertices");
    return mesh;
}

std::string encodeOff(const Mesh& mesh)
{
    std::string out =
        "OFF\n" + std::to_string(mesh.positions.size()) + " " + std::to_string(mesh.triangleCount()) + " 0\n";
    out.reserve(out.size() + mesh.positions.size() * 34 + mesh.indices.size() * 8);
    char buffer[128];
    for (const glm::vec3& p : mesh.positions)
    {
        int n = std::snprintf(buffer, sizeof(buffer), "%.9g %.9g %.9g\n", p.x, p.y, p.z);
        out.append(buffer, size_t(n));
    }
    for (size_t i = 0; i + 2 < mesh.indices.size(); i += 3)
    {
        int n = std::snprintf(buffer, sizeof(buffer), "3 %u %u %u\n", mesh.indices[i], mesh.indices[i + 1],
                              mesh.indices[i + 2]);
        out.append(buffer, size_t(n));
    }
    return out;
}

} // namespace wavelod
