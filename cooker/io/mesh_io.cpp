#include "mesh_io.h"

#include "../error.h"
#include "file.h"

#include <cmath>
#include <cstring>
#include <new>

namespace wavelod
{

const char* formatName(MeshFormat format)
{
    switch (format)
    {
    case MeshFormat::Gltf:
        return "glTF";
    case MeshFormat::Glb:
        return "GLB";
    case MeshFormat::Obj:
        return "OBJ";
    case MeshFormat::Ply:
        return "PLY";
    case MeshFormat::Off:
        return "OFF";
    case MeshFormat::Unknown:
        break;
    }
    return "unknown";
}

MeshFormat formatFromExtension(const std::string& path)
{
    std::string ext = fileExtension(path);
    if (ext == ".gltf")
        return MeshFormat::Gltf;
    if (ext == ".glb" || ext == ".vrm")
        return MeshFormat::Glb;
    if (ext == ".obj")
        return MeshFormat::Obj;
    if (ext == ".ply")
        return MeshFormat::Ply;
    if (ext == ".off")
        return MeshFormat::Off;
    return MeshFormat::Unknown;
}

MeshFormat formatFromContents(std::string_view head)
{
    if (head.size() >= 4 && std::memcmp(head.data(), "glTF", 4) == 0)
        return MeshFormat::Glb;
    if (head.size() >= 4 && std::memcmp(head.data(), "ply", 3) == 0 && (head[3] == '\n' || head[3] == '\r'))
        return MeshFormat::Ply;
    size_t i = 0;
    while (i < head.size() && (head[i] == ' ' || head[i] == '\t' || head[i] == '\r' || head[i] == '\n'))
        ++i;
    std::string_view rest = head.substr(i);
    // OFF and its variants (COFF, NOFF, STOFF, ...) start with a word ending in "OFF".
    size_t word = rest.find_first_of(" \t\r\n");
    std::string_view first = rest.substr(0, word == std::string_view::npos ? rest.size() : word);
    if (first.size() >= 3 && first.size() <= 6 && first.substr(first.size() - 3) == "OFF")
        return MeshFormat::Off;
    if (!rest.empty() && rest.front() == '{')
        return MeshFormat::Gltf;
    return MeshFormat::Unknown;
}

Mesh readMesh(const std::string& path, ImportReport* report_out)
{
    MeshFormat format = formatFromExtension(path);
    std::string data = readFile(path);
    if (format == MeshFormat::Unknown)
        format = formatFromContents(std::string_view(data).substr(0, 64));
    if (format == MeshFormat::Glb &&
        formatFromContents(std::string_view(data).substr(0, 64)) == MeshFormat::Gltf)
        format = MeshFormat::Gltf; // a JSON glTF saved as .glb
    if (format == MeshFormat::Gltf &&
        formatFromContents(std::string_view(data).substr(0, 4)) == MeshFormat::Glb)
        format = MeshFormat::Glb; // a binary glTF saved as .gltf

    ImportReport report;
    report.format = format;
    Mesh mesh;
    try
    {
        switch (format)
        {
        case MeshFormat::Obj:
            mesh = parseObj(data, path, report);
            break;
        case MeshFormat::Off:
            mesh = parseOff(data, path, report);
            break;
        case MeshFormat::Ply:
            mesh = parsePlyMesh(data, path, report);
            break;
        case MeshFormat::Gltf:
        case MeshFormat::Glb:
            mesh = parseGltf(data, path, report);
            break;
        case MeshFormat::Unknown:
            fail(path, "unsupported file format (expected .gltf, .glb, .obj, .ply or .off)");
        }
    }
    catch (const std::bad_alloc&)
    {
        std::string().swap(data); // the file's bytes, back for the message
        fail(path, "out of memory while reading the mesh");
    }

    for (const glm::vec3& p : mesh.positions)
        if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
            fail(path, "vertex position is not a finite number");

    if (mesh.triangleCount() == 0)
        report.warnings.push_back(path + ": the file holds no triangles");
    report.source_vertices = mesh.positions.size();
    report.source_triangles = mesh.triangleCount();
    report.welded_vertices = weldByPosition(mesh);
    if (report_out)
        *report_out = std::move(report);
    return mesh;
}

void writeMesh(const std::string& path, const Mesh& mesh)
{
    std::string bytes;
    switch (formatFromExtension(path))
    {
    case MeshFormat::Obj:
        bytes = encodeObj(mesh);
        break;
    case MeshFormat::Off:
        bytes = encodeOff(mesh);
        break;
    case MeshFormat::Ply:
        bytes = encodePly(mesh);
        break;
    case MeshFormat::Gltf:
        bytes = encodeGltf(mesh, false);
        break;
    case MeshFormat::Glb:
        bytes = encodeGltf(mesh, true);
        break;
    case MeshFormat::Unknown:
        fail(path, "cannot tell the output format from the extension (use .gltf, .glb, .obj, .ply or .off)");
    }
    writeFileAtomic(path, bytes);
}

} // namespace wavelod
