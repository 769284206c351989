// The sample renderer: an offscreen colour and depth target, one pipeline (filled or lines), the
// LOD mesh in host-visible buffers that the runtime's patch output is written into directly, and a
// read-back of every frame. Works on any Vulkan 1.3 device, lavapipe included.
#pragma once

#include "vk.h"

#include "wavelod/wavelod.h"

#include <cstdint>
#include <string>
#include <vector>

namespace wavelod::sample
{

struct Renderer
{
    Device device;
    uint32_t width = 0, height = 0;
    Image color, depth;
    Buffer readback;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer cmd = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline fill = VK_NULL_HANDLE;
    VkPipeline lines = VK_NULL_HANDLE;  // null when the device has no fillModeNonSolid
    VkPipeline facing = VK_NULL_HANDLE; // the crack test's (a geometry shader decides the facing)
    bool multi_draw = false;
};

bool createRenderer(Renderer& r, uint32_t width, uint32_t height, bool validation, std::string* error,
                    const std::vector<const char*>& instance_extensions = {}, bool swapchain = false);
void destroyRenderer(Renderer& r);

// The asset's vertices (uploaded once) and the LOD's patches (rewritten where they changed).
struct GpuMesh
{
    Buffer positions, normals, origins, weights, indices, indirect;
    uint32_t revision = 0; // AssetInfo::revision of the vertex data uploaded
    uint32_t patches = 0;
    size_t patch_capacity = 0; // triangles per patch slot
    std::vector<uint32_t> counts;
    std::vector<uint8_t> dirty;
    std::vector<uint32_t> morphed; // scratch: vertices whose morph weight changed
};

// Vertex buffers sized for every level the asset declares, filled with the loaded ones.
void uploadAsset(Renderer& r, const Asset* asset, GpuMesh& mesh);
// After a stream call that changed the asset (AssetInfo::revision): the loaded vertices' positions,
// normals and morph origins again (a partial level's vertices move as their chunks arrive, and
// every new level changes the normals). Returns the bytes written.
size_t refreshAsset(const Asset* asset, GpuMesh& mesh);
void destroyMesh(Renderer& r, GpuMesh& mesh);

struct Upload
{
    size_t bytes;     // index and draw-command bytes written: what a discrete GPU would upload
    uint32_t patches; // patches rewritten
};

// Writes the Lod's changed patches straight into the index buffer and their draw commands into the
// indirect buffer, and advances the geomorphs by `morph_step` (1: vertices appear in place at once)
// writing the weights that changed.
Upload updateMesh(GpuMesh& mesh, Lod* lod, float morph_step = 1.0f);

struct Pass
{
    uint32_t mode;  // WAVELOD_MODE_* (shaders/config.h)
    float color[4]; // shaded and flat modes
    bool lines;     // wireframe (drawn over a filled pass, depth-tested)
};

// Draws the passes over a clear colour with depth testing, reads the image back (RGBA8, rows top
// first) into `rgba` when given, and returns the milliseconds from submit to the image being ready.
// `view_projection` is column-major, Vulkan clip space (depth 0..1); y points up on screen.
double drawFrame(Renderer& r, const GpuMesh& mesh, const float view_projection[16], const Pass* passes,
                 size_t pass_count, const float clear[4], std::vector<uint8_t>* rgba);

// Records the passes into `cmd` (begun by the caller): the offscreen colour image ends in
// TRANSFER_SRC_OPTIMAL, ready to be copied or blitted.
void recordFrame(Renderer& r, VkCommandBuffer cmd, const GpuMesh& mesh, const float view_projection[16],
                 const Pass* passes, size_t pass_count, const float clear[4]);

// PNG output (stb_image_write); false when the file cannot be written.
bool writePng(const std::string& path, uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba);
// PNG input (stb_image), RGBA8; false when the file is missing or not a PNG.
bool readPng(const std::string& path, uint32_t& width, uint32_t& height, std::vector<uint8_t>& rgba);

} // namespace wavelod::sample
