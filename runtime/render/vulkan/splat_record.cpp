// Per frame: the CPU depth sort into the frame's order buffer, descriptor
// updates, the compute preprocess and the instanced draw.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>

#include "render/vulkan/splat_renderer_impl.h"
#include "splat_bindings.h"

namespace exg {
namespace {

constexpr uint32_t kDepthChunks = 16;

constexpr int kMaxViewSide = 32768;  // the projected rectangle packs pixel coordinates in 16 bits

Status invalid(const std::string& m) { return make_error(StatusCode::invalid_argument, "vulkan renderer", m); }

bool finite_all(const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}

Status check_view(const SplatView& v) {
  const Camera& c = v.camera;
  if (c.width <= 0 || c.height <= 0 || c.width > kMaxViewSide || c.height > kMaxViewSide)
    return invalid("view size " + std::to_string(c.width) + "x" + std::to_string(c.height) + " outside 1.." +
                   std::to_string(kMaxViewSide));
  if (!(c.fx > 0.0f) || !(c.fy > 0.0f) || !std::isfinite(c.fx) || !std::isfinite(c.fy))
    return invalid("camera focal lengths must be finite and positive");
  if (!std::isfinite(c.cx) || !std::isfinite(c.cy) || !finite_all(c.R, 9) || !finite_all(c.t, 3))
    return invalid("camera principal point or pose is not finite");
  if (!(v.znear > 0.0f) || !(v.zfar > v.znear) || !std::isfinite(v.zfar)) return invalid("need 0 < znear < zfar");
  if (v.max_sh_degree < 0 || v.max_sh_degree > 3) return invalid("max_sh_degree outside 0..3");
  return Status::ok_status();
}

void write_storage(const VkApi& vk, VkDevice device, VkDescriptorSet set, uint32_t binding_a, VkBuffer a,
                   uint32_t binding_b, VkBuffer b) {
  VkDescriptorBufferInfo info[2] = {{a, 0, VK_WHOLE_SIZE}, {b, 0, VK_WHOLE_SIZE}};
  VkWriteDescriptorSet w[2] = {};
  for (int i = 0; i < 2; ++i) {
    w[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w[i].dstSet = set;
    w[i].dstBinding = i == 0 ? binding_a : binding_b;
    w[i].descriptorCount = 1;
    w[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w[i].pBufferInfo = &info[i];
  }
  vk.vkUpdateDescriptorSets(device, 2, w, 0, nullptr);
}

// view * model as 3x4 rows, and the camera centre in object space.
void compose(const Camera& cam, const SplatSet& set, shader::PreprocessPush& pc) {
  const float* m = set.model;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      float v = cam.R[r * 3] * m[c] + cam.R[r * 3 + 1] * m[4 + c] + cam.R[r * 3 + 2] * m[8 + c];
      if (c == 3) v = v + cam.t[r];
      pc.view_model[r * 4 + c] = v;
    }
  }
  float eye[3];
  cam.position(eye);
  const float* inv = set.inverse;
  for (int r = 0; r < 3; ++r) pc.campos_local[r] = inv[r * 4] * eye[0] + inv[r * 4 + 1] * eye[1] + inv[r * 4 + 2] * eye[2] + inv[r * 4 + 3];
  pc.campos_local[3] = 0;
}

}  // namespace

Status VulkanSplatRenderer::record_preprocess(VkCommandBuffer cmd, const SplatView& view) {
  if (!impl_) return invalid("renderer not created");
  if (cmd == VK_NULL_HANDLE) return invalid("command buffer is null");
  Impl& m = *impl_;
  m.preprocessed = false;
  EXG_RETURN_IF_ERROR(check_view(view));
  ++m.frame;
  m.current_slot = static_cast<uint32_t>(m.frame % m.desc.frames_in_flight);
  m.collect_garbage();
  if (m.layout_version != m.sets_version) EXG_RETURN_IF_ERROR(m.rebuild_layout());
  const Camera& cam = view.camera;
  const VkApi& vk = m.vk;
  FrameSlot& slot = m.slots[m.current_slot];

  // Sort (only when the camera pose, the sets or the levels drawn changed).
  const auto t0 = std::chrono::steady_clock::now();
  m.stats = SplatFrameStats{};
  const bool selection_changed = m.select_levels(view);
  const bool same = !selection_changed && m.order_sets_version == m.sets_version &&
                    std::memcmp(m.order_R, cam.R, sizeof m.order_R) == 0 &&
                    std::memcmp(m.order_t, cam.t, sizeof m.order_t) == 0;
  if (!same) {
    const float* p = m.world_positions.data();
    float* depth = m.depths.data();
    const uint32_t n = m.total;
    // Splats of levels not drawn (and of culled sets) fall behind the near plane.
    std::fill(depth, depth + n, -1.0f);
    for (const SplatSet& set : m.sets) {
      if (!set.visible) continue;
      const SplatLevel& level = set.levels[set.drawn_level];
      const uint32_t begin = level.base, count = level.count;
      // The reference's view-space z, same operations and order.
      m.desc.parallel.for_each(kDepthChunks, [&](uint32_t c) {
        const uint32_t end = begin + static_cast<uint32_t>(static_cast<uint64_t>(count) * (c + 1) / kDepthChunks);
        for (uint32_t i = begin + static_cast<uint32_t>(static_cast<uint64_t>(count) * c / kDepthChunks); i < end; ++i) {
          const float* q = p + 3 * static_cast<size_t>(i);
          depth[i] = cam.R[6] * q[0] + cam.R[7] * q[1] + cam.R[8] * q[2] + cam.t[2];
        }
      });
    }
    m.sorter.sort(depth, n, kNearZ, m.desc.parallel, m.order);
    m.order_sets_version = m.sets_version;
    std::memcpy(m.order_R, cam.R, sizeof m.order_R);
    std::memcpy(m.order_t, cam.t, sizeof m.order_t);
    ++m.order_version;
    m.stats.resorted = true;
  }
  // This slot's previous frame has completed (host contract): its buffer and
  // descriptor set can be rewritten.
  const VkDeviceSize order_bytes = static_cast<VkDeviceSize>(std::max<size_t>(m.order.size(), 1024)) * sizeof(uint32_t);
  if (slot.order.size < order_bytes) {
    destroy_buffer(m.ctx, slot.order);
    EXG_RETURN_IF_ERROR(create_buffer(m.ctx, order_bytes + order_bytes / 2, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                      MemoryUse::upload, slot.order));
    slot.order_version = ~0ull;
  }
  if (slot.order_version != m.order_version) {
    if (!m.order.empty()) std::memcpy(slot.order.mapped, m.order.data(), m.order.size() * sizeof(uint32_t));
    slot.order_version = m.order_version;
    slot.order_count = static_cast<uint32_t>(m.order.size());
  }
  m.stats.sort_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  for (const SplatSet& set : m.sets) m.stats.splats += set.levels[0].count;  // full detail, as added
  m.stats.sorted = slot.order_count;
  if (slot.bound_projected != m.projected.buffer || slot.bound_order != slot.order.buffer) {
    write_storage(vk, m.ctx.device, slot.draw_set, EXG_BIND_PROJECTED, m.projected.buffer, EXG_BIND_ORDER, slot.order.buffer);
    slot.bound_projected = m.projected.buffer;
    slot.bound_order = slot.order.buffer;
  }

  // Descriptor sets of every chunk for this slot.
  for (SplatSet& set : m.sets)
    for (SplatLevel& level : set.levels)
    for (SplatChunk& c : level.chunks) {
      if (c.pool == VK_NULL_HANDLE) {
        VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 2 * kMaxFramesInFlight};
        auto info = vk_struct<VkDescriptorPoolCreateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO);
        info.maxSets = kMaxFramesInFlight;
        info.poolSizeCount = 1;
        info.pPoolSizes = &size;
        VkResult r = vk.vkCreateDescriptorPool(m.ctx.device, &info, m.ctx.allocator, &c.pool);
        if (r != VK_SUCCESS) return vk_error("vkCreateDescriptorPool", r);
        VkDescriptorSetLayout layouts[kMaxFramesInFlight];
        std::fill(layouts, layouts + kMaxFramesInFlight, m.compute_layout);
        auto alloc = vk_struct<VkDescriptorSetAllocateInfo>(VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO);
        alloc.descriptorPool = c.pool;
        alloc.descriptorSetCount = m.desc.frames_in_flight;
        alloc.pSetLayouts = layouts;
        r = vk.vkAllocateDescriptorSets(m.ctx.device, &alloc, c.sets);
        if (r != VK_SUCCESS) return vk_error("vkAllocateDescriptorSets", r);
      }
      if (c.bound_projected[m.current_slot] != m.projected.buffer) {
        write_storage(vk, m.ctx.device, c.sets[m.current_slot], EXG_BIND_SPLATS, c.data.buffer, EXG_BIND_PROJECTED,
                      m.projected.buffer);
        c.bound_projected[m.current_slot] = m.projected.buffer;
      }
    }

  m.record_staged_copies(cmd);
  // Earlier frames' vertex shaders may still read the projected buffer (WAR).
  auto barrier = vk_struct<VkMemoryBarrier>(VK_STRUCTURE_TYPE_MEMORY_BARRIER);
  vk.vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_VERTEX_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &barrier, 0,
                          nullptr, 0, nullptr);
  shader::PreprocessPush pc{};
  pc.focal[0] = cam.fx;
  pc.focal[1] = cam.fy;
  pc.focal[2] = cam.cx;
  pc.focal[3] = cam.cy;
  pc.lim[0] = 1.3f * cam.tan_half_fov_x();
  pc.lim[1] = 1.3f * cam.tan_half_fov_y();
  pc.width = static_cast<uint32_t>(cam.width);
  pc.height = static_cast<uint32_t>(cam.height);
  pc.znear = view.znear;
  pc.zfar = view.zfar;
  vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, m.compute_pipeline);
  for (const SplatSet& set : m.sets) {
    if (!set.visible) continue;  // nothing of it is in the order
    const SplatLevel& level = set.levels[set.drawn_level];
    compose(cam, set, pc);
    pc.sh_degree = static_cast<uint32_t>(std::min(set.sh_degree, view.max_sh_degree));
    pc.stride = set.stride;
    pc.flags = (m.desc.reverse_z ? EXG_FLAG_REVERSE_Z : 0u) | (set.antialiased ? EXG_FLAG_ANTIALIASED : 0u);
    for (const SplatChunk& c : level.chunks) {
      pc.base = level.base + c.first;
      pc.count = c.count;
      vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, m.compute_pipeline_layout, 0, 1, &c.sets[m.current_slot],
                                 0, nullptr);
      vk.vkCmdPushConstants(cmd, m.compute_pipeline_layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof pc, &pc);
      vk.vkCmdDispatch(cmd, (c.count + EXG_PREPROCESS_LOCAL_SIZE - 1) / EXG_PREPROCESS_LOCAL_SIZE, 1, 1);
      ++m.stats.chunks;
    }
  }
  // The timestamps record_draw writes between its pieces (queries must be reset
  // outside a render pass).
  if (m.piece_queries != VK_NULL_HANDLE)
    vk.vkCmdResetQueryPool(cmd, m.piece_queries, m.current_slot * kMaxDrawPieces, kMaxDrawPieces);
  barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  vk.vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_VERTEX_SHADER_BIT, 0, 1, &barrier, 0,
                          nullptr, 0, nullptr);
  m.view = view;
  m.preprocessed = true;
  return Status::ok_status();
}

