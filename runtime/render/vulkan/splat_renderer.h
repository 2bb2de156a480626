// Gaussian-splat renderer that lives inside a host's Vulkan device: the host
// passes its instance, physical device, device, queue family, loader entry point
// and attachment formats; the renderer records into the host's command buffers
// and never submits, presents or owns a queue.
//
// Per frame, in the host's command buffer:
//   record_preprocess(cmd, view)  outside a render pass: the CPU sorts every
//       visible splat of all sets together by view depth (only when the view or
//       the sets changed) into a host-visible index buffer, then a compute
//       dispatch per chunk projects the splats (reference semantics, SH colour).
//   record_draw(cmd)              inside the host's render pass / dynamic
//       rendering: an instanced draw of one triangle around each splat's
//       ellipse, back to front, premultiplied (ONE, ONE_MINUS_SRC_ALPHA),
//       depth-tested against the host's depth buffer without depth writes. On
//       CPU devices the draw is cut into pieces with a timestamp between them
//       (see splats_per_draw).
// Why the sort is on the CPU: the renderer may not submit, so a GPU sort would
// need either a GPU radix sort (those assuming 32-wide subgroups break on
// lavapipe's 8) or a frame of latency; the depth of a splat is one dot product
// on positions the CPU already has, and a radix sort of 260k keys takes a few ms.
//
// Frames in flight: the renderer keeps `frames_in_flight` copies of what the
// CPU writes (the order buffer) and uses them round robin, one per
// record_preprocess. The host must have waited for the submission that
// contained the record_preprocess `frames_in_flight` calls earlier (the usual
// per-frame fence) before calling it again. Removed sets are freed only after
// that many frames; destroy() waits for the device to go idle.
// All commands must go to queues of the family given at create.
//
// Memory: set data (58 floats a splat at SH3: position, opacity, 3D covariance,
// SH) is written once at add_set. Where the device has host-visible coherent
// device-local memory (lavapipe's only type; integrated and ReBAR GPUs) it is
// written there in place. Elsewhere (discrete GPUs without ReBAR) it is written
// to a staging buffer and copied into device-local memory by the next
// record_preprocess (a transfer, then a barrier before the compute pass); the
// staging buffer is freed frames_in_flight frames later. The per-frame index
// buffers are host-visible (4 bytes a splat, rewritten on a re-sort); the
// projected records (64 bytes a splat) are device-local.
#pragma once

#include <vulkan/vulkan_core.h>

#include <cstdint>
#include <memory>

#include "core/parallel.h"
#include "core/status.h"
#include "lod/merge_levels.h"
#include "render/camera.h"
#include "scene/gaussian_scene.h"

