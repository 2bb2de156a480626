// VulkanSplatRenderer: device checks, sets, the per-frame sort and recording.
#include "render/vulkan/splat_renderer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "render/vulkan/splat_renderer_impl.h"
#include "splat_bindings.h"

namespace exg {
namespace {

constexpr uint32_t kMinCapacity = 1024;

Status invalid(const std::string& m) { return make_error(StatusCode::invalid_argument, "vulkan renderer", m); }

}  // namespace

uint64_t VulkanSplatRenderer::Impl::chunk_limit(uint32_t stride_floats) const {
  const uint64_t by_bytes = max_chunk_bytes / (static_cast<uint64_t>(stride_floats) * sizeof(float));
  const uint64_t by_groups = static_cast<uint64_t>(limits.maxComputeWorkGroupCount[0]) * EXG_PREPROCESS_LOCAL_SIZE;
  return std::max<uint64_t>(1, std::min(by_bytes, by_groups));
}

uint64_t VulkanSplatRenderer::Impl::max_total_splats_limit() const {
  return max_splats;
}

void VulkanSplatRenderer::Impl::retire(GpuBuffer& b, VkDescriptorPool pool) {
  if (b.buffer == VK_NULL_HANDLE && pool == VK_NULL_HANDLE) return;
  retired.push_back(Retired{frame, b, pool});
  b = GpuBuffer{};
}

void VulkanSplatRenderer::Impl::collect_garbage() {
  // Frames up to frame - frames_in_flight have completed (the host's contract).
  auto done = [&](const Retired& r) { return r.last_frame + desc.frames_in_flight <= frame; };
  for (Retired& r : retired)
    if (done(r)) {
      destroy_buffer(ctx, r.buffer);
      if (r.pool != VK_NULL_HANDLE) vk.vkDestroyDescriptorPool(ctx.device, r.pool, ctx.allocator);
    }
  retired.erase(std::remove_if(retired.begin(), retired.end(), done), retired.end());
}

void VulkanSplatRenderer::Impl::release_set(SplatSet& set) {
  for (SplatLevel& l : set.levels) {
    for (SplatChunk& c : l.chunks) {
      retire(c.data, c.pool);
      retire(c.staging, VK_NULL_HANDLE);
    }
    l.chunks.clear();
  }
}

void VulkanSplatRenderer::Impl::record_staged_copies(VkCommandBuffer cmd) {
  bool copied = false;
  for (SplatSet& set : sets)
    for (SplatLevel& l : set.levels)
      for (SplatChunk& c : l.chunks) {
        if (c.staging.buffer == VK_NULL_HANDLE) continue;
        const VkBufferCopy region{0, 0, c.staging.size};
        vk.vkCmdCopyBuffer(cmd, c.staging.buffer, c.data.buffer, 1, &region);
        retire(c.staging, VK_NULL_HANDLE);  // freed once this frame has completed
        copied = true;
      }
  if (!copied) return;
  auto barrier = vk_struct<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
  barrier.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  vk.vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &barrier, 0,
                          nullptr, 0, nullptr);
}

// Flat world positions in projected-buffer order and a projected buffer that fits.
Status VulkanSplatRenderer::Impl::rebuild_layout() {
  total = 0;
  for (SplatSet& s : sets)
    for (SplatLevel& l : s.levels) {
      l.base = total;
      total += l.count;
    }
  world_positions.resize(static_cast<size_t>(total) * 3);
  for (const SplatSet& s : sets) {
    const float* m = s.model;
    for (const SplatLevel& l : s.levels) {
      float* out = &world_positions[static_cast<size_t>(l.base) * 3];
      for (uint32_t i = 0; i < l.count; ++i) {
        const float* p = &l.positions[3 * static_cast<size_t>(i)];
        for (int r = 0; r < 3; ++r) out[3 * i + r] = m[r * 4] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
      }
    }
  }
  depths.resize(total);
  const VkDeviceSize need = static_cast<VkDeviceSize>(std::max(total, kMinCapacity)) * EXG_PROJECTED_BYTES;
  if (projected.size < need) {
    retire(projected, VK_NULL_HANDLE);
    const VkDeviceSize grown = std::min<VkDeviceSize>(std::max(need, need / 2 * 3), max_buffer_bytes);
    EXG_RETURN_IF_ERROR(create_buffer(ctx, std::max(need, grown), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::device, projected));
  }
  layout_version = sets_version;
  return Status::ok_status();
}

float splat_depth_value(float z, float znear, float zfar, bool reverse_z) {
  float d = zfar * (z - znear) / (z * (zfar - znear));
  if (reverse_z) d = 1.0f - d;
  return std::min(1.0f, std::max(0.0f, d));
}

VulkanSplatRenderer::VulkanSplatRenderer() = default;
VulkanSplatRenderer::~VulkanSplatRenderer() { destroy(); }
bool VulkanSplatRenderer::created() const { return impl_ != nullptr; }

