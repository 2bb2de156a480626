// The headless host: one frame per render() (initial colour and depth, the
// renderer's passes, readback, timings).
#include "reference/headless/headless.h"

#include <chrono>
#include <cstring>

#include "reference/headless/headless_impl.h"

namespace exg {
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
    rd.splats_per_draw = desc.splats_per_draw;
    rd.staged_upload = desc.staged_upload;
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
  if (!impl_) return headless_invalid("not created");
  Impl& m = *impl_;
  const Camera& cam = view.camera;
  if (cam.width <= 0 || cam.height <= 0 || cam.width > 16384 || cam.height > 16384)
    return headless_invalid("view size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) + " outside 1..16384");
  if (frame.depth != nullptr && m.desc.depth_format != VK_FORMAT_D32_SFLOAT)
    return headless_invalid("a depth array needs depth_format D32_SFLOAT");
  if (frame.color != nullptr && m.desc.color_format != VK_FORMAT_R8G8B8A8_UNORM)
    return headless_invalid("a colour array needs color_format R8G8B8A8_UNORM");
  if (rgba != nullptr && (!frame.read_back || m.desc.color_format != VK_FORMAT_R8G8B8A8_UNORM))
    return headless_invalid("reading back pixels needs read_back and color_format R8G8B8A8_UNORM");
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
