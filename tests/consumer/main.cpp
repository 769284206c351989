// Loads an asset through the installed runtime, picks a level of detail and prints what it got.
#include <wavelod/wavelod.h>

#include <cstdio>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv)
{
    if (argc != 2)
        return 2;
    std::ifstream file(argv[1], std::ios::binary);
    const std::vector<char> bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
    wavelod::Asset* asset = nullptr;
    wavelod::ErrorInfo error;
    if (wavelod::loadAsset(bytes.data(), bytes.size(), 0, &asset, &error) != wavelod::Status::ok)
    {
        std::fprintf(stderr, "consumer: %s\n", error.message);
        return 1;
    }
    wavelod::Lod* lod = nullptr;
    if (wavelod::createLod(asset, &lod, &error) != wavelod::Status::ok)
        return 1;
    const wavelod::LodStats stats = wavelod::selectByTriangles(lod, wavelod::lodTriangleBound(asset) / 2);
    std::vector<uint32_t> indices(wavelod::lodTriangleBound(asset) * 3);
    const size_t triangles = wavelod::emitTriangles(lod, indices.data());
    std::printf("levels %u, half budget: %zu triangles (%u)\n", wavelod::getAssetInfo(asset).level_count, triangles,
                stats.triangles);
    wavelod::destroyLod(lod);
    wavelod::destroyAsset(asset);
    return triangles == stats.triangles && triangles > 0 ? 0 : 1;
}
