// The level's opaque meshes drawn with simple lighting into the colour and depth
// buffer, before the splats (which depth-test against them). Host-side Vulkan:
// a pipeline in the render pass the frame uses, one vertex buffer.
#pragma once

#include <vulkan/vulkan.h>

#include <string>
#include <vector>

#include "level.h"

namespace host {

class MeshPass {
 public:
  ~MeshPass() { destroy(); }
  // False with `error` when the device lacks what is needed.
  bool create(VkPhysicalDevice physical, VkDevice device, VkRenderPass render_pass,
              const std::vector<level::OpaqueVertex>& vertices, std::string& error);
  void destroy();
  // Records the draw (inside the render pass); view_projection row-major world -> clip.
  void record(VkCommandBuffer cmd, const float view_projection[16], uint32_t width, uint32_t height) const;

 private:
  VkDevice device_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  VkDeviceMemory memory_ = VK_NULL_HANDLE;
  uint32_t vertex_count_ = 0;
};

}  // namespace host
