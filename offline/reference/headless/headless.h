// A self-contained Vulkan host for tests, the CLI, benchmarks and the sample
// host's headless mode: creates its own instance, device and queue from the
// caller's vkGetInstanceProcAddr (the caller links the loader; the runtime does
// not), an offscreen colour + depth target, and renders one frame at a time
// with a VulkanSplatRenderer, reading the colour back as RGBA8.
#pragma once

#include <vulkan/vulkan_core.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "render/vulkan/splat_renderer.h"

namespace exg {

struct HeadlessDesc {
  PFN_vkGetInstanceProcAddr get_instance_proc_addr = nullptr;
  VkFormat color_format = VK_FORMAT_R8G8B8A8_UNORM;
  VkFormat depth_format = VK_FORMAT_D32_SFLOAT;  // the only format `HeadlessFrame::depth` can initialise
  bool reverse_z = false;
  // Vulkan 1.3 device with dynamic rendering instead of a render pass (the
  // renderer's other host path); unsupported where the device lacks it.
  bool dynamic_rendering = false;
  uint64_t max_chunk_bytes = 0;  // passed to the renderer
  uint64_t max_splats = 0;
  uint32_t splats_per_draw = 0;
  bool staged_upload = false;
  Parallel parallel;
};

// Handles for a caller that records its own opaque pass into the helper's frame.
struct HeadlessHandles {
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  VkRenderPass render_pass = VK_NULL_HANDLE;  // colour + depth, subpass 0; null with dynamic rendering
};

using OpaquePassFn = void (*)(void* user, VkCommandBuffer cmd);

struct HeadlessFrame {
  float clear_color[4] = {0, 0, 0, 0};
  float clear_depth = 1.0f;         // far plane (reverse_z: pass 0)
  const uint8_t* color = nullptr;   // optional width*height RGBA8, top row first: replaces the clear
  const float* depth = nullptr;     // optional width*height depth values in [0, 1]: replaces the clear
  OpaquePassFn opaque = nullptr;    // optional: recorded in the render pass before the splats
  void* opaque_user = nullptr;
  bool read_back = true;
};

struct HeadlessTimings {
  double frame_ms = 0;       // wall time: record, submit, wait (no readback copy to the caller)
  double sort_ms = 0;        // CPU, in record_preprocess
  double preprocess_ms = 0;  // GPU timestamps around the compute preprocess
  double draw_ms = 0;        // GPU timestamps around the render pass
  bool gpu_timestamps = false;
  SplatFrameStats stats;
};

class VulkanHeadless {
 public:
  VulkanHeadless();
  ~VulkanHeadless();
  VulkanHeadless(const VulkanHeadless&) = delete;
  VulkanHeadless& operator=(const VulkanHeadless&) = delete;

  // unsupported with "no Vulkan ..." in the message when no usable device exists.
  Status create(const HeadlessDesc& desc);
  void destroy();

  VulkanSplatRenderer& renderer();
  HeadlessHandles handles() const;
  std::string device_name() const;

  // Renders view.camera.width x height; rgba (if given) gets RGBA8 rows, top first.
  Status render(const SplatView& view, const HeadlessFrame& frame, std::vector<uint8_t>* rgba,
                HeadlessTimings* timings = nullptr);

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace exg
