#include "vk.h"

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

namespace wavelod::sample
{

void vkFailed(const char* call, VkResult result, const char* file, int line)
{
    std::fprintf(stderr, "%s:%d: %s failed with VkResult %d\n", file, line, call, int(result));
    std::exit(3);
}

namespace
{

VKAPI_ATTR VkBool32 VKAPI_CALL onMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                         VkDebugUtilsMessageTypeFlagsEXT,
                                         const VkDebugUtilsMessengerCallbackDataEXT* data, void* user)
{
    Device* device = static_cast<Device*>(user);
    if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT)
    {
        ++device->validation_errors;
        std::fprintf(stderr, "vulkan %s: %s\n",
                     severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning",
                     data->pMessage);
    }
    return VK_FALSE;
}

bool hasLayer(const char* name)
{
    uint32_t count = 0;
    vkEnumerateInstanceLayerProperties(&count, nullptr);
    std::vector<VkLayerProperties> layers(count);
    vkEnumerateInstanceLayerProperties(&count, layers.data());
    for (const VkLayerProperties& l : layers)
        if (std::strcmp(l.layerName, name) == 0)
            return true;
    return false;
}

uint32_t memoryType(const Device& device, uint32_t bits, VkMemoryPropertyFlags flags)
{
    for (uint32_t i = 0; i < device.memory.memoryTypeCount; ++i)
        if ((bits & (1u << i)) && (device.memory.memoryTypes[i].propertyFlags & flags) == flags)
            return i;
    std::fprintf(stderr, "no Vulkan memory type with flags 0x%x\n", flags);
    std::exit(3);
}

VkDeviceMemory allocate(const Device& device, const VkMemoryRequirements& r, VkMemoryPropertyFlags flags)
{
    VkMemoryAllocateInfo alloc{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    alloc.allocationSize = r.size;
    alloc.memoryTypeIndex = memoryType(device, r.memoryTypeBits, flags);
    VkDeviceMemory memory;
    VK_CHECK(vkAllocateMemory(device.device, &alloc, nullptr, &memory));
    return memory;
}

} // namespace

