// The Vulkan renderer through the C API (EXG_WITH_VULKAN).
#include <cmath>
#include <cstring>
#include <string>

#include "api/sized_struct.h"
#include "api/vulkan/renderer_handle.h"

namespace exg::api {

exg_result renderer_fail(const exg_context* ctx, const exg::Status& st, const char* fn) {
  const bool no_device = st.code() == exg::StatusCode::unsupported;
  return ctx->fail(no_device ? EXG_ERROR_NO_DEVICE : exg::api::result_of(st.code()), EXG_MSG_RENDERER_FAILED,
                   std::string(fn) + ": " + st.message());
}

namespace {

// exg_view as API 0.1-0.3 released it, before struct_size.
struct ViewBeforeStructSize {
  uint32_t width, height;
  float fx, fy, cx, cy;
  float rotation[9];
  float translation[3];
  float znear, zfar;
  uint32_t max_sh_degree;
};
static_assert(sizeof(ViewBeforeStructSize) + 3 * sizeof(uint32_t) == sizeof(exg_view),
              "exg_view is the 0.3 layout with struct_size in front and the 0.4 LOD fields behind; new fields need OldestSize<exg_view>");

template <class V>
exg::SplatView to_view(const V& v) {
  exg::SplatView out;
  out.camera.width = static_cast<int>(v.width);
  out.camera.height = static_cast<int>(v.height);
  out.camera.fx = v.fx, out.camera.fy = v.fy, out.camera.cx = v.cx, out.camera.cy = v.cy;
  std::memcpy(out.camera.R, v.rotation, sizeof out.camera.R);
  std::memcpy(out.camera.t, v.translation, sizeof out.camera.t);
  out.znear = v.znear != 0 ? v.znear : 0.2f;
  out.zfar = v.zfar != 0 ? v.zfar : 1000.0f;
  out.max_sh_degree = v.max_sh_degree > 3 ? 3 : static_cast<int>(v.max_sh_degree);
  return out;
}

exg::SplatView lod_view(const exg_view& v) {
  exg::SplatView out = to_view(v);
  out.lod_pixels = v.lod_pixels;
  out.splat_budget = v.splat_budget;
  return out;
}

}  // namespace

exg_result read_view(const exg_context* ctx, const exg_view* view, const char* fn, exg::SplatView& out) {
  if ((ctx->desc.api_version & 0xFFFF) < 4) {
    ViewBeforeStructSize old;
    std::memcpy(&old, view, sizeof old);
    out = to_view(old);
    return EXG_OK;
  }
  if (!accepted_size<exg_view>(view->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE, size_message<exg_view>(fn, "view", "exg_view", view->struct_size));
  const exg_view host = widen(*view);
  if (!(host.lod_pixels >= 0.0f) || !std::isfinite(host.lod_pixels))
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT,
                     std::string(fn) + ": view lod_pixels must be finite and not negative");
  out = lod_view(host);
  return EXG_OK;
}

exg::GaussianScene scene_of(const exg_splats& s) {
  exg::GaussianScene g;
  g.sh_degree = static_cast<int>(s.data.sh_degree);
  g.resize(s.data.count);
  const size_t n = s.data.count, k = 3 * static_cast<size_t>(g.sh_coeffs());
  if (n) {
    std::memcpy(g.positions.data(), s.data.positions, 3 * n * sizeof(float));
    std::memcpy(g.log_scales.data(), s.data.log_scales, 3 * n * sizeof(float));
    std::memcpy(g.rotations.data(), s.data.rotations, 4 * n * sizeof(float));
    std::memcpy(g.opacity_logits.data(), s.data.opacity_logits, n * sizeof(float));
    std::memcpy(g.sh.data(), s.data.sh, k * n * sizeof(float));
  }
  return g;
}

}  // namespace exg::api

using exg::api::renderer_fail;
using exg::api::read_view;
using exg::api::scene_of;

