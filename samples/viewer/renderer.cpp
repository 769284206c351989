#include "renderer.h"

#include "config.h"
#include "facing_frag.h" // generated: SPIR-V of shaders/facing.frag as kFacingFrag
#include "facing_geom.h" // generated: SPIR-V of shaders/facing.geom as kFacingGeom
#include "mesh_frag.h"   // generated: SPIR-V of shaders/mesh.frag as kMeshFrag
#include "mesh_vert.h"   // generated: SPIR-V of shaders/mesh.vert as kMeshVert

#include <algorithm>
#include <chrono>
#include <cstring>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>

namespace wavelod::sample
{

namespace
{

// The push constants of shaders/mesh.vert and mesh.frag, byte for byte.
struct Push
{
    float view_projection[16];
    float color[4];
    uint32_t mode;
    uint32_t side;
};
static_assert(sizeof(Push) == 88, "Push matches the GLSL block: mat4 at 0, vec4 at 64, uints at 80 and 84");

VkShaderModule shaderModule(VkDevice device, const uint32_t* code, size_t bytes)
{
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = bytes;
    info.pCode = code;
    VkShaderModule module;
    VK_CHECK(vkCreateShaderModule(device, &info, nullptr, &module));
    return module;
}

VkPipeline createPipeline(const Renderer& r, VkShaderModule vert, VkShaderModule geom, VkShaderModule frag,
                          bool lines)
{
    VkPipelineShaderStageCreateInfo stages[3] = {{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                                 {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                                 {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vert;
    stages[0].pName = "main";
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = frag;
    stages[1].pName = "main";
    stages[2].stage = VK_SHADER_STAGE_GEOMETRY_BIT;
    stages[2].module = geom;
    stages[2].pName = "main";

    // Positions, normals, morph origins, morph weights: one buffer each, as the runtime keeps them.
    const VkVertexInputBindingDescription bindings[4] = {{0, 12, VK_VERTEX_INPUT_RATE_VERTEX},
                                                         {1, 12, VK_VERTEX_INPUT_RATE_VERTEX},
                                                         {2, 12, VK_VERTEX_INPUT_RATE_VERTEX},
                                                         {3, 4, VK_VERTEX_INPUT_RATE_VERTEX}};
    const VkVertexInputAttributeDescription attributes[4] = {{0, 0, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                             {1, 1, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                             {2, 2, VK_FORMAT_R32G32B32_SFLOAT, 0},
                                                             {3, 3, VK_FORMAT_R32_SFLOAT, 0}};
    VkPipelineVertexInputStateCreateInfo input{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    input.vertexBindingDescriptionCount = 4;
    input.pVertexBindingDescriptions = bindings;
    input.vertexAttributeDescriptionCount = 4;
    input.pVertexAttributeDescriptions = attributes;
    VkPipelineInputAssemblyStateCreateInfo assembly{
        VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkPipelineViewportStateCreateInfo viewport{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    raster.polygonMode = lines ? VK_POLYGON_MODE_LINE : VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_NONE; // both sides: shading lights the back side too
    raster.frontFace = VK_FRONT_FACE_COUNTER_CLOCKWISE;
    raster.lineWidth = 1.0f;
    // With a wireframe pass, filled surfaces are pushed back a little so that the lines over them
    // win the depth test; without one there is no bias (a slope-scaled bias pushes the steep front
    // faces at a silhouette behind the back faces there). Set per frame: dynamic state.
    raster.depthBiasEnable = lines ? VK_FALSE : VK_TRUE;
    VkPipelineMultisampleStateCreateInfo multisample{
        VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineDepthStencilStateCreateInfo depth{VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO};
    depth.depthTestEnable = VK_TRUE;
    depth.depthWriteEnable = lines ? VK_FALSE : VK_TRUE;
    depth.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
    VkPipelineColorBlendAttachmentState blend{};
    blend.colorWriteMask = 0xF;
    VkPipelineColorBlendStateCreateInfo blending{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    blending.attachmentCount = 1;
    blending.pAttachments = &blend;
    const VkDynamicState dynamic_states[4] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR,
                                              VK_DYNAMIC_STATE_DEPTH_BIAS,
                                              VK_DYNAMIC_STATE_DEPTH_WRITE_ENABLE};
    VkPipelineDynamicStateCreateInfo dynamic{VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO};
    dynamic.dynamicStateCount = 4;
    dynamic.pDynamicStates = dynamic_states;
    VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &r.color.format;
    rendering.depthAttachmentFormat = r.depth.format;

    VkGraphicsPipelineCreateInfo info{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    info.pNext = &rendering;
    info.stageCount = geom ? 3 : 2;
    info.pStages = stages;
    info.pVertexInputState = &input;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blending;
    info.pDynamicState = &dynamic;
    info.layout = r.layout;
    VkPipeline pipeline;
    VK_CHECK(vkCreateGraphicsPipelines(r.device.device, VK_NULL_HANDLE, 1, &info, nullptr, &pipeline));
    return pipeline;
}

} // namespace

bool createRenderer(Renderer& r, uint32_t width, uint32_t height, bool validation, std::string* error,
                    const std::vector<const char*>& instance_extensions, bool swapchain)
{
    if (!createDevice(r.device, validation, error, instance_extensions, swapchain))
        return false;
    r.width = width;
    r.height = height;
    const VkDevice d = r.device.device;
    r.color = createImage(r.device, width, height, VK_FORMAT_R8G8B8A8_UNORM,
                          VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT,
                          VK_IMAGE_ASPECT_COLOR_BIT);
    r.depth = createImage(r.device, width, height, VK_FORMAT_D32_SFLOAT,
                          VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT, VK_IMAGE_ASPECT_DEPTH_BIT);
    r.readback = createBuffer(r.device, VkDeviceSize(width) * height * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT);

    VkCommandPoolCreateInfo pool{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pool.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pool.queueFamilyIndex = r.device.queue_family;
    VK_CHECK(vkCreateCommandPool(d, &pool, nullptr, &r.pool));
    VkCommandBufferAllocateInfo alloc{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    alloc.commandPool = r.pool;
    alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    alloc.commandBufferCount = 1;
    VK_CHECK(vkAllocateCommandBuffers(d, &alloc, &r.cmd));
    VkFenceCreateInfo fence{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VK_CHECK(vkCreateFence(d, &fence, nullptr, &r.fence));

    const VkShaderStageFlags push_stages =
        VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    VkPushConstantRange range{push_stages, 0, sizeof(Push)};
    VkPipelineLayoutCreateInfo layout{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layout.pushConstantRangeCount = 1;
    layout.pPushConstantRanges = &range;
    VK_CHECK(vkCreatePipelineLayout(d, &layout, nullptr, &r.layout));
    VkShaderModule vert = shaderModule(d, kMeshVert, sizeof(kMeshVert));
    VkShaderModule frag = shaderModule(d, kMeshFrag, sizeof(kMeshFrag));
    VkPhysicalDeviceFeatures features;
    vkGetPhysicalDeviceFeatures(r.device.physical, &features);
    r.fill = createPipeline(r, vert, VK_NULL_HANDLE, frag, false);
    if (features.fillModeNonSolid)
        r.lines = createPipeline(r, vert, VK_NULL_HANDLE, frag, true);
    if (features.geometryShader)
    {
        VkShaderModule geom = shaderModule(d, kFacingGeom, sizeof(kFacingGeom));
        VkShaderModule facing = shaderModule(d, kFacingFrag, sizeof(kFacingFrag));
        r.facing = createPipeline(r, vert, geom, facing, false);
        vkDestroyShaderModule(d, geom, nullptr);
        vkDestroyShaderModule(d, facing, nullptr);
    }
    r.multi_draw = features.multiDrawIndirect;
    vkDestroyShaderModule(d, vert, nullptr);
    vkDestroyShaderModule(d, frag, nullptr);
    return true;
}

void destroyRenderer(Renderer& r)
{
    const VkDevice d = r.device.device;
    if (d)
    {
        vkDeviceWaitIdle(d);
        if (r.lines)
            vkDestroyPipeline(d, r.lines, nullptr);
        if (r.facing)
            vkDestroyPipeline(d, r.facing, nullptr);
        vkDestroyPipeline(d, r.fill, nullptr);
        vkDestroyPipelineLayout(d, r.layout, nullptr);
        vkDestroyFence(d, r.fence, nullptr);
        vkDestroyCommandPool(d, r.pool, nullptr);
        destroyBuffer(r.device, r.readback);
        destroyImage(r.device, r.color);
        destroyImage(r.device, r.depth);
    }
    destroyDevice(r.device);
}

void uploadAsset(Renderer& r, const Asset* asset, GpuMesh& mesh)
{
    const size_t capacity = lodVertexBound(asset); // every level, those still to stream in too
    const VkDeviceSize bytes = std::max<VkDeviceSize>(capacity * 12, 12);
    mesh.positions = createBuffer(r.device, bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    mesh.normals = createBuffer(r.device, bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    mesh.origins = createBuffer(r.device, bytes, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    mesh.weights =
        createBuffer(r.device, std::max<VkDeviceSize>(capacity * 4, 4), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    std::fill_n(static_cast<float*>(mesh.weights.mapped), capacity, 1.0f);
    refreshAsset(asset, mesh);
    mesh.morphed.resize(lodVertexBound(asset));
    mesh.patches = uint32_t(lodPatchCount(asset));
    mesh.patch_capacity = lodPatchCapacity(asset);
    mesh.indices = createBuffer(r.device, VkDeviceSize(mesh.patch_capacity) * mesh.patches * 12,
                                VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
    mesh.indirect = createBuffer(r.device, VkDeviceSize(mesh.patches) * sizeof(VkDrawIndexedIndirectCommand),
                                 VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
    mesh.counts.assign(mesh.patches, 0);
    mesh.dirty.assign(mesh.patches, 0);
    auto* commands = static_cast<VkDrawIndexedIndirectCommand*>(mesh.indirect.mapped);
    for (uint32_t p = 0; p < mesh.patches; ++p)
        commands[p] = {0, 1, uint32_t(p * mesh.patch_capacity * 3), 0, 0};
}

size_t refreshAsset(const Asset* asset, GpuMesh& mesh)
{
    const size_t vertices = levelVertexCount(asset, getAssetInfo(asset).levels_loaded);
    std::memcpy(mesh.positions.mapped, assetPositions(asset), vertices * 12);
    std::memcpy(mesh.normals.mapped, assetNormals(asset), vertices * 12);
    std::memcpy(mesh.origins.mapped, assetMorphOrigins(asset), vertices * 12);
    mesh.revision = getAssetInfo(asset).revision;
    return vertices * 36;
}

void destroyMesh(Renderer& r, GpuMesh& mesh)
{
    vkDeviceWaitIdle(r.device.device);
    destroyBuffer(r.device, mesh.positions);
    destroyBuffer(r.device, mesh.normals);
    destroyBuffer(r.device, mesh.origins);
    destroyBuffer(r.device, mesh.weights);
    destroyBuffer(r.device, mesh.indices);
    destroyBuffer(r.device, mesh.indirect);
    mesh = GpuMesh{};
}

// The CPU writes the mapped buffers while no frame is in flight: drawFrame (and the window's loop)
// wait for each frame's fence before returning, which is what makes these writes safe.
Upload updateMesh(GpuMesh& mesh, Lod* lod, float morph_step)
{
    const size_t triangles =
        emitPatches(lod, static_cast<uint32_t*>(mesh.indices.mapped), mesh.counts.data(), mesh.dirty.data());
    // Morph weights of the vertices the loaded levels hold (the buffer was sized for those).
    const size_t morphed = advanceMorph(lod, morph_step, mesh.morphed.data());
    const float* t = lodMorphWeights(lod);
    float* weights = static_cast<float*>(mesh.weights.mapped);
    const size_t capacity = size_t(mesh.weights.size / 4);
    for (size_t i = 0; i < morphed; ++i)
        if (mesh.morphed[i] < capacity)
            weights[mesh.morphed[i]] = t[mesh.morphed[i]];
    auto* commands = static_cast<VkDrawIndexedIndirectCommand*>(mesh.indirect.mapped);
    size_t dirty = 0;
    for (uint32_t p = 0; p < mesh.patches; ++p)
        if (mesh.dirty[p])
        {
            commands[p].indexCount = mesh.counts[p] * 3;
            ++dirty;
        }
    return {triangles * 12 + dirty * sizeof(VkDrawIndexedIndirectCommand) + morphed * 4, uint32_t(dirty)};
}

void recordFrame(Renderer& r, VkCommandBuffer cmd, const GpuMesh& mesh, const float view_projection[16],
                 const Pass* passes, size_t pass_count, const float clear[4])
{
    imageBarrier(cmd, r.color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                 VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, 0,
                 VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT, VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT);
    imageBarrier(cmd, r.depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                 VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL, VK_PIPELINE_STAGE_2_TOP_OF_PIPE_BIT, 0,
                 VK_PIPELINE_STAGE_2_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_2_LATE_FRAGMENT_TESTS_BIT,
                 VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_READ_BIT |
                     VK_ACCESS_2_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT);

    VkRenderingAttachmentInfo color{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    color.imageView = r.color.view;
    color.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    color.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    color.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    std::memcpy(color.clearValue.color.float32, clear, 16);
    VkRenderingAttachmentInfo depth{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
    depth.imageView = r.depth.view;
    depth.imageLayout = VK_IMAGE_LAYOUT_DEPTH_ATTACHMENT_OPTIMAL;
    depth.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    depth.storeOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    depth.clearValue.depthStencil = {1.0f, 0};
    VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
    rendering.renderArea = {{0, 0}, {r.width, r.height}};
    rendering.layerCount = 1;
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachments = &color;
    rendering.pDepthAttachment = &depth;
    vkCmdBeginRendering(cmd, &rendering);
    // A negative height puts +y up on screen, as in the LOD selection's clip space.
    const VkViewport viewport{0.0f, float(r.height), float(r.width), -float(r.height), 0.0f, 1.0f};
    const VkRect2D scissor{{0, 0}, {r.width, r.height}};
    vkCmdSetViewport(cmd, 0, 1, &viewport);
    vkCmdSetScissor(cmd, 0, 1, &scissor);
    const VkDeviceSize zero = 0;
    vkCmdBindVertexBuffers(cmd, 0, 1, &mesh.positions.buffer, &zero);
    vkCmdBindVertexBuffers(cmd, 1, 1, &mesh.normals.buffer, &zero);
    vkCmdBindVertexBuffers(cmd, 2, 1, &mesh.origins.buffer, &zero);
    vkCmdBindVertexBuffers(cmd, 3, 1, &mesh.weights.buffer, &zero);
    vkCmdBindIndexBuffer(cmd, mesh.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
    bool any_lines = false;
    for (size_t i = 0; i < pass_count; ++i)
        any_lines = any_lines || (passes[i].lines && r.lines);
    for (size_t i = 0; i < pass_count; ++i)
    {
        const Pass& pass = passes[i];
        const bool facing = pass.mode == WAVELOD_MODE_FACING;
        if ((pass.lines && !r.lines) || (facing && !r.facing))
            continue;
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS,
                          facing       ? r.facing
                          : pass.lines ? r.lines
                                       : r.fill);
        vkCmdSetDepthBias(cmd, any_lines ? 1.0f : 0.0f, 0.0f, any_lines ? 1.0f : 0.0f);
        Push push{};
        std::memcpy(push.view_projection, view_projection, sizeof(push.view_projection));
        std::memcpy(push.color, pass.color, sizeof(push.color));
        push.mode = pass.mode;
        // The facing mode draws the back faces first without writing depth, then the front faces
        // over them: a back face shows only where no front face covers the pixel at all (a hole),
        // not where the two meet at a silhouette within a rounding of each other.
        for (uint32_t side = facing ? 0 : 1; side < 2; ++side)
        {
            push.side = side;
            vkCmdSetDepthWriteEnable(cmd, (facing && side == 0) || pass.lines ? VK_FALSE : VK_TRUE);
            vkCmdPushConstants(cmd, r.layout,
                               VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_GEOMETRY_BIT |
                                   VK_SHADER_STAGE_FRAGMENT_BIT,
                               0, sizeof(push), &push);
            if (r.multi_draw)
                vkCmdDrawIndexedIndirect(cmd, mesh.indirect.buffer, 0, mesh.patches,
                                         sizeof(VkDrawIndexedIndirectCommand));
            else
                for (uint32_t p = 0; p < mesh.patches; ++p)
                    if (mesh.counts[p])
                        vkCmdDrawIndexed(cmd, mesh.counts[p] * 3, 1, uint32_t(p * mesh.patch_capacity * 3), 0,
                                         0);
        }
    }
    vkCmdEndRendering(cmd);

    imageBarrier(cmd, r.color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                 VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_PIPELINE_STAGE_2_COLOR_ATTACHMENT_OUTPUT_BIT,
                 VK_ACCESS_2_COLOR_ATTACHMENT_WRITE_BIT,
                 VK_PIPELINE_STAGE_2_COPY_BIT | VK_PIPELINE_STAGE_2_BLIT_BIT, VK_ACCESS_2_TRANSFER_READ_BIT);
}

double drawFrame(Renderer& r, const GpuMesh& mesh, const float view_projection[16], const Pass* passes,
                 size_t pass_count, const float clear[4], std::vector<uint8_t>* rgba)
{
    const VkCommandBuffer cmd = r.cmd;
    VK_CHECK(vkResetCommandBuffer(cmd, 0));
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
    recordFrame(r, cmd, mesh, view_projection, passes, pass_count, clear);
    VkBufferImageCopy copy{};
    copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    copy.imageExtent = {r.width, r.height, 1};
    vkCmdCopyImageToBuffer(cmd, r.color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, r.readback.buffer, 1,
                           &copy);
    VkMemoryBarrier2 to_host{VK_STRUCTURE_TYPE_MEMORY_BARRIER_2};
    to_host.srcStageMask = VK_PIPELINE_STAGE_2_COPY_BIT;
    to_host.srcAccessMask = VK_ACCESS_2_TRANSFER_WRITE_BIT;
    to_host.dstStageMask = VK_PIPELINE_STAGE_2_HOST_BIT;
    to_host.dstAccessMask = VK_ACCESS_2_HOST_READ_BIT;
    VkDependencyInfo dependency{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    dependency.memoryBarrierCount = 1;
    dependency.pMemoryBarriers = &to_host;
    vkCmdPipelineBarrier2(cmd, &dependency);
    VK_CHECK(vkEndCommandBuffer(cmd));

    const auto start = std::chrono::steady_clock::now();
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &cmd;
    VK_CHECK(vkQueueSubmit(r.device.queue, 1, &submit, r.fence));
    VK_CHECK(vkWaitForFences(r.device.device, 1, &r.fence, VK_TRUE, UINT64_MAX));
    VK_CHECK(vkResetFences(r.device.device, 1, &r.fence));
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (rgba)
    {
        rgba->resize(size_t(r.width) * r.height * 4);
        std::memcpy(rgba->data(), r.readback.mapped, rgba->size());
    }
    return ms;
}

bool writePng(const std::string& path, uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba)
{
    return stbi_write_png(path.c_str(), int(width), int(height), 4, rgba.data(), int(width * 4)) != 0;
}

bool readPng(const std::string& path, uint32_t& width, uint32_t& height, std::vector<uint8_t>& rgba)
{
    int w, h, n;
    unsigned char* data = stbi_load(path.c_str(), &w, &h, &n, 4);
    if (!data)
        return false;
    width = uint32_t(w);
    height = uint32_t(h);
    rgba.assign(data, data + size_t(w) * h * 4);
    stbi_image_free(data);
    return true;
}

} // namespace wavelod::sample
