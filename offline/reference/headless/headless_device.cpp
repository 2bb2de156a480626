// The headless host's instance, device, render pass and offscreen target.
#include <vector>

#include "reference/headless/headless_impl.h"

namespace exg {
namespace {

int device_rank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
    default: return 4;
  }
}

}  // namespace

Status VulkanHeadless::Impl::create_device() {
  if (const char* missing = vk.load_global(desc.get_instance_proc_addr))
    return headless_unsupported(std::string("no Vulkan loader: ") + missing + " missing");
  auto app = vk_struct<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
  app.pApplicationName = "excellgen";
  app.apiVersion = desc.dynamic_rendering ? VK_API_VERSION_1_3 : VK_API_VERSION_1_0;
  auto info = vk_struct<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
  info.pApplicationInfo = &app;
  VkResult r = vk.vkCreateInstance(&info, nullptr, &instance);
  if (r != VK_SUCCESS) return headless_unsupported(std::string("no Vulkan driver: vkCreateInstance gave ") + vk_result_name(r));
  if (const char* missing = vk.load_instance(instance)) return headless_unsupported(std::string("no Vulkan instance function ") + missing);
  uint32_t count = 0;
  vk.vkEnumeratePhysicalDevices(instance, &count, nullptr);
  std::vector<VkPhysicalDevice> devices(count);
  if (count > 0) vk.vkEnumeratePhysicalDevices(instance, &count, devices.data());
  int best_rank = 99;
  for (VkPhysicalDevice pd : devices) {
    VkPhysicalDeviceProperties props;
    vk.vkGetPhysicalDeviceProperties(pd, &props);
    uint32_t nf = 0;
    vk.vkGetPhysicalDeviceQueueFamilyProperties(pd, &nf, nullptr);
    std::vector<VkQueueFamilyProperties> fams(nf);
    vk.vkGetPhysicalDeviceQueueFamilyProperties(pd, &nf, fams.data());
    if (desc.dynamic_rendering && props.apiVersion < VK_API_VERSION_1_3) continue;
    for (uint32_t f = 0; f < nf; ++f) {
      const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
      if ((fams[f].queueFlags & need) != need || device_rank(props.deviceType) >= best_rank) continue;
      best_rank = device_rank(props.deviceType);
      physical = pd;
      family = f;
      name = props.deviceName;
      timestamp_ns = fams[f].timestampValidBits > 0 ? static_cast<double>(props.limits.timestampPeriod) : 0.0;
      break;
    }
  }
  if (physical == VK_NULL_HANDLE)
    return headless_unsupported(desc.dynamic_rendering ? "no Vulkan 1.3 device with a graphics and compute queue"
                                              : "no Vulkan device with a graphics and compute queue");
  const float priority = 1.0f;
  auto qinfo = vk_struct<VkDeviceQueueCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO);
  qinfo.queueFamilyIndex = family;
  qinfo.queueCount = 1;
  qinfo.pQueuePriorities = &priority;
  auto dinfo = vk_struct<VkDeviceCreateInfo>(VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO);
  dinfo.queueCreateInfoCount = 1;
  dinfo.pQueueCreateInfos = &qinfo;
  auto features13 = vk_struct<VkPhysicalDeviceVulkan13Features>(VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES);
  features13.dynamicRendering = VK_TRUE;
  if (desc.dynamic_rendering) dinfo.pNext = &features13;
  r = vk.vkCreateDevice(physical, &dinfo, nullptr, &device);
  if (r != VK_SUCCESS) return headless_unsupported(std::string("no Vulkan device: vkCreateDevice gave ") + vk_result_name(r));
  if (const char* missing = vk.load_device(device)) return headless_unsupported(std::string("no Vulkan device function ") + missing);
  vk.vkGetDeviceQueue(device, family, 0, &queue);
  ctx.api = &vk;
  ctx.device = device;
  vk.vkGetPhysicalDeviceMemoryProperties(physical, &ctx.memory);

  auto pinfo = vk_struct<VkCommandPoolCreateInfo>(VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO);
  pinfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pinfo.queueFamilyIndex = family;
  EXG_VK_CHECK(vk.vkCreateCommandPool(device, &pinfo, nullptr, &pool));
  auto alloc = vk_struct<VkCommandBufferAllocateInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO);
  alloc.commandPool = pool;
  alloc.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  alloc.commandBufferCount = 1;
  EXG_VK_CHECK(vk.vkAllocateCommandBuffers(device, &alloc, &cmd));
  auto finfo = vk_struct<VkFenceCreateInfo>(VK_STRUCTURE_TYPE_FENCE_CREATE_INFO);
  EXG_VK_CHECK(vk.vkCreateFence(device, &finfo, nullptr, &fence));
  if (timestamp_ns > 0) {
    auto qp = vk_struct<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
    qp.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qp.queryCount = 3;
    EXG_VK_CHECK(vk.vkCreateQueryPool(device, &qp, nullptr, &queries));
  }
  return Status::ok_status();
}

