// The headless host: instance, device, offscreen target, one frame per render().
#include "render/vulkan/headless.h"

#include <chrono>
#include <cstring>

#include "render/vulkan/vk_api.h"
#include "render/vulkan/vk_buffer.h"

namespace exg {
namespace {

Status unsupported(const std::string& m) { return make_error(StatusCode::unsupported, "vulkan headless", m); }
Status invalid(const std::string& m) { return make_error(StatusCode::invalid_argument, "vulkan headless", m); }

#define EXG_VK_CHECK(call)                                        \
  do {                                                            \
    const VkResult exg_r_ = (call);                               \
    if (exg_r_ != VK_SUCCESS) return vk_error(#call, exg_r_);     \
  } while (0)

struct GpuImage {
  VkImage image = VK_NULL_HANDLE;
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkImageView view = VK_NULL_HANDLE;
};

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

Status VulkanHeadless::Impl::create_device() {
  if (const char* missing = vk.load_global(desc.get_instance_proc_addr))
    return unsupported(std::string("no Vulkan loader: ") + missing + " missing");
  auto app = vk_struct<VkApplicationInfo>(VK_STRUCTURE_TYPE_APPLICATION_INFO);
  app.pApplicationName = "excellgen";
  app.apiVersion = desc.dynamic_rendering ? VK_API_VERSION_1_3 : VK_API_VERSION_1_0;
  auto info = vk_struct<VkInstanceCreateInfo>(VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO);
  info.pApplicationInfo = &app;
  VkResult r = vk.vkCreateInstance(&info, nullptr, &instance);
  if (r != VK_SUCCESS) return unsupported(std::string("no Vulkan driver: vkCreateInstance gave ") + vk_result_name(r));
  if (const char* missing = vk.load_instance(instance)) return unsupported(std::string("no Vulkan instance function ") + missing);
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
    return unsupported(desc.dynamic_rendering ? "no Vulkan 1.3 device with a graphics and compute queue"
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
  if (r != VK_SUCCESS) return unsupported(std::string("no Vulkan device: vkCreateDevice gave ") + vk_result_name(r));
  if (const char* missing = vk.load_device(device)) return unsupported(std::string("no Vulkan device function ") + missing);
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
  if (type < 0) return unsupported("no memory type for the target images");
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

namespace {

void image_barrier(const VkApi& vk, VkCommandBuffer cmd, VkImage image, VkImageAspectFlags aspect, VkImageLayout from,
                   VkImageLayout to, VkAccessFlags src_access, VkAccessFlags dst_access, VkPipelineStageFlags src_stage,
                   VkPipelineStageFlags dst_stage) {
  auto b = vk_struct<VkImageMemoryBarrier>(VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER);
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {aspect, 0, 1, 0, 1};
  vk.vkCmdPipelineBarrier(cmd, src_stage, dst_stage, 0, 0, nullptr, 0, nullptr, 1, &b);
}

}  // namespace

Status VulkanHeadless::Impl::record_frame(const SplatView& view, const HeadlessFrame& frame) {
  const VkDeviceSize pixels = static_cast<VkDeviceSize>(width) * static_cast<VkDeviceSize>(height);
  const VkExtent3D extent{static_cast<uint32_t>(width), static_cast<uint32_t>(height), 1};
  // Initial colour and depth: a clear or the caller's pixels.
  image_barrier(vk, cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
                VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  image_barrier(vk, cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 0,
                VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  auto* stage = static_cast<uint8_t*>(staging.mapped);
  if (frame.color != nullptr) {
    std::memcpy(stage, frame.color, pixels * 4);
    VkBufferImageCopy copy{0, 0, 0, {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1}, {0, 0, 0}, extent};
    vk.vkCmdCopyBufferToImage(cmd, staging.buffer, color.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
  } else {
    VkClearColorValue c;
    std::memcpy(c.float32, frame.clear_color, sizeof c.float32);
    const VkImageSubresourceRange range{VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    vk.vkCmdClearColorImage(cmd, color.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &c, 1, &range);
  }
  if (frame.depth != nullptr) {
    std::memcpy(stage + pixels * 4, frame.depth, pixels * 4);
    VkBufferImageCopy copy{pixels * 4, 0, 0, {VK_IMAGE_ASPECT_DEPTH_BIT, 0, 0, 1}, {0, 0, 0}, extent};
    vk.vkCmdCopyBufferToImage(cmd, staging.buffer, depth.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
  } else {
    const VkClearDepthStencilValue d{frame.clear_depth, 0};
    const VkImageSubresourceRange range{VK_IMAGE_ASPECT_DEPTH_BIT, 0, 1, 0, 1};
    vk.vkCmdClearDepthStencilImage(cmd, depth.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &d, 1, &range);
  }
  image_barrier(vk, cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
                VK_ACCESS_COLOR_ATTACHMENT_READ_BIT | VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT);
  image_barrier(vk, cmd, depth.image, VK_IMAGE_ASPECT_DEPTH_BIT, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL, VK_ACCESS_TRANSFER_WRITE_BIT,
                VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT,
                VK_PIPELINE_STAGE_TRANSFER_BIT,
                VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT);

  if (queries != VK_NULL_HANDLE) {
    vk.vkCmdResetQueryPool(cmd, queries, 0, 3);
    vk.vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 0);
  }
  EXG_RETURN_IF_ERROR(renderer.record_preprocess(cmd, view));
  if (queries != VK_NULL_HANDLE) vk.vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 1);
  const VkRect2D area{{0, 0}, {extent.width, extent.height}};
  Status st;
  if (render_pass != VK_NULL_HANDLE) {
    auto rp = vk_struct<VkRenderPassBeginInfo>(VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO);
    rp.renderPass = render_pass;
    rp.framebuffer = framebuffer;
    rp.renderArea = area;
    vk.vkCmdBeginRenderPass(cmd, &rp, VK_SUBPASS_CONTENTS_INLINE);
    if (frame.opaque != nullptr) frame.opaque(frame.opaque_user, cmd);
    st = renderer.record_draw(cmd);
    vk.vkCmdEndRenderPass(cmd);  // leaves the colour in TRANSFER_SRC_OPTIMAL
  } else {
    auto color_att = vk_struct<VkRenderingAttachmentInfo>(VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO);
    color_att.imageView = color.view;
    color_att.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    color_att.loadOp = VK_ATTACHMENT_LOAD_OP_LOAD;
    color_att.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
    auto depth_att = color_att;
    depth_att.imageView = depth.view;
    depth_att.imageLayout = VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL;
    auto info = vk_struct<VkRenderingInfo>(VK_STRUCTURE_TYPE_RENDERING_INFO);
    info.renderArea = area;
    info.layerCount = 1;
    info.colorAttachmentCount = 1;
    info.pColorAttachments = &color_att;
    info.pDepthAttachment = &depth_att;
    vk.vkCmdBeginRendering(cmd, &info);
    if (frame.opaque != nullptr) frame.opaque(frame.opaque_user, cmd);
    st = renderer.record_draw(cmd);
    vk.vkCmdEndRendering(cmd);
    image_barrier(vk, cmd, color.image, VK_IMAGE_ASPECT_COLOR_BIT, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL,
                  VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT,
                  VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT);
  }
  if (!st.ok()) return st;
  if (queries != VK_NULL_HANDLE) vk.vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, queries, 2);
  if (frame.read_back) {
    VkBufferImageCopy copy{0, 0, 0, {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1}, {0, 0, 0}, extent};
    vk.vkCmdCopyImageToBuffer(cmd, color.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, readback.buffer, 1, &copy);
    auto b = vk_struct<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
    b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    b.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vk.vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &b, 0, nullptr, 0, nullptr);
  }
  return Status::ok_status();
}

VulkanHeadless::VulkanHeadless() = default;
VulkanHeadless::~VulkanHeadless() { destroy(); }

Status VulkanHeadless::create(const HeadlessDesc& desc) {
  destroy();
  impl_ = std::make_unique<Impl>();
  Impl& m = *impl_;
  m.desc = desc;
  Status st = m.create_device();
  if (st.ok() && !desc.dynamic_rendering) st = m.create_render_pass();
  if (st.ok()) {
    VulkanRendererDesc rd;
    rd.instance = m.instance;
    rd.physical_device = m.physical;
    rd.device = m.device;
    rd.queue_family = m.family;
    rd.get_instance_proc_addr = desc.get_instance_proc_addr;
    rd.color_format = desc.color_format;
    rd.depth_format = desc.depth_format;
    rd.render_pass = m.render_pass;
    rd.frames_in_flight = 1;  // render() waits for every frame
    rd.reverse_z = desc.reverse_z;
    rd.max_chunk_bytes = desc.max_chunk_bytes;
    rd.max_splats = desc.max_splats;
    rd.parallel = desc.parallel;
    st = m.renderer.create(rd);
  }
  if (!st.ok()) destroy();
  return st;
}

void VulkanHeadless::destroy() {
  if (!impl_) return;
  Impl& m = *impl_;
  if (m.device != VK_NULL_HANDLE) {
    m.vk.vkDeviceWaitIdle(m.device);
    m.renderer.destroy();
    m.destroy_target();
    if (m.render_pass != VK_NULL_HANDLE) m.vk.vkDestroyRenderPass(m.device, m.render_pass, nullptr);
    if (m.queries != VK_NULL_HANDLE) m.vk.vkDestroyQueryPool(m.device, m.queries, nullptr);
    if (m.fence != VK_NULL_HANDLE) m.vk.vkDestroyFence(m.device, m.fence, nullptr);
    if (m.pool != VK_NULL_HANDLE) m.vk.vkDestroyCommandPool(m.device, m.pool, nullptr);
    m.vk.vkDestroyDevice(m.device, nullptr);
  }
  if (m.instance != VK_NULL_HANDLE) m.vk.vkDestroyInstance(m.instance, nullptr);
  impl_.reset();
}

VulkanSplatRenderer& VulkanHeadless::renderer() {
  static VulkanSplatRenderer kNone;  // not created: every call reports it
  return impl_ ? impl_->renderer : kNone;
}

HeadlessHandles VulkanHeadless::handles() const {
  HeadlessHandles h;
  if (impl_) h = HeadlessHandles{impl_->instance, impl_->physical, impl_->device, impl_->family, impl_->render_pass};
  return h;
}

std::string VulkanHeadless::device_name() const { return impl_ ? impl_->name : std::string(); }

Status VulkanHeadless::render(const SplatView& view, const HeadlessFrame& frame, std::vector<uint8_t>* rgba,
                              HeadlessTimings* timings) {
  if (!impl_) return invalid("not created");
  Impl& m = *impl_;
  const Camera& cam = view.camera;
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384)
    return invalid("view size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " outside 1..16384");
  if (frame.depth != nullptr && m.desc.depth_format != VK_FORMAT_D32_SFLOAT)
    return invalid("a depth array needs depth_format D32_SFLOAT");
  if (frame.color != nullptr && m.desc.color_format != VK_FORMAT_R8G8B8A8_UNORM)
    return invalid("a colour array needs color_format R8G8B8A8_UNORM");
  if (rgba != nullptr && (!frame.read_back || m.desc.color_format != VK_FORMAT_R8G8B8A8_UNORM))
    return invalid("reading back pixels needs read_back and color_format R8G8B8A8_UNORM");
  EXG_RETURN_IF_ERROR(m.ensure_target(cam.width, cam.height));
  const auto t0 = std::chrono::steady_clock::now();
  const VkApi& vk = m.vk;
  EXG_VK_CHECK(vk.vkResetCommandBuffer(m.cmd, 0));
  auto begin = vk_struct<VkCommandBufferBeginInfo>(VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO);
  begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  EXG_VK_CHECK(vk.vkBeginCommandBuffer(m.cmd, &begin));
  const Status st = m.record_frame(view, frame);
  EXG_VK_CHECK(vk.vkEndCommandBuffer(m.cmd));
  if (!st.ok()) return st;  // the (incomplete) command buffer is never submitted
  auto submit = vk_struct<VkSubmitInfo>(VK_STRUCTURE_TYPE_SUBMIT_INFO);
  submit.commandBufferCount = 1;
  submit.pCommandBuffers = &m.cmd;
  EXG_VK_CHECK(vk.vkQueueSubmit(m.queue, 1, &submit, m.fence));
  EXG_VK_CHECK(vk.vkWaitForFences(m.device, 1, &m.fence, VK_TRUE, UINT64_MAX));
  EXG_VK_CHECK(vk.vkResetFences(m.device, 1, &m.fence));
  const auto t1 = std::chrono::steady_clock::now();
  if (rgba != nullptr) {
    const size_t bytes = static_cast<size_t>(cam.width) * static_cast<size_t>(cam.height) * 4;
    rgba->resize(bytes);
    std::memcpy(rgba->data(), m.readback.mapped, bytes);
  }
  if (timings != nullptr) {
    *timings = HeadlessTimings{};
    timings->frame_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    timings->stats = m.renderer.stats();
    timings->sort_ms = timings->stats.sort_ms;
    uint64_t ts[3] = {};
    if (m.queries != VK_NULL_HANDLE &&
        vk.vkGetQueryPoolResults(m.device, m.queries, 0, 3, sizeof ts, ts, sizeof(uint64_t),
                                 VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT) == VK_SUCCESS) {
      timings->gpu_timestamps = true;
      timings->preprocess_ms = static_cast<double>(ts[1] - ts[0]) * m.timestamp_ns * 1e-6;
      timings->draw_ms = static_cast<double>(ts[2] - ts[1]) * m.timestamp_ns * 1e-6;
    }
  }
  return Status::ok_status();
}

}  // namespace exg
