// The C API's renderer handle and its translations, shared by the runtime's
// renderer calls and the tools' headless host (which owns a renderer of its own).
#pragma once

#include <excellgen/excellgen_vulkan.h>

#include "api/api_internal.h"
#include "render/vulkan/splat_renderer.h"

struct exg_renderer {
  const exg_context* ctx = nullptr;
  exg::VulkanSplatRenderer own;
  exg::VulkanSplatRenderer* r = nullptr;  // own, or a headless host's (destroyed with the host)
};

namespace exg::api {

// EXG_ERROR_NO_DEVICE for unsupported (no usable device), else the status's code.
exg_result renderer_fail(const exg_context* ctx, const exg::Status& st, const char* fn);
// The host's view in the layout its API version defines (API 0.3 and older: no
// struct_size; later: any accepted struct_size). EXG_OK, or the failure logged.
exg_result read_view(const exg_context* ctx, const exg_view* view, const char* fn, exg::SplatView& out);
exg::GaussianScene scene_of(const exg_splats& s);

}  // namespace exg::api