Status VulkanHeadless::Impl::create_render_pass() {
  VkAttachmentDescription att[2] = {};
  att[0].format = desc.color_format;
  att[0].samples = VK_SAMPLE_COUNT_1_BIT;
  att[0].loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
  att[0].storeOp = VK_ATTACHMENT_STORE_OP_STORE;
  att[0].stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
  att[0].stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
  att[0].initialLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
  att[0].finalLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  att[1] = att[0];
  att[1].format = desc.depth_format;
  att[1].initialLayout = att[1].finalLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
  VkAttachmentReference color_ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
  VkAttachmentReference depth_ref{1, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
  VkSubpassDescription sub{};
  sub.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
  sub.colorAttachmentCount = 1;
  sub.pColorAttachments = &color_ref;
  sub.pDepthStencilAttachment = &depth_ref;
  // The colour goes to a transfer (readback) after the pass.
  VkSubpassDependency dep{};
  dep.srcSubpass = 0;
  dep.dstSubpass = VK_SUBPASS_EXTERNAL;
  dep.srcStageMask = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT;
  dep.dstStageMask = VK_PIPELINE_STAGE_TRANSFER_BIT;
  dep.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
  dep.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  auto info = vk_struct<VkRenderPassCreateInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO);
  info.attachmentCount = 2;
  info.pAttachments = att;
  info.subpassCount = 1;
  info.pSubpasses = &sub;
  info.dependencyCount = 1;
  info.pDependencies = &dep;
  EXG_VK_CHECK(vk.vkCreateRenderPass(device, &info, nullptr, &render_pass));
  return Status::ok_status();
}

Status VulkanHeadless::Impl::create_image(VkFormat format, VkImageUsageFlags usage, VkImageAspectFlags aspect, GpuImage& out) {
  auto info = vk_struct<VkImageCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO);
  info.imageType = VK_IMAGE_TYPE_2D;
  info.format = format;
  info.extent = {static_cast<uint32_t>(width), static_cast<uint32_t>(height), 1};
  info.mipLevels = 1;
  info.arrayLayers = 1;
  info.samples = VK_SAMPLE_COUNT_1_BIT;
  info.tiling = VK_IMAGE_TILING_OPTIMAL;
  info.usage = usage;
  info.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  EXG_VK_CHECK(vk.vkCreateImage(device, &info, nullptr, &out.image));
  VkMemoryRequirements req;
  vk.vkGetImageMemoryRequirements(device, out.image, &req);
  const int type = find_memory_type(ctx.memory, req.memoryTypeBits, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  if (type < 0) return headless_unsupported("no memory type for the target images");
  auto alloc = vk_struct<VkMemoryAllocateInfo>(VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO);
  alloc.allocationSize = req.size;
  alloc.memoryTypeIndex = static_cast<uint32_t>(type);
  EXG_VK_CHECK(vk.vkAllocateMemory(device, &alloc, nullptr, &out.memory));
  EXG_VK_CHECK(vk.vkBindImageMemory(device, out.image, out.memory, 0));
  auto vinfo = vk_struct<VkImageViewCreateInfo>(VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO);
  vinfo.image = out.image;
  vinfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vinfo.format = format;
  vinfo.subresourceRange = {aspect, 0, 1, 0, 1};
  EXG_VK_CHECK(vk.vkCreateImageView(device, &vinfo, nullptr, &out.view));
  return Status::ok_status();
}

void VulkanHeadless::Impl::destroy_image(GpuImage& img) {
  if (img.view != VK_NULL_HANDLE) vk.vkDestroyImageView(device, img.view, nullptr);
  if (img.image != VK_NULL_HANDLE) vk.vkDestroyImage(device, img.image, nullptr);
  if (img.memory != VK_NULL_HANDLE) vk.vkFreeMemory(device, img.memory, nullptr);
  img = GpuImage{};
}

void VulkanHeadless::Impl::destroy_target() {
  if (framebuffer != VK_NULL_HANDLE) vk.vkDestroyFramebuffer(device, framebuffer, nullptr);
  framebuffer = VK_NULL_HANDLE;
  destroy_image(color);
  destroy_image(depth);
  destroy_buffer(ctx, staging);
  destroy_buffer(ctx, readback);
  width = height = 0;
}

Status VulkanHeadless::Impl::ensure_target(int w, int h) {
  if (w == width && h == height) return Status::ok_status();
  const bool dynamic = desc.dynamic_rendering;
  vk.vkDeviceWaitIdle(device);
  destroy_target();
  width = w;
  height = h;
  const VkDeviceSize pixels = static_cast<VkDeviceSize>(w) * static_cast<VkDeviceSize>(h);
  EXG_RETURN_IF_ERROR(create_image(desc.color_format,
                                   VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                   VK_IMAGE_ASPECT_COLOR_BIT, color));
  EXG_RETURN_IF_ERROR(create_image(desc.depth_format, VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                                   VK_IMAGE_ASPECT_DEPTH_BIT, depth));
  const VkImageView views[2] = {color.view, depth.view};
  if (!dynamic) {
    auto fb = vk_struct<VkFramebufferCreateInfo>(VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO);
    fb.renderPass = render_pass;
    fb.attachmentCount = 2;
    fb.pAttachments = views;
    fb.width = static_cast<uint32_t>(w);
    fb.height = static_cast<uint32_t>(h);
    fb.layers = 1;
    EXG_VK_CHECK(vk.vkCreateFramebuffer(device, &fb, nullptr, &framebuffer));
  }
  // Colour (4 bytes a pixel) then depth (4 bytes a pixel) uploads; a separate readback.
  EXG_RETURN_IF_ERROR(create_buffer(ctx, pixels * 8, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::upload, staging));
  EXG_RETURN_IF_ERROR(create_buffer(ctx, pixels * 4, VK_BUFFER_USAGE_TRANSFER_DST_BIT, MemoryUse::upload, readback));
  return Status::ok_status();
}

}  // namespace exg
