#include "mesh_pass.h"

#include <cmath>
#include <cstddef>
#include <cstring>

namespace exg::shader {
extern const uint32_t spv_mesh_vert[];
extern const size_t spv_mesh_vert_size;
extern const uint32_t spv_mesh_frag[];
extern const size_t spv_mesh_frag_size;
}  // namespace exg::shader

namespace host {
namespace {

struct Push {
  float view_projection[16];  // column-major for GLSL
  float light[4];
};

VkShaderModule module(VkDevice d, const uint32_t* code, size_t size) {
  VkShaderModuleCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  ci.codeSize = size;
  ci.pCode = code;
  VkShaderModule m = VK_NULL_HANDLE;
  return vkCreateShaderModule(d, &ci, nullptr, &m) == VK_SUCCESS ? m : VK_NULL_HANDLE;
}

}  // namespace

bool MeshPass::create(VkPhysicalDevice physical, VkDevice device, VkRenderPass render_pass,
                      const std::vector<level::OpaqueVertex>& vertices, std::string& error) {
  device_ = device;
  vertex_count_ = static_cast<uint32_t>(vertices.size());
  VkPushConstantRange range{VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof(Push)};
  VkPipelineLayoutCreateInfo li{};
  li.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  li.pushConstantRangeCount = 1;
  li.pPushConstantRanges = &range;
  if (vkCreatePipelineLayout(device, &li, nullptr, &layout_) != VK_SUCCESS) return error = "mesh pass: pipeline layout", false;
  VkShaderModule vs = module(device, exg::shader::spv_mesh_vert, exg::shader::spv_mesh_vert_size);
  VkShaderModule fs = module(device, exg::shader::spv_mesh_frag, exg::shader::spv_mesh_frag_size);
  if (!vs || !fs) return error = "mesh pass: shader modules", false;
  VkPipelineShaderStageCreateInfo stages[2]{};
  for (int i = 0; i < 2; ++i) {
    stages[i].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    stages[i].stage = i == 0 ? VK_SHADER_STAGE_VERTEX_BIT : VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[i].module = i == 0 ? vs : fs;
    stages[i].pName = "main";
  }
  VkVertexInputBindingDescription binding{0, sizeof(level::OpaqueVertex), VK_VERTEX_INPUT_RATE_VERTEX};
  VkVertexInputAttributeDescription attrs[3] = {
      {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(level::OpaqueVertex, position)},
      {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(level::OpaqueVertex, normal)},
      {2, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(level::OpaqueVertex, color)}};
  VkPipelineVertexInputStateCreateInfo vi{};
  vi.sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO;
  vi.vertexBindingDescriptionCount = 1;
  vi.pVertexBindingDescriptions = &binding;
  vi.vertexAttributeDescriptionCount = 3;
  vi.pVertexAttributeDescriptions = attrs;
  VkPipelineInputAssemblyStateCreateInfo ia{};
  ia.sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO;
  ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
  VkPipelineViewportStateCreateInfo vp{};
  vp.sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO;
  vp.viewportCount = 1;
  vp.scissorCount = 1;
  VkPipelineRasterizationStateCreateInfo rs{};
  rs.sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO;
  rs.polygonMode = VK_POLYGON_MODE_FILL;
  rs.cullMode = VK_CULL_MODE_NONE;
  rs.lineWidth = 1.0f;
  VkPipelineMultisampleStateCreateInfo ms{};
  ms.sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO;
  ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
  VkPipelineDepthStencilStateCreateInfo ds{};
  ds.sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO;
  ds.depthTestEnable = VK_TRUE;
  ds.depthWriteEnable = VK_TRUE;
  ds.depthCompareOp = VK_COMPARE_OP_LESS_OR_EQUAL;
  VkPipelineColorBlendAttachmentState blend{};
  blend.colorWriteMask = 0xF;
  VkPipelineColorBlendStateCreateInfo cb{};
  cb.sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO;
  cb.attachmentCount = 1;
  cb.pAttachments = &blend;
  VkDynamicState dyn[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
  VkPipelineDynamicStateCreateInfo dy{};
  dy.sType = VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO;
  dy.dynamicStateCount = 2;
  dy.pDynamicStates = dyn;
  VkGraphicsPipelineCreateInfo pi{};
  pi.sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO;
  pi.stageCount = 2;
  pi.pStages = stages;
  pi.pVertexInputState = &vi;
  pi.pInputAssemblyState = &ia;
  pi.pViewportState = &vp;
  pi.pRasterizationState = &rs;
  pi.pMultisampleState = &ms;
  pi.pDepthStencilState = &ds;
  pi.pColorBlendState = &cb;
  pi.pDynamicState = &dy;
  pi.layout = layout_;
  pi.renderPass = render_pass;
  const VkResult pr = vkCreateGraphicsPipelines(device, VK_NULL_HANDLE, 1, &pi, nullptr, &pipeline_);
  vkDestroyShaderModule(device, vs, nullptr);
  vkDestroyShaderModule(device, fs, nullptr);
  if (pr != VK_SUCCESS) return error = "mesh pass: graphics pipeline", false;
  if (vertices.empty()) return true;

  VkBufferCreateInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bi.size = vertices.size() * sizeof(level::OpaqueVertex);
  bi.usage = VK_BUFFER_USAGE_VERTEX_BUFFER_BIT;
  if (vkCreateBuffer(device, &bi, nullptr, &buffer_) != VK_SUCCESS) return error = "mesh pass: vertex buffer", false;
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(device, buffer_, &req);
  VkPhysicalDeviceMemoryProperties props;
  vkGetPhysicalDeviceMemoryProperties(physical, &props);
  uint32_t type = UINT32_MAX;
  const VkMemoryPropertyFlags want = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
  for (uint32_t i = 0; i < props.memoryTypeCount && type == UINT32_MAX; ++i)
    if ((req.memoryTypeBits & (1u << i)) && (props.memoryTypes[i].propertyFlags & want) == want) type = i;
  if (type == UINT32_MAX) return error = "mesh pass: no host-visible memory type", false;
  VkMemoryAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = type;
  if (vkAllocateMemory(device, &ai, nullptr, &memory_) != VK_SUCCESS) return error = "mesh pass: vertex memory", false;
  vkBindBufferMemory(device, buffer_, memory_, 0);
  void* mapped = nullptr;
  if (vkMapMemory(device, memory_, 0, bi.size, 0, &mapped) != VK_SUCCESS) return error = "mesh pass: map", false;
  std::memcpy(mapped, vertices.data(), bi.size);
  vkUnmapMemory(device, memory_);
  return true;
}

void MeshPass::destroy() {
  if (!device_) return;
  vkDeviceWaitIdle(device_);
  if (pipeline_) vkDestroyPipeline(device_, pipeline_, nullptr);
  if (layout_) vkDestroyPipelineLayout(device_, layout_, nullptr);
  if (buffer_) vkDestroyBuffer(device_, buffer_, nullptr);
  if (memory_) vkFreeMemory(device_, memory_, nullptr);
  device_ = VK_NULL_HANDLE;
  pipeline_ = VK_NULL_HANDLE;
  layout_ = VK_NULL_HANDLE;
  buffer_ = VK_NULL_HANDLE;
  memory_ = VK_NULL_HANDLE;
}

void MeshPass::record(VkCommandBuffer cmd, const float vp[16], uint32_t width, uint32_t height) const {
  if (!pipeline_ || vertex_count_ == 0) return;
  Push push;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) push.view_projection[4 * c + r] = vp[4 * r + c];
  const float l[3] = {0.4f, 0.8f, 0.45f};
  const float n = std::sqrt(l[0] * l[0] + l[1] * l[1] + l[2] * l[2]);
  push.light[0] = l[0] / n, push.light[1] = l[1] / n, push.light[2] = l[2] / n, push.light[3] = 0;
  VkViewport viewport{0, 0, static_cast<float>(width), static_cast<float>(height), 0, 1};
  VkRect2D scissor{{0, 0}, {width, height}};
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
  vkCmdSetViewport(cmd, 0, 1, &viewport);
  vkCmdSetScissor(cmd, 0, 1, &scissor);
  vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof push, &push);
  VkDeviceSize offset = 0;
  vkCmdBindVertexBuffers(cmd, 0, 1, &buffer_, &offset);
  vkCmdDraw(cmd, vertex_count_, 1, 0, 0);
}

}  // namespace host
