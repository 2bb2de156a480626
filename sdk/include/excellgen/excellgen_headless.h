/* excellgen headless Vulkan host C API (the tools library: link
 * excellgen's reference/tools library, not only the runtime).
 *
 * exg_headless is a self-contained host (own instance, device, offscreen colour
 * and depth) for tools, tests, CI screenshots and headless builds; a callback
 * lets the host record its opaque geometry into the frame before the splats.
 * A game draws into its own device with exg_renderer (excellgen_vulkan.h).
 */
#ifndef EXCELLGEN_HEADLESS_H
#define EXCELLGEN_HEADLESS_H

#include "excellgen_vulkan.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct exg_headless exg_headless;

/* --- headless host ------------------------------------------------------- */
typedef struct exg_headless_desc {
  uint32_t struct_size; /* sizeof(exg_headless_desc) */
  PFN_vkGetInstanceProcAddr get_instance_proc_addr; /* from the host's Vulkan loader */
} exg_headless_desc;

typedef struct exg_vulkan_handles {
  VkInstance instance;
  VkPhysicalDevice physical_device;
  VkDevice device;
  uint32_t queue_family;
  VkRenderPass render_pass; /* colour RGBA8 + depth D32, subpass 0 */
  VkFormat color_format, depth_format;
} exg_vulkan_handles;

typedef void (*exg_opaque_pass_fn)(void* user, VkCommandBuffer cmd);

typedef struct exg_headless_frame {
  float clear_color[4];
  exg_opaque_pass_fn opaque; /* optional: recorded in the render pass before the splats */
  void* opaque_user;
} exg_headless_frame;

typedef struct exg_frame_timings {
  double frame_ms, sort_ms, preprocess_ms, draw_ms;
  uint64_t splats;
  uint32_t drawn;
} exg_frame_timings;

/* Creates its own instance, device, queue, offscreen RGBA8 + D32 target and a
 * renderer. EXG_ERROR_NO_DEVICE (with a message naming what is missing) where
 * no usable Vulkan device exists; also EXG_ERROR_NULL_POINTER,
 * EXG_ERROR_STRUCT_SIZE, EXG_ERROR_OUT_OF_MEMORY. Used from one thread at a time. */
EXG_API exg_result exg_headless_create(exg_context* ctx, const exg_headless_desc* desc, exg_headless** out);
/* Frees the host, its renderer and device (NULL: nothing). */
EXG_API void exg_headless_destroy(exg_headless* headless);
/* Its instance, device, queue family and render pass, for a caller recording its own opaque pass. */
EXG_API exg_result exg_headless_handles(const exg_headless* headless, exg_vulkan_handles* out);
/* The headless host's renderer (owned by it). */
EXG_API exg_renderer* exg_headless_renderer(exg_headless* headless);
/* Renders view->width x height; rgba (NULL: no readback) receives width*height*4 bytes, top row first. */
EXG_API exg_result exg_headless_render(exg_headless* headless, const exg_view* view, const exg_headless_frame* frame,
                               uint8_t* rgba, exg_frame_timings* timings);

#ifdef __cplusplus
}
#endif

#endif /* EXCELLGEN_HEADLESS_H */