Status VulkanSplatRenderer::record_draw(VkCommandBuffer cmd) {
  if (!impl_) return invalid("renderer not created");
  if (cmd == VK_NULL_HANDLE) return invalid("command buffer is null");
  Impl& m = *impl_;
  if (!m.preprocessed) return invalid("record_draw without a successful record_preprocess for this frame");
  m.preprocessed = false;
  const FrameSlot& slot = m.slots[m.current_slot];
  if (slot.order_count == 0) return Status::ok_status();
  const VkApi& vk = m.vk;
  const Camera& cam = m.view.camera;
  const VkViewport viewport{0, 0, static_cast<float>(cam.width), static_cast<float>(cam.height), 0, 1};
  const VkRect2D scissor{{0, 0}, {static_cast<uint32_t>(cam.width), static_cast<uint32_t>(cam.height)}};
  vk.vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, m.draw_pipeline);
  vk.vkCmdSetViewport(cmd, 0, 1, &viewport);
  vk.vkCmdSetScissor(cmd, 0, 1, &scissor);
  vk.vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, m.draw_pipeline_layout, 0, 1, &slot.draw_set, 0, nullptr);
  const shader::DrawPush pc{{2.0f / static_cast<float>(cam.width), 2.0f / static_cast<float>(cam.height)}, slot.order_count, 0};
  vk.vkCmdPushConstants(cmd, m.draw_pipeline_layout, VK_SHADER_STAGE_VERTEX_BIT, 0, sizeof pc, &pc);
  // One triangle a splat, EXG_SPLATS_PER_INSTANCE splats an instance (splat.vert),
  // in pieces of whole instances with a timestamp between two (see splats_per_draw).
  const uint32_t instances = (slot.order_count + EXG_SPLATS_PER_INSTANCE - 1) / EXG_SPLATS_PER_INSTANCE;
  const uint32_t per_piece = std::max(m.splats_per_draw / EXG_SPLATS_PER_INSTANCE,
                                      (instances + kMaxDrawPieces - 1) / kMaxDrawPieces);
  uint32_t piece = 0;
  for (uint32_t first = 0; first < instances; first += per_piece, ++piece) {
    if (piece > 0 && m.piece_queries != VK_NULL_HANDLE)
      vk.vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, m.piece_queries,
                             m.current_slot * kMaxDrawPieces + piece - 1);
    vk.vkCmdDraw(cmd, 3 * EXG_SPLATS_PER_INSTANCE, std::min(per_piece, instances - first), 0, first);
  }
  m.stats.draw_calls = piece;
  return Status::ok_status();
}

}  // namespace exg
