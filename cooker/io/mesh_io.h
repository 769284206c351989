// Mesh import and export. Formats: glTF 2.0 (.gltf, .glb), Wavefront OBJ, PLY (ASCII and binary
// of either byte order), OFF. Imported meshes are welded by position; other vertex attributes
// are dropped and the import report says which.
#pragma once

#include "../mesh.h"

#include <string>
#include <string_view>
#include <vector>

namespace wavelod
{

enum class MeshFormat
{
    Unknown,
    Gltf, // JSON glTF 2.0, buffers external or as data URIs
    Glb,  // binary glTF 2.0
    Obj,
    Ply,
    Off,
};

const char* formatName(MeshFormat format);

// Format from the file extension; Unknown when the extension is not one of ours.
MeshFormat formatFromExtension(const std::string& path);

// Format from the first bytes of a file; Unknown when they are not recognised.
MeshFormat formatFromContents(std::string_view head);

struct ImportReport
{
    MeshFormat format = MeshFormat::Unknown;
    size_t source_vertices = 0;                  // vertices as stored in the file (before welding)
    size_t source_triangles = 0;                 // triangles after polygon/strip/fan triangulation
    size_t welded_vertices = 0;                  // vertices removed by welding (incl. unreferenced ones)
    size_t primitives = 0;                       // glTF primitives read
    std::vector<std::string> dropped_attributes; // e.g. "normals", "texture coordinates"
    std::vector<std::string> warnings;           // one line each, already prefixed with the file
};

// Reads a mesh file. The format comes from the extension, or from the contents when the
// extension is unknown. Throws Error ("<path>: <problem>") for unreadable or malformed files;
// never crashes or allocates by an unchecked count on hostile input.
Mesh readMesh(const std::string& path, ImportReport* report = nullptr);

// Writes a mesh; the format comes from the extension (.gltf, .glb, .obj, .ply, .off). The file
// appears complete or not at all. Throws Error.
void writeMesh(const std::string& path, const Mesh& mesh);

// Per-format entry points (the data is the file's whole contents; `path` names it in errors and
// is where relative glTF buffer URIs are resolved from).
Mesh parseObj(std::string_view data, const std::string& path, ImportReport& report);
Mesh parseOff(std::string_view data, const std::string& path, ImportReport& report);
Mesh parsePlyMesh(std::string_view data, const std::string& path, ImportReport& report);
Mesh parseGltf(std::string_view data, const std::string& path, ImportReport& report);

std::string encodeObj(const Mesh& mesh);
std::string encodeOff(const Mesh& mesh);
std::string encodePly(const Mesh& mesh); // binary little endian
std::string encodeGltf(const Mesh& mesh, bool binary);

} // namespace wavelod
