// The Vulkan parts of the sample renderer, as free functions over plain structs (after niagara):
// device (instance, physical device, queue, validation messages), resources (buffers, images),
// and the checks every call goes through.
#pragma once

#include <vulkan/vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace wavelod::sample
{

// A Vulkan call that fails is a broken renderer, not bad input: report where and stop.
#define VK_CHECK(call)                                                                                       \
    do                                                                                                       \
    {                                                                                                        \
        VkResult vk_check_result = (call);                                                                   \
        if (vk_check_result != VK_SUCCESS)                                                                   \
            ::wavelod::sample::vkFailed(#call, vk_check_result, __FILE__, __LINE__);                         \
    } while (0)

[[noreturn]] void vkFailed(const char* call, VkResult result, const char* file, int line);

struct Device
{
    VkInstance instance = VK_NULL_HANDLE;
    VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkDevice device = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    uint32_t queue_family = 0;
    VkPhysicalDeviceMemoryProperties memory{};
    std::string name;               // of the physical device
    bool is_cpu = false;            // lavapipe and other software rasterizers
    bool validation = false;        // the Khronos validation layer is on
    uint32_t validation_errors = 0; // messages of severity error (and warnings) seen so far
};

// Any device with a graphics queue, CPU devices included (lavapipe); a discrete or integrated GPU
// first when there is one, unless WAVELOD_DEVICE names part of another device's name. With
// `validation`, the Khronos layer is enabled when installed (messages go to stderr and are counted).
// Returns false with a message when no device can be created.
// `instance_extensions` are added to the instance (a window's surface extensions); `swapchain` also
// enables VK_KHR_swapchain on the device.
bool createDevice(Device& device, bool validation, std::string* error,
                  const std::vector<const char*>& instance_extensions = {}, bool swapchain = false);
void destroyDevice(Device& device);

struct Buffer
{
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    void* mapped = nullptr; // host-visible buffers stay mapped
    VkDeviceSize size = 0;
};

// Host-visible, coherent and mapped: what the CPU writes is what the GPU reads, no staging.
Buffer createBuffer(const Device& device, VkDeviceSize size, VkBufferUsageFlags usage);
void destroyBuffer(const Device& device, Buffer& buffer);

struct Image
{
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
};

Image createImage(const Device& device, uint32_t width, uint32_t height, VkFormat format,
                  VkImageUsageFlags usage, VkImageAspectFlags aspect);
void destroyImage(const Device& device, Image& image);

// One image layout transition (synchronization2), the whole image, one mip, one layer.
void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from,
                  VkImageLayout to, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                  VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access);

} // namespace wavelod::sample
