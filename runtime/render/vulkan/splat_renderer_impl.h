// Internals of VulkanSplatRenderer shared by its source files (not installed).
#pragma once

#include <cstdint>
#include <vector>

#include "render/vulkan/depth_sort.h"
#include "render/vulkan/splat_renderer.h"
#include "render/vulkan/vk_api.h"
#include "render/vulkan/vk_buffer.h"

namespace exg {

constexpr uint32_t kMaxFramesInFlight = 4;
constexpr uint32_t kMaxDrawPieces = 64;  // timestamps a frame slot reserves: one between two pieces
constexpr uint32_t kCpuSplatsPerDraw = 16384;
constexpr float kNearZ = 0.2f;  // the reference's near cull: the sort, the preprocess and the frustum test share it

// A piece of one set small enough for one storage buffer binding.
struct SplatChunk {
  GpuBuffer data;  // input records (splat_bindings.h): upload memory, or device memory when staged
  GpuBuffer staging;  // staged upload not yet copied into `data` (record_preprocess copies it)
  uint32_t count = 0;
  uint32_t first = 0;  // index of its first splat within the set
  VkDescriptorPool pool = VK_NULL_HANDLE;
  VkDescriptorSet sets[kMaxFramesInFlight] = {};
  VkBuffer bound_projected[kMaxFramesInFlight] = {};  // what each frame's set points at
};

// One level of detail of a set: the full splats, or a merge of them per cell.
struct SplatLevel {
  std::vector<float> positions;  // object space, NaN for splats the preprocess must cull
  std::vector<SplatChunk> chunks;
  uint32_t count = 0;
  uint32_t base = 0;  // first index in the projected buffer
  float cell = 0;     // object-space side of the merged cells; 0: full detail
};

struct SplatSet {
  SplatSetId id = kInvalidSplatSet;
  int sh_degree = 0;
  uint32_t stride = 0;  // floats a splat
  bool antialiased = false;
  float model[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};  // rows of object -> world
  float inverse[12] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};
  std::vector<SplatLevel> levels;  // full detail first, then coarser
  // Object-space sphere holding every splat's 3-sigma ellipsoid (radius < 0: no finite splat).
  float centre[3] = {0, 0, 0};
  float radius = -1;
  uint32_t quality_level = 0;  // what the pixel rule chose (with hysteresis), before the budget
  uint32_t drawn_level = 0;    // after the budget
  bool visible = true;
  uint32_t count() const {
    uint32_t n = 0;
    for (const SplatLevel& l : levels) n += l.count;
    return n;
  }
};

struct FrameSlot {
  GpuBuffer order;  // back-to-front indices, upload memory
  uint64_t order_version = ~0ull;
  uint32_t order_count = 0;
  VkDescriptorSet draw_set = VK_NULL_HANDLE;
  VkBuffer bound_projected = VK_NULL_HANDLE, bound_order = VK_NULL_HANDLE;
};

// Freed once no frame that may still run uses it.
struct Retired {
  uint64_t last_frame = 0;
  GpuBuffer buffer;
  VkDescriptorPool pool = VK_NULL_HANDLE;
};

struct VulkanSplatRenderer::Impl {
  VulkanRendererDesc desc;
  VkApi vk;
  VkContext ctx;
  VkPhysicalDeviceLimits limits{};
  uint64_t max_buffer_bytes = 0;  // maxStorageBufferRange
  uint64_t max_chunk_bytes = 0;
  uint64_t max_splats = 0;

  VkDescriptorSetLayout compute_layout = VK_NULL_HANDLE, draw_layout = VK_NULL_HANDLE;
  VkPipelineLayout compute_pipeline_layout = VK_NULL_HANDLE, draw_pipeline_layout = VK_NULL_HANDLE;
  VkPipeline compute_pipeline = VK_NULL_HANDLE, draw_pipeline = VK_NULL_HANDLE;
  VkDescriptorPool draw_pool = VK_NULL_HANDLE;
  uint32_t splats_per_draw = 0;  // resolved from desc: at least EXG_SPLATS_PER_INSTANCE
  bool staged_upload = false;    // set data copied from staging buffers into device-local memory
  // kMaxDrawPieces timestamps a frame slot, between draw pieces; null without
  // timestamp support on the queue family.
  VkQueryPool piece_queries = VK_NULL_HANDLE;

  std::vector<SplatSet> sets;
  SplatSetId next_id = 1;
  uint64_t sets_version = 1;  // bumped by every change of the sets
  uint64_t layout_version = 0;  // sets_version the flat arrays below were built for
  uint32_t total = 0;
  std::vector<float> world_positions;  // all sets, projected-buffer order
  std::vector<float> depths;
  GpuBuffer projected;

  // What each set drew last frame (visibility and level): a change re-sorts.
  std::vector<uint32_t> selection;
  std::vector<uint32_t> selection_next, far_first;  // select_levels' per-frame scratch
  std::vector<float> set_depths;
  // The cached order and what it was computed for.
  DepthSorter sorter;
  std::vector<uint32_t> order;
  uint64_t order_version = 0;  // bumps when `order` changes
  uint64_t order_sets_version = 0;
  float order_R[9] = {}, order_t[3] = {};

  FrameSlot slots[kMaxFramesInFlight];
  uint64_t frame = 0;  // record_preprocess calls so far
  uint32_t current_slot = 0;
  bool preprocessed = false;  // record_draw has a matching record_preprocess
  SplatView view;
  std::vector<Retired> retired;
  SplatFrameStats stats;

  uint64_t chunk_limit(uint32_t stride_floats) const;
  uint64_t max_total_splats_limit() const;
  Status create_pipelines();
  void destroy_pipelines();
  Status upload_set(const GaussianScene& scene, const SplatSetDesc& d, SplatSet& set);
  Status upload_level(const GaussianScene& scene, float cell, SplatSet& set);
  // Per set: visibility against the view's frustum and the level drawn; true
  // when anything differs from the last frame.
  bool select_levels(const SplatView& v);
  Status rebuild_layout();
  void retire(GpuBuffer& b, VkDescriptorPool pool);
  void collect_garbage();
  void release_set(SplatSet& set);
  // Copies of staged set data recorded into cmd (outside a render pass), then
  // the barrier that makes them visible to the preprocess.
  void record_staged_copies(VkCommandBuffer cmd);
};

// Object -> world rows and their inverse from a row-major 4x4; false with a reason.
bool parse_placement(const float* m, float model[12], float inverse[12], const char** reason);

}  // namespace exg
