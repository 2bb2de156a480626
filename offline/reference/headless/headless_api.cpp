// The headless host through the C API: a self-contained device for tools,
// tests and CI screenshots (a game draws into its own device with exg_renderer).
// Part of the reference/tools library, not of the runtime a game links.
#include <excellgen/excellgen_headless.h>

#include <cstring>
#include <string>
#include <vector>

#include "api/sized_struct.h"
#include "api/vulkan/renderer_handle.h"
#include "reference/headless/headless.h"

struct exg_headless {
  const exg_context* ctx = nullptr;
  exg::VulkanHeadless host;
  exg_renderer renderer;
};

using exg::api::renderer_fail;
using exg::api::read_view;

extern "C" {

exg_result exg_headless_create(exg_context* ctx, const exg_headless_desc* desc, exg_headless** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!desc || !out) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_headless_create: NULL argument");
  *out = nullptr;
  if (!exg::api::accepted_size<exg_headless_desc>(desc->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                     exg::api::size_message<exg_headless_desc>("exg_headless_create", "desc", "exg_headless_desc",
                                                               desc->struct_size));
  const exg_headless_desc host = exg::api::widen(*desc);
  desc = &host;
  if (!desc->get_instance_proc_addr)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_headless_create: get_instance_proc_addr is NULL");
  try {
    exg_headless* h = ctx->make<exg_headless>();
    if (!h) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_headless_create: allocation failed");
    h->ctx = ctx;
    exg::HeadlessDesc d;
    d.get_instance_proc_addr = desc->get_instance_proc_addr;
    d.parallel = ctx->parallel;
    const exg::Status st = h->host.create(d);
    if (!st.ok()) {
      ctx->destroy(h);
      return renderer_fail(ctx, st, "exg_headless_create");
    }
    h->renderer.ctx = ctx;
    h->renderer.r = &h->host.renderer();
    *out = h;
    return EXG_OK;
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_headless_create: out of memory");
  }
}

void exg_headless_destroy(exg_headless* h) {
  if (!h) return;
  h->host.destroy();
  h->ctx->destroy(h);
}

exg_result exg_headless_handles(const exg_headless* h, exg_vulkan_handles* out) {
  if (!h || !out) return EXG_ERROR_NULL_POINTER;
  const exg::HeadlessHandles hh = h->host.handles();
  out->instance = hh.instance;
  out->physical_device = hh.physical_device;
  out->device = hh.device;
  out->queue_family = hh.queue_family;
  out->render_pass = hh.render_pass;
  out->color_format = VK_FORMAT_R8G8B8A8_UNORM;
  out->depth_format = VK_FORMAT_D32_SFLOAT;
  return EXG_OK;
}

exg_renderer* exg_headless_renderer(exg_headless* h) { return h ? &h->renderer : nullptr; }

exg_result exg_headless_render(exg_headless* h, const exg_view* view, const exg_headless_frame* frame, uint8_t* rgba,
                               exg_frame_timings* timings) {
  if (!h) return EXG_ERROR_NULL_POINTER;
  if (!view) return h->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_headless_render: view is NULL");
  try {
    exg::HeadlessFrame f;
    if (frame) {
      std::memcpy(f.clear_color, frame->clear_color, sizeof f.clear_color);
      f.opaque = frame->opaque;
      f.opaque_user = frame->opaque_user;
    }
    f.read_back = rgba != nullptr;
    std::vector<uint8_t> pixels;
    exg::HeadlessTimings t;
    exg::SplatView v;
    if (const exg_result bad = read_view(h->ctx, view, "exg_headless_render", v)) return bad;
    const exg::Status st = h->host.render(v, f, rgba ? &pixels : nullptr, &t);
    if (!st.ok()) return renderer_fail(h->ctx, st, "exg_headless_render");
    if (rgba) std::memcpy(rgba, pixels.data(), pixels.size());
    if (timings) {
      timings->frame_ms = t.frame_ms;
      timings->sort_ms = t.sort_ms;
      timings->preprocess_ms = t.preprocess_ms;
      timings->draw_ms = t.draw_ms;
      timings->splats = t.stats.splats;
      timings->drawn = t.stats.sorted;
    }
    return EXG_OK;
  } catch (...) {
    return h->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_headless_render: out of memory");
  }
}

}  // extern "C"
