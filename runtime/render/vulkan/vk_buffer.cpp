#include "render/vulkan/vk_buffer.h"

#include <string>

namespace exg {

Status vk_error(const char* what, VkResult r) {
  const StatusCode code = (r == VK_ERROR_OUT_OF_HOST_MEMORY || r == VK_ERROR_OUT_OF_DEVICE_MEMORY)
                              ? StatusCode::out_of_memory
                              : StatusCode::internal;
  return make_error(code, "vulkan", std::string(what) + " failed: " + vk_result_name(r));
}

int find_memory_type(const VkPhysicalDeviceMemoryProperties& props, uint32_t type_bits,
                     VkMemoryPropertyFlags required, VkMemoryPropertyFlags preferred) {
  int fallback = -1;
  for (uint32_t i = 0; i < props.memoryTypeCount; ++i) {
    if ((type_bits & (1u << i)) == 0) continue;
    const VkMemoryPropertyFlags f = props.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return static_cast<int>(i);
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  return fallback;
}

Status create_buffer(const VkContext& ctx, VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use,
                     GpuBuffer& out) {
  const VkApi& vk = *ctx.api;
  out = GpuBuffer{};
  auto info = vk_struct<VkBufferCreateInfo>(VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO);
  info.size = size;
  info.usage = usage;
  info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkResult r = vk.vkCreateBuffer(ctx.device, &info, ctx.allocator, &out.buffer);
  if (r != VK_SUCCESS) return vk_error("vkCreateBuffer", r);
  VkMemoryRequirements req;
  vk.vkGetBufferMemoryRequirements(ctx.device, out.buffer, &req);
  const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  const int type = use == MemoryUse::upload
                       ? find_memory_type(ctx.memory, req.memoryTypeBits, host, host | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT)
                       : find_memory_type(ctx.memory, req.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (type < 0) {
    destroy_buffer(ctx, out);
    return make_error(StatusCode::unsupported, "vulkan", "no memory type for a buffer of " + std::to_string(size) + " bytes");
  }
  auto alloc = vk_struct<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = static_cast<uint32_t>(type);
  r = vk.vkAllocateMemory(ctx.device, &alloc, ctx.allocator, &out.memory);
  if (r == VK_SUCCESS) r = vk.vkBindBufferMemory(ctx.device, out.buffer, out.memory, 0);
  if (r == VK_SUCCESS && use == MemoryUse::upload) r = vk.vkMapMemory(ctx.device, out.memory, 0, VK_WHOLE_SIZE, 0, &out.mapped);
  if (r != VK_SUCCESS) {
    destroy_buffer(ctx, out);
    return vk_error("buffer memory allocation", r);
  }
  out.size = size;
  return Status::ok_status();
}

void destroy_buffer(const VkContext& ctx, GpuBuffer& b) {
  const VkApi& vk = *ctx.api;
  if (b.buffer != VK_NULL_HANDLE) vk.vkDestroyBuffer(ctx.device, b.buffer, ctx.allocator);
  if (b.memory != VK_NULL_HANDLE) vk.vkFreeMemory(ctx.device, b.memory, ctx.allocator);  // unmaps too
  b = GpuBuffer{};
}

}  // namespace exg