namespace exg {

struct VulkanRendererDesc {
  VkInstance instance = VK_NULL_HANDLE;
  VkPhysicalDevice physical_device = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  uint32_t queue_family = 0;  // needs graphics and compute
  PFN_vkGetInstanceProcAddr get_instance_proc_addr = nullptr;
  const VkAllocationCallbacks* allocator = nullptr;
  VkFormat color_format = VK_FORMAT_UNDEFINED;  // must support blending
  VkFormat depth_format = VK_FORMAT_UNDEFINED;  // UNDEFINED: no depth test
  // The host's render pass the draw is recorded in; VK_NULL_HANDLE: dynamic
  // rendering (Vulkan 1.3 or VK_KHR_dynamic_rendering enabled by the host).
  VkRenderPass render_pass = VK_NULL_HANDLE;
  uint32_t subpass = 0;
  uint32_t frames_in_flight = 2;  // 1..4
  bool reverse_z = false;         // host depth: 1 near, 0 far, compare GREATER_OR_EQUAL
  // Largest input buffer (one chunk of a set), in bytes; 0: the device's
  // maxStorageBufferRange. Larger sets are split into chunks (tests lower it).
  uint64_t max_chunk_bytes = 0;
  // Most splats of all sets together (one sort, one projected buffer of 64 bytes
  // a splat); 0 or more than maxStorageBufferRange allows: that limit. Beyond it
  // add_set refuses with an error.
  uint64_t max_splats = 0;
  // Splats one draw call covers at most (the order is the same either way, and
  // so is the image). 0: 16384 on CPU devices, unlimited on others. lavapipe
  // bins a whole render pass before its rasterizer threads start, unless a
  // timestamp flushes the binned part: with a timestamp between pieces the
  // rasterizer works on one piece while the next is binned (the plant: 145 ->
  // 131 ms a frame at 1280x720 on 2 cores). The timestamps go to a query pool of
  // the renderer's own, reset in record_preprocess and never read; without
  // timestamp support on the queue family the pieces are drawn back to back.
  uint32_t splats_per_draw = 0;
  // Set data through a staging copy even where upload memory is device-local
  // (tests of the discrete-GPU path; automatic where no such memory exists).
  bool staged_upload = false;
  Parallel parallel;  // the CPU sort's worker hook
};

// How a set is placed: row-major 4x4 object -> world matrix (last row 0 0 0 1,
// invertible linear part); null = the splats are already in world space.
// SH are evaluated in object space, which is exact for rotations and uniform scales.
struct SplatSetDesc {
  const float* placement = nullptr;
  bool antialiased = false;  // Mip-splatting captures: opacity times the 2D filter's factor
  // Levels of detail (lod/merge_levels.h): up to lod_levels coarser levels with
  // cells of lod_cell * 2^k in object space (a generated set: its fine voxel);
  // 0: full detail only.
  float lod_cell = 0;
  int lod_levels = 3;
  // The lod_pixels the levels are merged for (the screen dilation's coverage
  // where each is drawn); views using another lod_pixels still work, a little
  // less faithfully.
  float lod_pixels = kSuggestedLodPixels;
  // The coarser levels built ahead (build_lod_levels of this scene with the
  // fields above); null: built while adding.
  const std::vector<LodLevel>* levels = nullptr;
};

using SplatSetId = uint32_t;
constexpr SplatSetId kInvalidSplatSet = 0;

struct SplatView {
  Camera camera;          // also the viewport: width x height pixels from the origin
  float znear = 0.2f;     // the host's depth mapping: depth = zfar (z - znear) / (z (zfar - znear))
  float zfar = 1000.0f;
  int max_sh_degree = 3;  // 0..3
  // Level of detail: each visible set draws its coarsest level whose cell
  // projects (at the set's nearest depth) to at most lod_pixels pixels; it goes
  // back to a coarser level only once that level's cell is below lod_pixels / 1.25
  // (hysteresis: no flicker at the boundary). 0: full detail always.
  float lod_pixels = 0;
  // Most splats a frame draws (0: no limit): over it, the farthest sets drop to
  // coarser levels first. Sets without coarser levels are drawn in full.
  uint64_t splat_budget = 0;
};

struct SplatFrameStats {
  uint64_t splats = 0;     // in all sets, at full detail
  uint32_t sorted = 0;     // in front of the near plane, in the draw
  uint32_t chunks = 0;     // compute dispatches
  uint32_t draw_calls = 0;  // pieces of the draw (see VulkanRendererDesc::splats_per_draw)
  uint32_t sets_drawn = 0;   // sets inside the view's frustum
  uint32_t sets_culled = 0;  // sets wholly outside it (nothing projected or drawn)
  uint32_t sets_at_level[4] = {};  // drawn sets by level (0: full detail; 3: level 3 and coarser)
  uint32_t sets_coarsened = 0;  // sets the budget drew coarser than the pixel rule chose
  uint64_t selected = 0;     // splats of the levels drawn (before the near-plane cull)
  bool over_budget = false;  // every set at its coarsest and still above splat_budget
  bool resorted = false;   // the order was recomputed this frame
  double sort_ms = 0;      // CPU: depths, sort and copy into the frame's buffer
};

// The depth value the renderer gives a splat at view-space z (for hosts and
// tests that fill depth buffers): zfar (z - znear) / (z (zfar - znear)) clamped
// to [0, 1], or one minus it with reverse_z.
float splat_depth_value(float z, float znear, float zfar, bool reverse_z);

class VulkanSplatRenderer {
 public:
  VulkanSplatRenderer();
  ~VulkanSplatRenderer();
  VulkanSplatRenderer(const VulkanSplatRenderer&) = delete;
  VulkanSplatRenderer& operator=(const VulkanSplatRenderer&) = delete;

  Status create(const VulkanRendererDesc& desc);
  void destroy();  // waits for the device to be idle; safe to call twice
  bool created() const;

  Status add_set(const GaussianScene& scene, const SplatSetDesc& desc, SplatSetId* out);
  Status remove_set(SplatSetId id);
  Status set_placement(SplatSetId id, const float* placement);  // null: identity
  Status replace_set(SplatSetId id, const GaussianScene& scene, const SplatSetDesc& desc);
  uint32_t set_count() const;

  // Outside a render pass. Errors leave the command buffer without renderer commands.
  Status record_preprocess(VkCommandBuffer cmd, const SplatView& view);
  // Inside the host's render pass (or dynamic rendering), after record_preprocess
  // in the same command buffer. Sets viewport and scissor to the view's size.
  Status record_draw(VkCommandBuffer cmd);

  // The next record_preprocess sorts again even if nothing changed (benchmarks).
  void invalidate_order();
  const SplatFrameStats& stats() const;
  // Splats one set may hold in one chunk and in all sets together.
  uint64_t max_chunk_splats(int sh_degree) const;
  uint64_t max_total_splats() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace exg