Status VulkanSplatRenderer::create(const VulkanRendererDesc& d) {
  destroy();
  if (d.instance == VK_NULL_HANDLE || d.physical_device == VK_NULL_HANDLE || d.device == VK_NULL_HANDLE)
    return invalid("instance, physical device and device are required");
  if (d.frames_in_flight < 1 || d.frames_in_flight > kMaxFramesInFlight)
    return invalid("frames_in_flight " + std::to_string(d.frames_in_flight) + " outside 1.." + std::to_string(kMaxFramesInFlight));
  if (d.color_format == VK_FORMAT_UNDEFINED) return invalid("color_format is required");
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  m.desc = d;
  VkApi& vk = m.vk;
  vk.get_instance_proc_addr = d.get_instance_proc_addr;
  if (d.get_instance_proc_addr == nullptr) return invalid("get_instance_proc_addr is required");
  if (const char* missing = vk.load_instance(d.instance))
    return make_error(StatusCode::unsupported, "vulkan renderer", std::string("instance function missing: ") + missing);
  if (const char* missing = vk.load_device(d.device))
    return make_error(StatusCode::unsupported, "vulkan renderer", std::string("device function missing: ") + missing);

  VkPhysicalDeviceProperties props;
  vk.vkGetPhysicalDeviceProperties(d.physical_device, &props);
  m.limits = props.limits;
  uint32_t families = 0;
  vk.vkGetPhysicalDeviceQueueFamilyProperties(d.physical_device, &families, nullptr);
  std::vector<VkQueueFamilyProperties> fam(families);
  vk.vkGetPhysicalDeviceQueueFamilyProperties(d.physical_device, &families, fam.data());
  const VkQueueFlags need = VK_QUEUE_GRAPHICS_BIT | VK_QUEUE_COMPUTE_BIT;
  if (d.queue_family >= families || (fam[d.queue_family].queueFlags & need) != need)
    return make_error(StatusCode::unsupported, "vulkan renderer",
                      "queue family " + std::to_string(d.queue_family) + " does not support graphics and compute");
  VkFormatProperties fp;
  vk.vkGetPhysicalDeviceFormatProperties(d.physical_device, d.color_format, &fp);
  if ((fp.optimalTilingFeatures & VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT) == 0)
    return make_error(StatusCode::unsupported, "vulkan renderer",
                      "color format " + std::to_string(d.color_format) + " does not support blended color attachments");
  if (d.depth_format != VK_FORMAT_UNDEFINED) {
    vk.vkGetPhysicalDeviceFormatProperties(d.physical_device, d.depth_format, &fp);
    if ((fp.optimalTilingFeatures & VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT) == 0)
      return make_error(StatusCode::unsupported, "vulkan renderer",
                        "depth format " + std::to_string(d.depth_format) + " is not a depth attachment format");
  }
  if (d.render_pass == VK_NULL_HANDLE && vk.vkCmdBeginRendering == nullptr)
    return make_error(StatusCode::unsupported, "vulkan renderer",
                      "no render_pass given and the device has no dynamic rendering (Vulkan 1.3 or VK_KHR_dynamic_rendering)");

  m.ctx.api = &m.vk;
  m.ctx.device = d.device;
  m.ctx.allocator = d.allocator;
  vk.vkGetPhysicalDeviceMemoryProperties(d.physical_device, &m.ctx.memory);
  m.max_buffer_bytes = props.limits.maxStorageBufferRange;
  if (m.max_buffer_bytes < static_cast<uint64_t>(kMinCapacity) * EXG_PROJECTED_BYTES)
    return make_error(StatusCode::unsupported, "vulkan renderer",
                      "maxStorageBufferRange " + std::to_string(m.max_buffer_bytes) + " is too small");
  m.max_chunk_bytes = d.max_chunk_bytes != 0 ? std::min<uint64_t>(m.max_buffer_bytes, d.max_chunk_bytes) : m.max_buffer_bytes;
  m.max_chunk_bytes = std::max<uint64_t>(m.max_chunk_bytes, 64 * sizeof(float));  // one splat at SH3 fits
  const uint64_t device_splats = std::min<uint64_t>(m.max_buffer_bytes / EXG_PROJECTED_BYTES, 0x7fffffffull);
  m.max_splats = d.max_splats != 0 ? std::min(device_splats, d.max_splats) : device_splats;
  const bool cpu = props.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
  m.splats_per_draw = d.splats_per_draw != 0 ? d.splats_per_draw : cpu ? kCpuSplatsPerDraw : UINT32_MAX;
  m.splats_per_draw = std::max<uint32_t>(m.splats_per_draw, EXG_SPLATS_PER_INSTANCE);
  const bool timestamps = fam[d.queue_family].timestampValidBits > 0;
  const VkMemoryPropertyFlags direct =
      VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  m.staged_upload = d.staged_upload || find_memory_type(m.ctx.memory, ~0u, direct, direct) < 0;
  impl_ = std::move(impl);
  Status st = impl_->create_pipelines();
  if (st.ok() && timestamps && impl_->splats_per_draw != UINT32_MAX) {
    auto qi = vk_struct<VkQueryPoolCreateInfo>(VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO);
    qi.queryType = VK_QUERY_TYPE_TIMESTAMP;
    qi.queryCount = kMaxDrawPieces * kMaxFramesInFlight;
    const VkResult r = vk.vkCreateQueryPool(d.device, &qi, d.allocator, &impl_->piece_queries);
    if (r != VK_SUCCESS) st = vk_error("vkCreateQueryPool", r);
  }
  if (!st.ok()) {
    destroy();
    return st;
  }
  return Status::ok_status();
}

