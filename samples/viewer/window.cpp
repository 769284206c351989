#include "window.h"

#include "config.h"

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <glm/geometric.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace wavelod::sample
{

namespace
{

struct Swapchain
{
    VkSwapchainKHR swapchain = VK_NULL_HANDLE;
    std::vector<VkImage> images;
    // One "rendered" semaphore per image: the present of an image may still wait on its semaphore
    // when the next frame is submitted, so a single one could be signalled twice.
    std::vector<VkSemaphore> rendered;
    VkExtent2D extent{};
};

bool createSwapchain(const Device& d, VkSurfaceKHR surface, GLFWwindow* window, Swapchain& s)
{
    VkSurfaceCapabilitiesKHR caps;
    VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(d.physical, surface, &caps));
    uint32_t count = 0;
    vkGetPhysicalDeviceSurfaceFormatsKHR(d.physical, surface, &count, nullptr);
    std::vector<VkSurfaceFormatKHR> formats(count);
    vkGetPhysicalDeviceSurfaceFormatsKHR(d.physical, surface, &count, formats.data());
    if (formats.empty())
        return false;
    VkSurfaceFormatKHR format = formats[0];
    for (const VkSurfaceFormatKHR& f : formats)
        if (f.format == VK_FORMAT_B8G8R8A8_UNORM || f.format == VK_FORMAT_R8G8B8A8_UNORM)
            format = f;
    int w = 0, h = 0;
    glfwGetFramebufferSize(window, &w, &h);
    while ((w == 0 || h == 0) && !glfwWindowShouldClose(window)) // minimised: wait to be shown again
    {
        glfwWaitEvents();
        glfwGetFramebufferSize(window, &w, &h);
    }
    VK_CHECK(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(d.physical, surface, &caps));
    s.extent =
        caps.currentExtent.width != UINT32_MAX ? caps.currentExtent : VkExtent2D{uint32_t(w), uint32_t(h)};
    if (s.extent.width == 0 || s.extent.height == 0)
        return false;
    VkSwapchainCreateInfoKHR info{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
    info.surface = surface;
    info.minImageCount = std::max(caps.minImageCount, 2u);
    if (caps.maxImageCount)
        info.minImageCount = std::min(info.minImageCount, caps.maxImageCount);
    info.imageFormat = format.format;
    info.imageColorSpace = format.colorSpace;
    info.imageExtent = s.extent;
    info.imageArrayLayers = 1;
    info.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT; // the offscreen frame is blitted in
    info.preTransform = caps.currentTransform;
    info.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
    info.presentMode = VK_PRESENT_MODE_FIFO_KHR; // always supported
    info.clipped = VK_TRUE;
    info.oldSwapchain = s.swapchain;
    VkSwapchainKHR next;
    VK_CHECK(vkCreateSwapchainKHR(d.device, &info, nullptr, &next));
    if (s.swapchain)
        vkDestroySwapchainKHR(d.device, s.swapchain, nullptr);
    s.swapchain = next;
    vkGetSwapchainImagesKHR(d.device, s.swapchain, &count, nullptr);
    s.images.resize(count);
    vkGetSwapchainImagesKHR(d.device, s.swapchain, &count, s.images.data());
    VkSemaphoreCreateInfo semaphore{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    while (s.rendered.size() < count)
    {
        VkSemaphore created;
        VK_CHECK(vkCreateSemaphore(d.device, &semaphore, nullptr, &created));
        s.rendered.push_back(created);
    }
    return true;
}

// Mouse and keys, through the window's user pointer.
struct Controls
{
    float yaw = 0.0f, pitch = 0.35f, distance = 2.6f; // distance in bounding radii
    float tolerance = 1.0f;
    bool wireframe = false;
    bool dragging = false;
    double last_x = 0.0, last_y = 0.0;
};

void onKey(GLFWwindow* window, int key, int, int action, int)
{
    if (action != GLFW_PRESS && action != GLFW_REPEAT)
        return;
    Controls& c = *static_cast<Controls*>(glfwGetWindowUserPointer(window));
    if (key == GLFW_KEY_ESCAPE)
        glfwSetWindowShouldClose(window, GLFW_TRUE);
    else if (key == GLFW_KEY_EQUAL || key == GLFW_KEY_KP_ADD)
        c.tolerance = std::min(c.tolerance * 1.25f, 256.0f);
    else if (key == GLFW_KEY_MINUS || key == GLFW_KEY_KP_SUBTRACT)
        c.tolerance = std::max(c.tolerance / 1.25f, 0.05f);
    else if (key == GLFW_KEY_W)
        c.wireframe = !c.wireframe;
}

void onButton(GLFWwindow* window, int button, int action, int)
{
    Controls& c = *static_cast<Controls*>(glfwGetWindowUserPointer(window));
    if (button == GLFW_MOUSE_BUTTON_LEFT)
    {
        c.dragging = action == GLFW_PRESS;
        glfwGetCursorPos(window, &c.last_x, &c.last_y);
    }
}

void onCursor(GLFWwindow* window, double x, double y)
{
    Controls& c = *static_cast<Controls*>(glfwGetWindowUserPointer(window));
    if (!c.dragging)
        return;
    c.yaw -= float(x - c.last_x) * 0.01f;
    c.pitch = std::clamp(c.pitch + float(y - c.last_y) * 0.01f, -1.5f, 1.5f);
    c.last_x = x;
    c.last_y = y;
}

void onScroll(GLFWwindow* window, double, double dy)
{
    Controls& c = *static_cast<Controls*>(glfwGetWindowUserPointer(window));
    c.distance = std::clamp(c.distance * std::pow(0.9f, float(dy)), 1.05f, 100.0f);
}

double median(std::vector<double> v)
{
    if (v.empty())
        return 0.0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

} // namespace

bool runWindow(Scene& scene, const WindowOptions& options, WindowReport& report, std::string* error)
{
    if (!glfwInit())
    {
        *error = "no display (GLFW could not initialize)";
        return false;
    }
    if (!glfwVulkanSupported())
    {
        glfwTerminate();
        *error = "GLFW finds no Vulkan loader";
        return false;
    }
    uint32_t count = 0;
    const char** required = glfwGetRequiredInstanceExtensions(&count);
    const std::vector<const char*> extensions(required, required + count);
    glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
    GLFWwindow* window =
        glfwCreateWindow(int(options.width), int(options.height), "wavelod-view", nullptr, nullptr);
    if (!window)
    {
        glfwTerminate();
        *error = "cannot open a window";
        return false;
    }
    Renderer renderer;
    if (!createRenderer(renderer, options.width, options.height, options.validation, error, extensions, true))
    {
        glfwDestroyWindow(window);
        glfwTerminate();
        return false;
    }
    const Device& d = renderer.device;
    VkSurfaceKHR surface;
    VK_CHECK(glfwCreateWindowSurface(d.instance, window, nullptr, &surface));
    VkBool32 present = VK_FALSE;
    vkGetPhysicalDeviceSurfaceSupportKHR(d.physical, d.queue_family, surface, &present);
    Swapchain swapchain;
    bool ok = present && createSwapchain(d, surface, window, swapchain);
    if (!ok)
        *error = "the device " + d.name + " cannot present to this window";

    GpuMesh mesh;
    uploadAsset(renderer, scene.asset, mesh);
    Controls controls;
    controls.tolerance = options.tolerance;
    controls.wireframe = options.wireframe;
    glfwSetWindowUserPointer(window, &controls);
    glfwSetKeyCallback(window, onKey);
    glfwSetMouseButtonCallback(window, onButton);
    glfwSetCursorPosCallback(window, onCursor);
    glfwSetScrollCallback(window, onScroll);
    VkSemaphoreCreateInfo semaphore{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
    VkSemaphore acquired;
    VK_CHECK(vkCreateSemaphore(d.device, &semaphore, nullptr, &acquired));

    std::vector<double> lod_ms, frame_ms;
    const float background[4] = {1.0f, 1.0f, 1.0f, 1.0f};
    const float aspect = float(options.width) / float(options.height);
    while (ok && !glfwWindowShouldClose(window) && (options.frames == 0 || report.frames < options.frames))
    {
        glfwPollEvents();
        const auto frame_start = std::chrono::steady_clock::now();
        View view;
        view.target = scene.center;
        view.eye = scene.center + scene.radius * controls.distance *
                                      glm::vec3(std::sin(controls.yaw) * std::cos(controls.pitch),
                                                std::sin(controls.pitch),
                                                std::cos(controls.yaw) * std::cos(controls.pitch));
        if (options.frames > 0)
            controls.yaw += 0.05f; // unattended runs orbit, so that the LOD changes
        const glm::mat4 vp = viewProjection(scene, view, aspect);
        const auto lod_start = std::chrono::steady_clock::now();
        const LodStats stats =
            selectByView(scene.lod, lodCamera(vp, options.width, options.height, controls.tolerance));
        updateMesh(mesh, scene.lod,
                   report.frames == 0 ? 1.0f : 1.0f / float(std::max(options.morph_frames, 1)));
        lod_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - lod_start).count());
        report.last_triangles = stats.triangles;

        uint32_t index = 0;
        VkResult acquire = vkAcquireNextImageKHR(d.device, swapchain.swapchain, UINT64_MAX, acquired,
                                                 VK_NULL_HANDLE, &index);
        if (acquire == VK_ERROR_OUT_OF_DATE_KHR)
        {
            vkDeviceWaitIdle(d.device);
            ok = createSwapchain(d, surface, window, swapchain);
            continue;
        }
        if (acquire != VK_SUCCESS && acquire != VK_SUBOPTIMAL_KHR)
            vkFailed("vkAcquireNextImageKHR", acquire, __FILE__, __LINE__);

        const Pass passes[2] = {{WAVELOD_MODE_SHADED, {0.72f, 0.74f, 0.78f, 1.0f}, false},
                                {WAVELOD_MODE_FLAT, {0.3f, 0.33f, 0.42f, 1.0f}, true}};
        const VkCommandBuffer cmd = renderer.cmd;
        VK_CHECK(vkResetCommandBuffer(cmd, 0));
        VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        VK_CHECK(vkBeginCommandBuffer(cmd, &begin));
        recordFrame(renderer, cmd, mesh, &vp[0][0], passes, controls.wireframe ? 2 : 1, background);
        const VkImage target = swapchain.images[index];
        imageBarrier(cmd, target, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED,
                     VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_2_BLIT_BIT, 0,
                     VK_PIPELINE_STAGE_2_BLIT_BIT, VK_ACCESS_2_TRANSFER_WRITE_BIT);
        VkImageBlit blit{};
        blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        blit.srcOffsets[1] = {int32_t(options.width), int32_t(options.height), 1};
        blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        blit.dstOffsets[1] = {int32_t(swapchain.extent.width), int32_t(swapchain.extent.height), 1};
        vkCmdBlitImage(cmd, renderer.color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, target,
                       VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit, VK_FILTER_LINEAR);
        imageBarrier(cmd, target, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                     VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_PIPELINE_STAGE_2_BLIT_BIT,
                     VK_ACCESS_2_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_2_BOTTOM_OF_PIPE_BIT, 0);
        VK_CHECK(vkEndCommandBuffer(cmd));

        const VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
        VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        submit.waitSemaphoreCount = 1;
        submit.pWaitSemaphores = &acquired;
        submit.pWaitDstStageMask = &wait_stage;
        submit.commandBufferCount = 1;
        submit.pCommandBuffers = &cmd;
        submit.signalSemaphoreCount = 1;
        submit.pSignalSemaphores = &swapchain.rendered[index];
        VK_CHECK(vkQueueSubmit(d.queue, 1, &submit, renderer.fence));
        VkPresentInfoKHR info{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
        info.waitSemaphoreCount = 1;
        info.pWaitSemaphores = &swapchain.rendered[index];
        info.swapchainCount = 1;
        info.pSwapchains = &swapchain.swapchain;
        info.pImageIndices = &index;
        const VkResult presented = vkQueuePresentKHR(d.queue, &info);
        VK_CHECK(vkWaitForFences(d.device, 1, &renderer.fence, VK_TRUE, UINT64_MAX));
        VK_CHECK(vkResetFences(d.device, 1, &renderer.fence));
        if (presented == VK_ERROR_OUT_OF_DATE_KHR || presented == VK_SUBOPTIMAL_KHR)
        {
            vkDeviceWaitIdle(d.device);
            ok = createSwapchain(d, surface, window, swapchain);
        }
        else if (presented != VK_SUCCESS)
            vkFailed("vkQueuePresentKHR", presented, __FILE__, __LINE__);

        char title[160];
        std::snprintf(title, sizeof(title), "wavelod-view: %u triangles, tolerance %.2f px, LOD %.2f ms (%s)",
                      stats.triangles, double(controls.tolerance), lod_ms.back(), d.name.c_str());
        glfwSetWindowTitle(window, title);
        frame_ms.push_back(
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - frame_start)
                .count());
        ++report.frames;
    }

    if (!ok && glfwWindowShouldClose(window))
        ok = true; // closed while minimised: not a failure
    else if (!ok && error->empty())
        *error = "the swapchain of " + d.name + " cannot be recreated";
    vkDeviceWaitIdle(d.device);
    report.median_lod_ms = median(lod_ms);
    report.median_frame_ms = median(frame_ms);
    report.device = d.name;
    report.validation_messages = d.validation_errors;
    vkDestroySemaphore(d.device, acquired, nullptr);
    for (VkSemaphore r : swapchain.rendered)
        vkDestroySemaphore(d.device, r, nullptr);
    destroyMesh(renderer, mesh);
    if (swapchain.swapchain)
        vkDestroySwapchainKHR(d.device, swapchain.swapchain, nullptr);
    vkDestroySurfaceKHR(d.instance, surface, nullptr);
    destroyRenderer(renderer);
    glfwDestroyWindow(window);
    glfwTerminate();
    return ok;
}

} // namespace wavelod::sample
