#include "../io/file.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../mesh_report.h"
#include "../range_image.h"
#include "args.h"
#include "commands.h"

#include <cstdio>

namespace wavelod::cli
{

namespace
{

void writeJson(const std::string& path, const ImportReport& import, const MeshReport& r)
{
    JsonWriter j;
    j.beginObject();
    j.field("file", path).field("format", formatName(import.format));
    j.field("vertices", r.vertices).field("triangles", r.triangles);
    j.field("source_vertices", import.source_vertices).field("welded_vertices", import.welded_vertices);
    j.key("bounds").beginObject();
    j.key("min").triple(r.bounds.min);
    j.key("max").triple(r.bounds.max);
    j.field("diagonal", r.bounds.diagonal()).endObject();
    j.field("area", r.area);
    j.field("components", r.components).field("boundary_loops", r.boundary_loops);
    j.field("edges", r.edges).field("boundary_edges", r.boundary_edges);
    j.field("non_manifold_edges", r.non_manifold_edges)
        .field("non_manifold_vertices", r.non_manifold_vertices);
    j.field("misoriented_edges", r.misoriented_edges);
    j.field("degenerate_triangles", r.degenerate_triangles)
        .field("unreferenced_vertices", r.unreferenced_vertices);
    j.field("euler_characteristic", r.euler_characteristic);
    if (r.genus)
        j.field("genus", *r.genus);
    else
        j.key("genus").null();
    j.field("manifold", r.isManifold()).field("closed", r.isClosed());
    j.key("dropped_attributes").beginArray();
    for (const std::string& a : import.dropped_attributes)
        j.value(a);
    j.endArray();
    j.key("warnings").beginArray();
    for (const std::string& w : import.warnings)
        j.value(w);
    j.endArray();
    j.endObject();
    std::printf("%s\n", j.str().c_str());
}

void writeText(const std::string& path, const ImportReport& import, const MeshReport& r)
{
    std::printf("%s: %s mesh\n", path.c_str(), formatName(import.format));
    std::printf("  vertices        %zu (%zu in the file, %zu merged or unused after welding by position)\n",
                r.vertices, import.source_vertices, import.welded_vertices);
    std::printf("  triangles       %zu (%zu degenerate)\n", r.triangles, r.degenerate_triangles);
    std::printf("  bounds          (%g, %g, %g) .. (%g, %g, %g), diagonal %g\n", r.bounds.min.x,
                r.bounds.min.y, r.bounds.min.z, r.bounds.max.x, r.bounds.max.y, r.bounds.max.z,
                r.bounds.diagonal());
    std::printf("  area            %g\n", r.area);
    std::printf("  components      %zu\n", r.components);
    std::printf("  boundary        %zu loop(s), %zu edge(s)%s\n", r.boundary_loops, r.boundary_edges,
                r.isClosed() ? " (closed)" : "");
    std::printf("  manifold        %s (%zu non-manifold edges, %zu non-manifold vertices)\n",
                r.isManifold() ? "yes" : "no", r.non_manifold_edges, r.non_manifold_vertices);
    std::printf("  orientation     %s (%zu misoriented edges)\n",
                r.isConsistentlyOriented() ? "consistent" : "inconsistent", r.misoriented_edges);
    if (r.genus)
        std::printf("  euler / genus   %lld / %lld\n", (long long)r.euler_characteristic,
                    (long long)*r.genus);
    else
        std::printf("  euler / genus   %lld / undefined (not a manifold)\n",
                    (long long)r.euler_characteristic);
    if (!import.dropped_attributes.empty())
    {
        std::string list;
        for (const std::string& a : import.dropped_attributes)
            list += (list.empty() ? "" : ", ") + a;
        std::printf("  dropped         %s (wavelod keeps positions only)\n", list.c_str());
    }
}

} // namespace

// A .conf lists range images: their sizes, valid samples and poses.
int scanSetInfo(const std::string& path, bool json)
{
    const ScanSet scans = readScanConf(path);
    JsonWriter j;
    j.beginObject().field("file", path).field("format", "range images").key("scans").beginArray();
    if (!json)
        std::printf("%s: %zu range images\n", path.c_str(), scans.images.size());
    for (size_t i = 0; i < scans.images.size(); ++i)
    {
        const RangeImage& image = scans.images[i];
        const glm::vec3 t = image.pose.translation;
        j.beginObject().field("file", scans.files[i]).field("cols", image.cols).field("rows", image.rows);
        j.field("valid", image.validCount()).field("confidence", !image.confidence.empty());
        j.key("scanner").triple(t).endObject();
        if (!json)
            std::printf("  %-24s %5u x %-5u %8zu valid samples%s, scanner at (%g, %g, %g)\n",
                        scans.files[i].c_str(), image.cols, image.rows, image.validCount(),
                        image.confidence.empty() ? "" : " with confidence", t.x, t.y, t.z);
    }
    j.endArray().endObject();
    if (json)
        std::printf("%s\n", j.str().c_str());
    return 0;
}

int runInfo(const std::vector<std::string>& argv)
{
    Args args(argv, {"json"}, {});
    args.expectPositional(1, "one mesh, .conf or .wlod file");
    const std::string& path = args.positional()[0];
    if (fileExtension(path) == ".conf")
        return scanSetInfo(path, args.flag("json"));
    if (fileExtension(path) == ".wlod")
        return assetInfo(path, args.flag("json"));

    ImportReport import;
    Mesh mesh = readMesh(path, &import);
    MeshReport report = analyzeMesh(mesh);
    if (args.flag("json"))
        writeJson(path, import, report);
    else
    {
        printWarnings(import.warnings);
        writeText(path, import, report);
    }
    return 0;
}

} // namespace wavelod::cli
