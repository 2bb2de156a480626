// Buffers with their own memory: enough for a renderer that owns a handful of
// large buffers (no sub-allocation needed).
#pragma once

#include <cstddef>

#include "core/status.h"
#include "render/vulkan/vk_api.h"

namespace exg {

struct VkContext {
  const VkApi* api = nullptr;
  VkDevice device = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory{};
  const VkAllocationCallbacks* allocator = nullptr;
};

struct GpuBuffer {
  VkBuffer buffer = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // non-null for host-visible buffers (persistently mapped)
};

enum class MemoryUse {
  device,  // device-local preferred, never mapped
  upload,  // host-visible + coherent, mapped; device-local too where available (lavapipe, ReBAR)
};

Status create_buffer(const VkContext& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use,
                     GpuBuffer& out);
void destroy_buffer(const VkContext& ctx, GpuBuffer& b);

// Memory type index with all `required` flags (preferring also `preferred`), or -1.
int find_memory_type(const VkPhysicalDeviceMemoryProperties& props, uint32_t type_bits,
                     VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred);

Status vk_error(const char* what, VkResult r);

}  // namespace exg
