#include "../error.h"
#include "../io/file.h"
#include "../io/mesh_io.h"
#include "../json.h"
#include "../range_image.h"
#include "args.h"
#include "commands.h"

#include <cstdio>
#include <filesystem>

namespace wavelod::cli
{

int runScan(const std::vector<std::string>& argv)
{
    Args args(argv, {"json"},
              {"o", "output", "views", "ring", "resolution", "noise", "dropout", "seed", "distance"});
    args.expectPositional(1, "one mesh to scan");
    const std::string& in = args.positional()[0];
    const std::string dir = args.option("o", args.option("output"));
    if (dir.empty())
        throw UsageError("missing -o DIR");

    ScanOptions options;
    std::string resolution = args.option("resolution", "512x512");
    unsigned w = 0, h = 0;
    char x = 0, extra = 0;
    if (std::sscanf(resolution.c_str(), "%u%c%u%c", &w, &x, &h, &extra) != 3 || x != 'x' || w == 0 ||
        h == 0 || w > 8192 || h > 8192)
        throw UsageError("--resolution must be WxH with sides from 1 to 8192, not '" + resolution + "'");
    options.width = w;
    options.height = h;
    options.noise = float(args.doubleOption("noise", 0.0, 0.0, 1e30));
    options.dropout = float(args.doubleOption("dropout", 0.0, 0.0, 1.0));
    options.seed = args.sizeOption("seed", 1, 0, SIZE_MAX);
    options.distance = float(args.doubleOption("distance", options.distance, 1.05, 1000.0));

    std::vector<ScanView> views;
    try
    {
        if (args.has("ring"))
            views = ringViews(int(args.sizeOption("ring", 8, 1, 360)));
        if (args.has("views"))
            for (const ScanView& v : parseViews(args.option("views")))
                views.push_back(v);
        if (views.empty())
            views = paperViews();
    }
    catch (const Error& e)
    {
        throw UsageError(e.what());
    }

    ImportReport import;
    Mesh mesh = readMesh(in, &import);
    requireTriangles(in, mesh);
    ScanSet scans = withContext(in, [&] { return scanMesh(mesh, views, options); });
    std::string stem = fileName(in);
    stem = stem.substr(0, stem.find_last_of('.'));
    for (std::string& f : scans.files)
        f = stem + "_" + f;
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec)
        throw Error(dir + ": cannot create the folder: " + ec.message());
    const std::string conf = writeScanSet(dir, stem, scans);

    if (args.flag("json"))
    {
        JsonWriter j;
        j.beginObject()
            .field("input", in)
            .field("conf", conf)
            .field("width", options.width)
            .field("height", options.height);
        j.field("noise", double(options.noise)).field("dropout", double(options.dropout));
        j.key("scans").beginArray();
        for (size_t i = 0; i < scans.images.size(); ++i)
            j.beginObject()
                .field("file", scans.files[i])
                .field("view", views[i].name)
                .field("valid", scans.images[i].validCount())
                .endObject();
        j.endArray().endObject();
        std::printf("%s\n", j.str().c_str());
        return 0;
    }
    printWarnings(import.warnings);
    for (size_t i = 0; i < scans.images.size(); ++i)
        std::printf("%s/%s: %s view, %zu of %u x %u samples valid\n", dir.c_str(), scans.files[i].c_str(),
                    views[i].name.c_str(), scans.images[i].validCount(), options.width, options.height);
    std::printf("%s: %zu range images\n", conf.c_str(), scans.images.size());
    return 0;
}

} // namespace wavelod::cli
