// Descriptor layouts and the two pipelines: compute preprocess and the splat draw.
#include "render/vulkan/spirv.h"
#include "render/vulkan/splat_renderer_impl.h"
#include "splat_bindings.h"

namespace exg {
namespace {

Status make_module(const VkContext& ctx, const uint32_t* code, size_t bytes, VkShaderModule& out) {
  auto info = vk_struct<VkShaderModuleCreateInfo>(VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO);
  info.codeSize = bytes;
  info.pCode = code;
  const VkResult r = ctx.api->vkCreateShaderModule(ctx.device, &info, ctx.allocator, &out);
  return r == VK_SUCCESS ? Status::ok_status() : vk_error("vkCreateShaderModule", r);
}

Status make_set_layout(const VkContext& ctx, uint32_t first, uint32_t second, VkShaderStageFlags stage,
                       VkDescriptorSetLayout& out) {
  VkDescriptorSetLayoutBinding b[2] = {};
  b[0].binding = first;
  b[1].binding = second;
  for (auto& x : b) {
    x.descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    x.descriptorCount = 1;
    x.stageFlags = stage;
  }
  auto info = vk_struct<VkDescriptorSetLayoutCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO);
  info.bindingCount = 2;
  info.pBindings = b;
  const VkResult r = ctx.api->vkCreateDescriptorSetLayout(ctx.device, &info, ctx.allocator, &out);
  return r == VK_SUCCESS ? Status::ok_status() : vk_error("vkCreateDescriptorSetLayout", r);
}

Status make_pipeline_layout(const VkContext& ctx, VkDescriptorSetLayout set, VkShaderStageFlags stage,
                            uint32_t push_bytes, VkPipelineLayout& out) {
  VkPushConstantRange range{stage, 0, push_bytes};
  auto info = vk_struct<VkPipelineLayoutCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO);
  info.setLayoutCount = 1;
  info.pSetLayouts = &set;
  info.pushConstantRangeCount = 1;
  info.pPushConstantRanges = &range;
  const VkResult r = ctx.api->vkCreatePipelineLayout(ctx.device, &info, ctx.allocator, &out);
  return r == VK_SUCCESS ? Status::ok_status() : vk_error("vkCreatePipelineLayout", r);
}

}  // namespace

