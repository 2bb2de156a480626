// Internals of VulkanHeadless shared by its source files (not installed).
#pragma once

#include <string>

#include "reference/headless/headless.h"
#include "render/vulkan/vk_api.h"
#include "render/vulkan/vk_buffer.h"

#define EXG_VK_CHECK(call)                                    \
  do {                                                        \
    const VkResult exg_r_ = (call);                           \
    if (exg_r_ != VK_SUCCESS) return vk_error(#call, exg_r_); \
  } while (0)

namespace exg {

inline Status headless_unsupported(const std::string& m) { return make_error(StatusCode::unsupported, "vulkan headless", m); }
inline Status headless_invalid(const std::string& m) { return make_error(StatusCode::invalid_argument, "vulkan headless", m); }

struct GpuImage {
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
};

struct VulkanHeadless::Impl {
  HeadlessDesc desc;
  VkApi vk;
  VkContext ctx;
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t family = 0;
  VkQueue queue = VK_NULL_HANDLE;
  std::string name;
  VkCommandPool pool = VK_NULL_HANDLE;
  VkCommandBuffer cmd = VK_NULL_HANDLE;
  VkFence fence = VK_NULL_HANDLE;
  VkQueryPool queries = VK_NULL_HANDLE;
  double timestamp_ns = 0;  // 0: no timestamps on this queue
  VkRenderPass render_pass = VK_NULL_HANDLE;
  VulkanSplatRenderer renderer;
  // Target, recreated when the view size changes.
  int width = 0, height = 0;
  GpuImage color, depth;
  VkFramebuffer framebuffer = VK_NULL_HANDLE;
  GpuBuffer staging, readback;

  Status create_device();
  Status create_render_pass();
  Status create_image(VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect, GpuImage& out);
  void destroy_image(GpuImage& img);
  Status ensure_target(int w, int h);
  void destroy_target();
  Status record_frame(const SplatView& view, const HeadlessFrame& frame);
};

}  // namespace exg