bool createDevice(Device& device, bool validation, std::string* error,
                  const std::vector<const char*>& instance_extensions, bool swapchain)
{
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "wavelod-view";
    app.apiVersion = VK_API_VERSION_1_3;
    const char* layer = "VK_LAYER_KHRONOS_validation";
    device.validation = validation && hasLayer(layer);
    std::vector<const char*> extensions = instance_extensions;
    if (device.validation)
        extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    VkInstanceCreateInfo info{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    info.pApplicationInfo = &app;
    info.enabledLayerCount = device.validation ? 1 : 0;
    info.ppEnabledLayerNames = &layer;
    info.enabledExtensionCount = uint32_t(extensions.size());
    info.ppEnabledExtensionNames = extensions.data();
    if (vkCreateInstance(&info, nullptr, &device.instance) != VK_SUCCESS)
    {
        *error = "cannot create a Vulkan 1.3 instance (is a Vulkan driver installed? mesa-vulkan-drivers "
                 "provides lavapipe)";
        return false;
    }
    if (device.validation)
    {
        VkDebugUtilsMessengerCreateInfoEXT m{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
        m.messageSeverity =
            VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
        m.messageType =
            VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT;
        m.pfnUserCallback = onMessage;
        m.pUserData = &device;
        auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(device.instance, "vkCreateDebugUtilsMessengerEXT"));
        if (create)
            VK_CHECK(create(device.instance, &m, nullptr, &device.messenger));
    }

    uint32_t count = 0;
    vkEnumeratePhysicalDevices(device.instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(device.instance, &count, devices.data());
    const char* wanted = std::getenv("WAVELOD_DEVICE");
    int best_score = -1;
    for (VkPhysicalDevice d : devices)
    {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(d, &p);
        if (p.apiVersion < VK_API_VERSION_1_3)
            continue;
        uint32_t families = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(d, &families, nullptr);
        std::vector<VkQueueFamilyProperties> props(families);
        vkGetPhysicalDeviceQueueFamilyProperties(d, &families, props.data());
        uint32_t family = UINT32_MAX;
        for (uint32_t i = 0; i < families && family == UINT32_MAX; ++i)
            if (props[i].queueFlags & VK_QUEUE_GRAPHICS_BIT)
                family = i;
        if (family == UINT32_MAX)
            continue;
        int score = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU     ? 3
                    : p.deviceType == VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU ? 2
                                                                             : 1;
        if (wanted && std::strstr(p.deviceName, wanted))
            score = 10;
        if (score > best_score)
        {
            best_score = score;
            device.physical = d;
            device.queue_family = family;
            device.name = p.deviceName;
            device.is_cpu = p.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
        }
    }
    if (!device.physical)
    {
        *error = "no Vulkan 1.3 device with a graphics queue";
        return false;
    }
    vkGetPhysicalDeviceMemoryProperties(device.physical, &device.memory);

    const float priority = 1.0f;
    VkDeviceQueueCreateInfo queue{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    queue.queueFamilyIndex = device.queue_family;
    queue.queueCount = 1;
    queue.pQueuePriorities = &priority;
    VkPhysicalDeviceFeatures supported{};
    vkGetPhysicalDeviceFeatures(device.physical, &supported);
    VkPhysicalDeviceFeatures features{};
    features.fillModeNonSolid = supported.fillModeNonSolid; // wireframe
    features.multiDrawIndirect = supported.multiDrawIndirect;
    features.geometryShader = supported.geometryShader; // the crack test's facing
    VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    features13.dynamicRendering = VK_TRUE;
    features13.synchronization2 = VK_TRUE;
    VkDeviceCreateInfo create{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    create.pNext = &features13;
    create.queueCreateInfoCount = 1;
    create.pQueueCreateInfos = &queue;
    create.pEnabledFeatures = &features;
    const char* device_extensions[] = {VK_KHR_SWAPCHAIN_EXTENSION_NAME};
    create.enabledExtensionCount = swapchain ? 1 : 0;
    create.ppEnabledExtensionNames = device_extensions;
    if (vkCreateDevice(device.physical, &create, nullptr, &device.device) != VK_SUCCESS)
    {
        *error = "cannot create a Vulkan device on " + device.name;
        return false;
    }
    vkGetDeviceQueue(device.device, device.queue_family, 0, &device.queue);
    return true;
}

void destroyDevice(Device& device)
{
    if (device.device)
        vkDestroyDevice(device.device, nullptr);
    if (device.messenger)
    {
        auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
            vkGetInstanceProcAddr(device.instance, "vkDestroyDebugUtilsMessengerEXT"));
        if (destroy)
            destroy(device.instance, device.messenger, nullptr);
    }
    if (device.instance)
        vkDestroyInstance(device.instance, nullptr);
    device = Device{};
}

Buffer createBuffer(const Device& device, VkDeviceSize size, VkBufferUsageFlags usage)
{
    Buffer b;
    b.size = size;
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = size;
    info.usage = usage;
    VK_CHECK(vkCreateBuffer(device.device, &info, nullptr, &b.buffer));
    VkMemoryRequirements r;
    vkGetBufferMemoryRequirements(device.device, b.buffer, &r);
    b.memory =
        allocate(device, r, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    VK_CHECK(vkBindBufferMemory(device.device, b.buffer, b.memory, 0));
    VK_CHECK(vkMapMemory(device.device, b.memory, 0, size, 0, &b.mapped));
    return b;
}

void destroyBuffer(const Device& device, Buffer& b)
{
    if (b.buffer)
    {
        vkDestroyBuffer(device.device, b.buffer, nullptr);
        vkFreeMemory(device.device, b.memory, nullptr);
    }
    b = Buffer{};
}

Image createImage(const Device& device, uint32_t width, uint32_t height, VkFormat format,
                  VkImageUsageFlags usage, VkImageAspectFlags aspect)
{
    Image image;
    image.format = format;
    VkImageCreateInfo info{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    info.imageType = VK_IMAGE_TYPE_2D;
    info.format = format;
    info.extent = {width, height, 1};
    info.mipLevels = 1;
    info.arrayLayers = 1;
    info.samples = VK_SAMPLE_COUNT_1_BIT;
    info.tiling = VK_IMAGE_TILING_OPTIMAL;
    info.usage = usage;
    VK_CHECK(vkCreateImage(device.device, &info, nullptr, &image.image));
    VkMemoryRequirements r;
    vkGetImageMemoryRequirements(device.device, image.image, &r);
    image.memory = allocate(device, r, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    VK_CHECK(vkBindImageMemory(device.device, image.image, image.memory, 0));
    VkImageViewCreateInfo view{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    view.image = image.image;
    view.viewType = VK_IMAGE_VIEW_TYPE_2D;
    view.format = format;
    view.subresourceRange = {aspect, 0, 1, 0, 1};
    VK_CHECK(vkCreateImageView(device.device, &view, nullptr, &image.view));
    return image;
}

void destroyImage(const Device& device, Image& image)
{
    if (image.image)
    {
        vkDestroyImageView(device.device, image.view, nullptr);
        vkDestroyImage(device.device, image.image, nullptr);
        vkFreeMemory(device.device, image.memory, nullptr);
    }
    image = Image{};
}

void imageBarrier(VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from,
                  VkImageLayout to, VkPipelineStageFlags2 src_stage, VkAccessFlags2 src_access,
                  VkPipelineStageFlags2 dst_stage, VkAccessFlags2 dst_access)
{
    VkImageMemoryBarrier2 b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER_2};
    b.srcStageMask = src_stage;
    b.srcAccessMask = src_access;
    b.dstStageMask = dst_stage;
    b.dstAccessMask = dst_access;
    b.oldLayout = from;
    b.newLayout = to;
    b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    b.image = image;
    b.subresourceRange = {aspect, 0, 1, 0, 1};
    VkDependencyInfo d{VK_STRUCTURE_TYPE_DEPENDENCY_INFO};
    d.imageMemoryBarrierCount = 1;
    d.pImageMemoryBarriers = &b;
    vkCmdPipelineBarrier2(cmd, &d);
}

} // namespace wavelod::sample