extern "C" {

exg_result exg_renderer_create(exg_context* ctx, const exg_vulkan_desc* desc, exg_renderer** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!desc || !out) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_renderer_create: NULL argument");
  *out = nullptr;
  if (!exg::api::accepted_size<exg_vulkan_desc>(desc->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                     exg::api::size_message<exg_vulkan_desc>("exg_renderer_create", "desc", "exg_vulkan_desc",
                                                             desc->struct_size));
  const exg_vulkan_desc host = exg::api::widen(*desc);
  desc = &host;
  try {
    exg_renderer* r = ctx->make<exg_renderer>();
    if (!r) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_renderer_create: allocation failed");
    r->ctx = ctx;
    r->r = &r->own;
    exg::VulkanRendererDesc d;
    d.instance = desc->instance;
    d.physical_device = desc->physical_device;
    d.device = desc->device;
    d.queue_family = desc->queue_family;
    d.get_instance_proc_addr = desc->get_instance_proc_addr;
    d.allocator = desc->allocator;
    d.color_format = desc->color_format;
    d.depth_format = desc->depth_format;
    d.render_pass = desc->render_pass;
    d.subpass = desc->subpass;
    d.frames_in_flight = desc->frames_in_flight ? desc->frames_in_flight : 2;
    d.reverse_z = desc->reverse_z != 0;
    d.parallel = ctx->parallel;
    const exg::Status st = r->own.create(d);
    if (!st.ok()) {
      ctx->destroy(r);
      return renderer_fail(ctx, st, "exg_renderer_create");
    }
    *out = r;
    return EXG_OK;
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_renderer_create: out of memory");
  }
}

void exg_renderer_destroy(exg_renderer* r) {
  if (!r || r->r != &r->own) return;  // the headless host's renderer goes with the host
  r->ctx->destroy(r);
}

exg_result exg_renderer_add_splats(exg_renderer* r, const exg_splats* splats, const float* placement, uint32_t* set_id) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  if (!splats || !set_id) return r->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_renderer_add_splats: NULL argument");
  try {
    exg::SplatSetDesc d;
    d.placement = placement;
    d.lod_cell = splats->voxel_size;  // levels merged per fine voxel, 2 and 4 of them
    if (splats->has_lod) d.levels = &splats->lod;  // exg_splats_build_lod made them with these settings
    exg::SplatSetId id = exg::kInvalidSplatSet;
    const exg::Status st = r->r->add_set(scene_of(*splats), d, &id);
    if (!st.ok()) return renderer_fail(r->ctx, st, "exg_renderer_add_splats");
    *set_id = id;
    return EXG_OK;
  } catch (...) {
    return r->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_renderer_add_splats: out of memory");
  }
}

exg_result exg_splats_build_lod(exg_splats* splats) {
  if (!splats) return EXG_ERROR_NULL_POINTER;
  const exg_context* ctx = splats->ctx;
  if (splats->has_lod) return EXG_OK;
  try {
    std::vector<exg::LodLevel> levels;
    if (splats->voxel_size > 0) {
      // The settings exg_renderer_add_splats builds with (SplatSetDesc's defaults).
      const exg::SplatSetDesc d;
      const exg::Status st = exg::build_lod_levels(scene_of(*splats), splats->voxel_size, d.lod_levels, levels, ctx->parallel, d.lod_pixels);
      if (!st.ok()) return ctx->fail(exg::api::result_of(st.code()), EXG_MSG_INVALID_ARGUMENT, "exg_splats_build_lod: " + st.message());
    }
    splats->lod = std::move(levels);
    splats->has_lod = true;
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_splats_build_lod: out of memory");
  }
}

exg_result exg_renderer_remove_set(exg_renderer* r, uint32_t set_id) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  const exg::Status st = r->r->remove_set(set_id);
  return st.ok() ? EXG_OK : renderer_fail(r->ctx, st, "exg_renderer_remove_set");
}

exg_result exg_renderer_set_placement(exg_renderer* r, uint32_t set_id, const float* placement) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  const exg::Status st = r->r->set_placement(set_id, placement);
  return st.ok() ? EXG_OK : renderer_fail(r->ctx, st, "exg_renderer_set_placement");
}

exg_result exg_renderer_record_preprocess(exg_renderer* r, VkCommandBuffer cmd, const exg_view* view) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  if (!view || !cmd) return r->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_renderer_record_preprocess: NULL argument");
  exg::SplatView v;
  if (const exg_result bad = read_view(r->ctx, view, "exg_renderer_record_preprocess", v)) return bad;
  const exg::Status st = r->r->record_preprocess(cmd, v);
  return st.ok() ? EXG_OK : renderer_fail(r->ctx, st, "exg_renderer_record_preprocess");
}

exg_result exg_renderer_record_draw(exg_renderer* r, VkCommandBuffer cmd) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  if (!cmd) return r->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_renderer_record_draw: NULL command buffer");
  const exg::Status st = r->r->record_draw(cmd);
  return st.ok() ? EXG_OK : renderer_fail(r->ctx, st, "exg_renderer_record_draw");
}

exg_result exg_renderer_frame_stats(const exg_renderer* r, exg_frame_stats* out) {
  if (!r) return EXG_ERROR_NULL_POINTER;
  if (!out) return r->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_renderer_frame_stats: out is NULL");
  if (!exg::api::accepted_size<exg_frame_stats>(out->struct_size))
    return r->ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                        exg::api::size_message<exg_frame_stats>("exg_renderer_frame_stats", "out", "exg_frame_stats",
                                                                out->struct_size));
  const exg::SplatFrameStats& s = r->r->stats();
  exg_frame_stats f;
  std::memset(&f, 0, sizeof f);
  f.struct_size = out->struct_size;
  f.sets_drawn = s.sets_drawn;
  f.sets_culled = s.sets_culled;
  for (int k = 0; k < 4; ++k) f.sets_at_level[k] = s.sets_at_level[k];
  f.sets_coarsened = s.sets_coarsened;
  f.over_budget = s.over_budget ? 1u : 0u;
  f.splats_selected = s.selected;
  f.splats_sorted = s.sorted;
  f.sort_ms = s.sort_ms;
  std::memcpy(out, &f, out->struct_size);  // up to the host's size
  return EXG_OK;
}

}  // extern "C"