void VulkanSplatRenderer::destroy() {
  if (!impl_) return;
  Impl& m = *impl_;
  // Frames in flight may still read the buffers.
  m.vk.vkDeviceWaitIdle(m.ctx.device);
  for (SplatSet& s : m.sets) m.release_set(s);
  m.sets.clear();
  m.retire(m.projected, VK_NULL_HANDLE);
  for (FrameSlot& s : m.slots) m.retire(s.order, VK_NULL_HANDLE);
  m.frame += kMaxFramesInFlight;  // the device is idle: everything can go
  m.collect_garbage();
  m.destroy_pipelines();
  if (m.piece_queries != VK_NULL_HANDLE) m.vk.vkDestroyQueryPool(m.ctx.device, m.piece_queries, m.ctx.allocator);
  impl_.reset();
}

Status VulkanSplatRenderer::add_set(const GaussianScene& scene, const SplatSetDesc& desc, SplatSetId* out) {
  if (out != nullptr) *out = kInvalidSplatSet;
  if (!impl_) return invalid("renderer not created");
  SplatSet set;
  EXG_RETURN_IF_ERROR(impl_->upload_set(scene, desc, set));
  set.id = impl_->next_id++;
  impl_->total += set.count();
  impl_->sets.push_back(std::move(set));
  ++impl_->sets_version;
  if (out != nullptr) *out = impl_->sets.back().id;
  return Status::ok_status();
}

static SplatSet* find_set(VulkanSplatRenderer::Impl& m, SplatSetId id) {
  for (SplatSet& s : m.sets)
    if (s.id == id && id != kInvalidSplatSet) return &s;
  return nullptr;
}

Status VulkanSplatRenderer::remove_set(SplatSetId id) {
  if (!impl_) return invalid("renderer not created");
  SplatSet* s = find_set(*impl_, id);
  if (s == nullptr) return invalid("no splat set " + std::to_string(id));
  impl_->release_set(*s);
  impl_->total -= s->count();
  impl_->sets.erase(impl_->sets.begin() + (s - impl_->sets.data()));
  ++impl_->sets_version;
  return Status::ok_status();
}

Status VulkanSplatRenderer::set_placement(SplatSetId id, const float* placement) {
  if (!impl_) return invalid("renderer not created");
  SplatSet* s = find_set(*impl_, id);
  if (s == nullptr) return invalid("no splat set " + std::to_string(id));
  static const float kIdentity[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  const char* reason = "";
  float model[12], inverse[12];
  if (!parse_placement(placement != nullptr ? placement : kIdentity, model, inverse, &reason)) return invalid(reason);
  std::memcpy(s->model, model, sizeof model);
  std::memcpy(s->inverse, inverse, sizeof inverse);
  ++impl_->sets_version;
  return Status::ok_status();
}

Status VulkanSplatRenderer::replace_set(SplatSetId id, const GaussianScene& scene, const SplatSetDesc& desc) {
  if (!impl_) return invalid("renderer not created");
  SplatSet* s = find_set(*impl_, id);
  if (s == nullptr) return invalid("no splat set " + std::to_string(id));
  SplatSet fresh;
  // The old set's splats do not count against the limit it replaces.
  const uint32_t old_count = s->count();
  impl_->total -= old_count;
  const Status st = impl_->upload_set(scene, desc, fresh);
  impl_->total += st.ok() ? fresh.count() : old_count;
  if (!st.ok()) return st;
  fresh.id = id;
  impl_->release_set(*s);
  *s = std::move(fresh);
  ++impl_->sets_version;
  return Status::ok_status();
}

void VulkanSplatRenderer::invalidate_order() {
  if (impl_) impl_->order_sets_version = 0;
}

uint32_t VulkanSplatRenderer::set_count() const { return impl_ ? static_cast<uint32_t>(impl_->sets.size()) : 0; }
const SplatFrameStats& VulkanSplatRenderer::stats() const {
  static const SplatFrameStats kNone{};
  return impl_ ? impl_->stats : kNone;
}
uint64_t VulkanSplatRenderer::max_chunk_splats(int sh_degree) const {
  if (!impl_ || sh_degree < 0 || sh_degree > 3) return 0;
  return impl_->chunk_limit(static_cast<uint32_t>(EXG_SPLAT_HEADER_FLOATS + 3 * sh_coeff_count(sh_degree)));
}
uint64_t VulkanSplatRenderer::max_total_splats() const { return impl_ ? impl_->max_total_splats_limit() : 0; }

}  // namespace exg
