/* excellgen Vulkan splat renderer C API (builds with EXG_WITH_VULKAN).
 *
 * exg_renderer lives inside the host's Vulkan device: the host passes its
 * instance, physical device, device, queue family, vkGetInstanceProcAddr and
 * attachment formats; the renderer records into the host's command buffers and
 * never submits. All splat sets are depth-sorted together and drawn with one
 * instanced draw, depth-tested against the host's depth buffer (no writes).
 *
 * A self-contained headless host for tools and tests is in excellgen_headless.h
 * (the tools library, not the runtime).
 */
#ifndef EXCELLGEN_VULKAN_H
#define EXCELLGEN_VULKAN_H

#include <vulkan/vulkan_core.h>

#include "excellgen.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct exg_renderer exg_renderer;

typedef struct exg_vulkan_desc {
  uint32_t struct_size; /* sizeof(exg_vulkan_desc) */
  VkInstance instance;
  VkPhysicalDevice physical_device;
  VkDevice device;
  uint32_t queue_family; /* graphics + compute */
  PFN_vkGetInstanceProcAddr get_instance_proc_addr;
  const VkAllocationCallbacks* allocator;
  VkFormat color_format;
  VkFormat depth_format;  /* VK_FORMAT_UNDEFINED: no depth test */
  VkRenderPass render_pass; /* VK_NULL_HANDLE: dynamic rendering */
  uint32_t subpass;
  uint32_t frames_in_flight; /* 0: 2 */
  uint32_t reverse_z;        /* 1: depth 1 near, 0 far */
} exg_vulkan_desc;

/* A pinhole camera with the 3DGS conventions: camera space x right, y down,
 * z forward; p_cam = R p_world + t (R row-major); pixel centres at integers.
 * struct_size is new in API 0.4: a host whose context was created with
 * api_version 0.3 or older passes the earlier layout (this one without
 * struct_size), which is still read as such; from 0.4 on the view grows at the
 * end like every other struct. */
/* A lod_pixels for exg_view that keeps every level within 35 dB (PSNR over the
 * frame) of full detail where it is first chosen. */
#define EXG_SUGGESTED_LOD_PIXELS 1.0f

typedef struct exg_view {
  uint32_t struct_size; /* sizeof(exg_view) */
  uint32_t width, height;
  float fx, fy, cx, cy;
  float rotation[9];
  float translation[3];
  float znear, zfar; /* the host's depth mapping; 0: 0.2 and 1000 */
  uint32_t max_sh_degree; /* 0..3; values above 3 mean 3 */
  /* Level of detail (new in 0.4): each visible set draws its coarsest level
   * whose cell spans at most lod_pixels pixels at the set's nearest depth, with
   * hysteresis (a coarser level waits until its cell is below lod_pixels / 1.25).
   * 0: full detail always. EXG_SUGGESTED_LOD_PIXELS (1) keeps every level within 35 dB (PSNR over the
   * frame) of full detail where it is first chosen (tests/unit/test_lod.cpp). */
  float lod_pixels;
  /* Most splats a frame draws (0: no limit): over it the farthest sets drop to
   * coarser levels first; with every set at its coarsest the frame is drawn anyway. */
  uint32_t splat_budget;
} exg_view;

/* What the last record_preprocess drew (exg_renderer_frame_stats). */
typedef struct exg_frame_stats {
  uint32_t struct_size;
  uint32_t sets_drawn, sets_culled; /* culled: wholly outside the view, neither sorted nor projected */
  uint32_t sets_at_level[4];        /* drawn sets by level: 0 full detail, 3 level 3 or coarser */
  uint32_t sets_coarsened;          /* drawn coarser than lod_pixels chose, for the budget */
  uint32_t over_budget;             /* 1: every set at its coarsest and still above splat_budget */
  uint64_t splats_selected;         /* splats of the levels drawn */
  uint64_t splats_sorted;           /* of those, in front of the near plane */
  double sort_ms;                   /* CPU: depths, sort and copy */
} exg_frame_stats;

/* Creates pipelines, buffers and its command state inside the host's device
 * (loaded through desc->get_instance_proc_addr; the library never links
 * libvulkan). Errors: EXG_ERROR_NULL_POINTER, EXG_ERROR_STRUCT_SIZE,
 * EXG_ERROR_NO_DEVICE (a missing feature, queue or format, named in the log),
 * EXG_ERROR_INVALID_ARGUMENT, EXG_ERROR_OUT_OF_MEMORY. A renderer is used from
 * one thread at a time (the host's render thread); its calls never submit. */
EXG_API exg_result exg_renderer_create(exg_context* ctx, const exg_vulkan_desc* desc, exg_renderer** out);
/* Waits for the device to be idle, then frees everything (NULL, or a headless host's renderer: nothing). */
EXG_API void exg_renderer_destroy(exg_renderer* renderer);

/* Adds generated splats (copied; the exg_splats may be destroyed after) with
 * up to three coarser levels of detail, merged per cell of the generation's
 * fine voxel times 1, 2 and 4 (mass, mean and covariance kept; a level is kept
 * when it has at most 2/3 the splats of the one before). placement: row-major
 * 4x4 applied on top of the generation's own placement, NULL: none. */
EXG_API exg_result exg_renderer_add_splats(exg_renderer* renderer, const exg_splats* splats, const float* placement,
                                   uint32_t* set_id);
/* API 0.7: builds the levels of detail exg_renderer_add_splats would build for
 * these splats and keeps them with them, on the calling thread (through the
 * context's parallel hook), so that adding them later only uploads: a host
 * streaming tiles calls it on its generation thread and keeps the render
 * thread's cost of a new tile to the copy. Splats without a generation's voxel
 * size get no levels (as when added). The same picture either way (tests). One
 * thread at a time per exg_splats. */
EXG_API exg_result exg_splats_build_lod(exg_splats* splats);
/* Removes a set (EXG_ERROR_INVALID_ARGUMENT for an unknown id); its memory is
 * reused once the frames in flight that drew it are done. */
EXG_API exg_result exg_renderer_remove_set(exg_renderer* renderer, uint32_t set_id);
/* Replaces a set's extra placement (row-major 4x4; NULL: identity). */
EXG_API exg_result exg_renderer_set_placement(exg_renderer* renderer, uint32_t set_id, const float* placement);
/* Each frame: record_preprocess outside a render pass (sorts every set's splats
 * together on the CPU, records the projection compute pass), then record_draw
 * inside the host's render pass in the same command buffer (one instanced
 * draw, depth-tested against the host's depth, no depth writes). */
EXG_API exg_result exg_renderer_record_preprocess(exg_renderer* renderer, VkCommandBuffer cmd, const exg_view* view);
EXG_API exg_result exg_renderer_record_draw(exg_renderer* renderer, VkCommandBuffer cmd);
/* Fills *out (set out->struct_size first) with what the last record_preprocess selected. */
EXG_API exg_result exg_renderer_frame_stats(const exg_renderer* renderer, exg_frame_stats* out);

#ifdef __cplusplus
}
#endif

#endif /* EXCELLGEN_VULKAN_H */
