#include "../error.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "args.h"
#include "commands.h"

#include <cstdio>

namespace wavelod::cli
{

int runConvert(const std::vector<std::string>& argv)
{
    Args args(argv, {"json"}, {});
    args.expectPositional(2, "an input and an output file");
    const std::string& in = args.positional()[0];
    const std::string& out = args.positional()[1];
    if (formatFromExtension(out) == MeshFormat::Unknown)
        throw UsageError("cannot tell the output format of '" + out +
                         "' (use .gltf, .glb, .obj, .ply or .off)");

    ImportReport import;
    Mesh mesh = readMesh(in, &import);
    if (mesh.triangleCount() == 0)
        throw Error(in + ": no triangles to convert");
    writeMesh(out, mesh);

    if (args.flag("json"))
    {
        JsonWriter j;
        j.beginObject()
            .field("input", in)
            .field("output", out)
            .field("format", formatName(formatFromExtension(out)));
        j.field("vertices", mesh.vertexCount()).field("triangles", mesh.triangleCount());
        j.key("warnings").beginArray();
        for (const std::string& w : import.warnings)
            j.value(w);
        j.endArray().endObject();
        std::printf("%s\n", j.str().c_str());
    }
    else
    {
        printWarnings(import.warnings);
        std::printf("%s: wrote %zu vertices, %zu triangles (%s)\n", out.c_str(), mesh.vertexCount(),
                    mesh.triangleCount(), formatName(formatFromExtension(out)));
    }
    return 0;
}

} // namespace wavelod::cli
