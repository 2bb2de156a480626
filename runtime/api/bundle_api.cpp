// Bundle loading through the C API: verified, zero-copy or copied, prepared for
// generation once (network weights, exemplar patches) when trained.
#include <cstring>

#include "api/api_internal.h"
#include "api/sized_struct.h"

namespace {

exg_result finish_load(exg_context* ctx, exg_bundle* b, const exg::Status& loaded, const std::string& name,
                       exg_bundle** out) {
  if (!loaded.ok()) {
    ctx->destroy(b);
    return ctx->fail(exg::api::result_of(loaded.code()), EXG_MSG_BUNDLE_REJECTED, loaded.message());
  }
  const exg::Status prepared = b->prepared.prepare(b->bundle, ctx->parallel);
  b->trained = prepared.ok();
  if (!prepared.ok() && prepared.code() != exg::StatusCode::unsupported) {
    ctx->destroy(b);
    return ctx->fail(exg::api::result_of(prepared.code()), EXG_MSG_BUNDLE_REJECTED, name + ": " + prepared.message());
  }
  const exg::BundleMetadataView& m = b->bundle.metadata();
  b->credit = std::string(m.credit);
  b->licence = std::string(m.licence);
  ctx->log(EXG_LOG_INFO, EXG_MSG_BUNDLE_LOADED, name + ": loaded" + (b->trained ? "" : " (untrained: generation is refused)"));
  *out = b;
  return EXG_OK;
}

}  // namespace

extern "C" {

exg_result exg_bundle_load_memory(exg_context* ctx, const void* bytes, size_t size, uint32_t flags, exg_bundle** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!bytes || !out) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_bundle_load_memory: bytes and out must not be NULL");
  *out = nullptr;
  if (flags & ~EXG_BUNDLE_LOAD_COPY)
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT, "exg_bundle_load_memory: unknown flags");
  try {
    exg_bundle* b = ctx->make<exg_bundle>();
    if (!b) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_bundle_load_memory: allocation failed");
    b->ctx = ctx;
    const uint8_t* data = static_cast<const uint8_t*>(bytes);
    if (flags & EXG_BUNDLE_LOAD_COPY) {
      b->copy.resize((size + 7) / 8);
      if (size) std::memcpy(b->copy.data(), bytes, size);
      data = reinterpret_cast<const uint8_t*>(b->copy.data());
    }
    const exg::Status st = exg::Bundle::load_memory(data, size, "bundle in memory", exg::BundleLoadOptions(), b->bundle);
    return finish_load(ctx, b, st, "bundle in memory", out);
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_bundle_load_memory: out of memory");
  } catch (...) {
    return ctx->fail(EXG_ERROR_INTERNAL, EXG_MSG_BUNDLE_REJECTED, "exg_bundle_load_memory: internal error");
  }
}

exg_result exg_bundle_load_file(exg_context* ctx, const char* path, exg_bundle** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!path || !out) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_bundle_load_file: path and out must not be NULL");
  *out = nullptr;
  try {
    exg_bundle* b = ctx->make<exg_bundle>();
    if (!b) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_bundle_load_file: allocation failed");
    b->ctx = ctx;
    const exg::Status st = exg::Bundle::load_file(path, exg::BundleLoadOptions(), b->bundle);
    return finish_load(ctx, b, st, path, out);
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_bundle_load_file: out of memory");
  } catch (...) {
    return ctx->fail(EXG_ERROR_INTERNAL, EXG_MSG_BUNDLE_REJECTED, "exg_bundle_load_file: internal error");
  }
}

void exg_bundle_destroy(exg_bundle* b) {
  if (b) b->ctx->destroy(b);
}

exg_result exg_bundle_get_info(const exg_bundle* b, exg_bundle_info* info) {
  if (!b || !info) return EXG_ERROR_NULL_POINTER;
  if (!exg::api::accepted_size<exg_bundle_info>(info->struct_size))
    return b->ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                        exg::api::size_message<exg_bundle_info>("exg_bundle_get_info", "info", "exg_bundle_info",
                                                                info->struct_size));
  exg_bundle_info result;
  std::memset(&result, 0, sizeof result);
  result.struct_size = sizeof result;
  exg_bundle_info* const host = info;
  info = &result;
  const exg::BundleMetadataView& m = b->bundle.metadata();
  info->format_version = b->bundle.format_version();
  info->fine_resolution = m.fine_resolution;
  info->coarse_resolution = m.coarse_resolution;
  info->fine_voxels = info->coarse_voxels = 0;
  for (const exg::VoxelLevelView& l : b->bundle.voxel_levels()) {
    if (l.resolution == m.fine_resolution) info->fine_voxels = static_cast<uint32_t>(l.keys.size());
    if (l.resolution == m.coarse_resolution) info->coarse_voxels = static_cast<uint32_t>(l.keys.size());
  }
  info->bank_gaussians = b->bundle.bank().count;
  info->sh_degree = b->bundle.bank().sh_degree;
  info->trained = b->trained ? 1u : 0u;
  info->credit = b->credit.c_str();
  info->licence = b->licence.c_str();
  info->coarse_cell_metres = m.coarse_cell_metres();
  exg::api::narrow_into(host, result);
  return EXG_OK;
}

}  // extern "C"