Status VulkanSplatRenderer::Impl::create_pipelines() {
  const VkApi& api = vk;
  EXG_RETURN_IF_ERROR(make_set_layout(ctx, EXG_BIND_SPLATS, EXG_BIND_PROJECTED, VK_SHADER_STAGE_COMPUTE_BIT, compute_layout));
  EXG_RETURN_IF_ERROR(make_set_layout(ctx, EXG_BIND_PROJECTED, EXG_BIND_ORDER, VK_SHADER_STAGE_VERTEX_BIT, draw_layout));
  EXG_RETURN_IF_ERROR(make_pipeline_layout(ctx, compute_layout, VK_SHADER_STAGE_COMPUTE_BIT, EXG_PREPROCESS_PUSH_BYTES,
                                           compute_pipeline_layout));
  EXG_RETURN_IF_ERROR(make_pipeline_layout(ctx, draw_layout, VK_SHADER_STAGE_VERTEX_BIT, EXG_DRAW_PUSH_BYTES,
                                           draw_pipeline_layout));

  VkShaderModule comp = VK_NULL_HANDLE, vert = VK_NULL_HANDLE, frag = VK_NULL_HANDLE;
  Status st = make_module(ctx, shader::spv_splat_preprocess_comp, shader::spv_splat_preprocess_comp_size, comp);
  if (st.ok()) st = make_module(ctx, shader::spv_splat_vert, shader::spv_splat_vert_size, vert);
  if (st.ok()) st = make_module(ctx, shader::spv_splat_frag, shader::spv_splat_frag_size, frag);

  if (st.ok()) {
    auto info = vk_struct<VkComputePipelineCreateInfo>(VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO);
    info.stage = vk_struct<VkPipelineShaderStageCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO);
    info.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    info.stage.module = comp;
    info.stage.pName = "main";
    info.layout = compute_pipeline_layout;
    const VkResult r = api.vkCreateComputePipelines(ctx.device, VK_NULL_HANDLE, 1, &info, ctx.allocator, &compute_pipeline);
    if (r != VK_SUCCESS) st = vk_error("vkCreateComputePipelines", r);
  }
  if (st.ok()) {
    VkPipelineShaderStageCreateInfo stages[2] = {};
    stages[0].sType = stages[1].sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    stages[0].stage = VK_SHADER_STAGE_VERTEX_BIT;
    stages[0].module = vert;
    stages[0].pName = "main";
    stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
    stages[1].module = frag;
    stages[1].pName = "main";
    auto vertex_input = vk_struct<VkPipelineVertexInputStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO);
    auto assembly = vk_struct<VkPipelineInputAssemblyStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO);
    assembly.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;  // one triangle an instance
    auto viewport = vk_struct<VkPipelineViewportStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO);
    viewport.viewportCount = 1;
    viewport.scissorCount = 1;
    auto raster = vk_struct<VkPipelineRasterizationStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO);
    raster.polygonMode = VK_POLYGON_MODE_FILL;
    raster.cullMode = VK_CULL_MODE_NONE;
    raster.lineWidth = 1.0f;
    auto multisample = vk_struct<VkPipelineMultisampleStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO);
    multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    auto depth = vk_struct<VkPipelineDepthStencilStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO);
    depth.depthTestEnable = desc.depth_format != VK_FORMAT_UNDEFINED ? VK_TRUE : VK_FALSE;
    depth.depthWriteEnable = VK_FALSE;  // splats are transparent: the host's depth stays as it was
    depth.depthCompareOp = desc.reverse_z ? VK_COMPARE_OP_GREATER_OR_EQUAL : VK_COMPARE_OP_LESS_OR_EQUAL;
    VkPipelineColorBlendAttachmentState blend{};
    blend.blendEnable = VK_TRUE;
    blend.srcColorBlendFactor = blend.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    blend.dstColorBlendFactor = blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA;
    blend.colorBlendOp = blend.alphaBlendOp = VK_BLEND_OP_ADD;
    blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                           VK_COLOR_COMPONENT_A_BIT;
    auto blending = vk_struct<VkPipelineColorBlendStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO);
    blending.attachmentCount = 1;
    blending.pAttachments = &blend;
    const VkDynamicState dynamic_states[2] = {VK_DYNAMIC_STATE_VIEWPORT, VK_DYNAMIC_STATE_SCISSOR};
    auto dynamic = vk_struct<VkPipelineDynamicStateCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_DYNAMIC_STATE_CREATE_INFO);
    dynamic.dynamicStateCount = 2;
    dynamic.pDynamicStates = dynamic_states;
    auto rendering = vk_struct<VkPipelineRenderingCreateInfo>(VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO);
    rendering.colorAttachmentCount = 1;
    rendering.pColorAttachmentFormats = &desc.color_format;
    rendering.depthAttachmentFormat = desc.depth_format;

    auto info = vk_struct<VkGraphicsPipelineCreateInfo>(VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO);
    info.pNext = desc.render_pass == VK_NULL_HANDLE ? &rendering : nullptr;
    info.stageCount = 2;
    info.pStages = stages;
    info.pVertexInputState = &vertex_input;
    info.pInputAssemblyState = &assembly;
    info.pViewportState = &viewport;
    info.pRasterizationState = &raster;
    info.pMultisampleState = &multisample;
    info.pDepthStencilState = &depth;
    info.pColorBlendState = &blending;
    info.pDynamicState = &dynamic;
    info.layout = draw_pipeline_layout;
    info.renderPass = desc.render_pass;
    info.subpass = desc.subpass;
    const VkResult r = api.vkCreateGraphicsPipelines(ctx.device, VK_NULL_HANDLE, 1, &info, ctx.allocator, &draw_pipeline);
    if (r != VK_SUCCESS) st = vk_error("vkCreateGraphicsPipelines", r);
  }
  for (VkShaderModule m : {comp, vert, frag})
    if (m != VK_NULL_HANDLE) api.vkDestroyShaderModule(ctx.device, m, ctx.allocator);
  if (!st.ok()) return st;

  VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2 * kMaxFramesInFlight};
  auto pool = vk_struct<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
  pool.maxSets = kMaxFramesInFlight;
  pool.poolSizeCount = 1;
  pool.pPoolSizes = &size;
  VkResult r = api.vkCreateDescriptorPool(ctx.device, &pool, ctx.allocator, &draw_pool);
  if (r != VK_SUCCESS) return vk_error("vkCreateDescriptorPool", r);
  for (uint32_t s = 0; s < desc.frames_in_flight; ++s) {
    auto alloc = vk_struct<VkDescriptorSetAllocateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO);
    alloc.descriptorPool = draw_pool;
    alloc.descriptorSetCount = 1;
    alloc.pSetLayouts = &draw_layout;
    r = api.vkAllocateDescriptorSets(ctx.device, &alloc, &slots[s].draw_set);
    if (r != VK_SUCCESS) return vk_error("vkAllocateDescriptorSets", r);
  }
  return Status::ok_status();
}

void VulkanSplatRenderer::Impl::destroy_pipelines() {
  const VkDevice d = ctx.device;
  if (draw_pool != VK_NULL_HANDLE) vk.vkDestroyDescriptorPool(d, draw_pool, ctx.allocator);
  if (compute_pipeline != VK_NULL_HANDLE) vk.vkDestroyPipeline(d, compute_pipeline, ctx.allocator);
  if (draw_pipeline != VK_NULL_HANDLE) vk.vkDestroyPipeline(d, draw_pipeline, ctx.allocator);
  if (compute_pipeline_layout != VK_NULL_HANDLE) vk.vkDestroyPipelineLayout(d, compute_pipeline_layout, ctx.allocator);
  if (draw_pipeline_layout != VK_NULL_HANDLE) vk.vkDestroyPipelineLayout(d, draw_pipeline_layout, ctx.allocator);
  if (compute_layout != VK_NULL_HANDLE) vk.vkDestroyDescriptorSetLayout(d, compute_layout, ctx.allocator);
  if (draw_layout != VK_NULL_HANDLE) vk.vkDestroyDescriptorSetLayout(d, draw_layout, ctx.allocator);
  draw_pool = VK_NULL_HANDLE;
  compute_pipeline = draw_pipeline = VK_NULL_HANDLE;
  compute_pipeline_layout = draw_pipeline_layout = VK_NULL_HANDLE;
  compute_layout = draw_layout = VK_NULL_HANDLE;
  for (auto& s : slots) s.draw_set = VK_NULL_HANDLE;
}

}  // namespace exg
