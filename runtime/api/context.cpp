// Context creation (version and struct checks, hooks) and the shared helpers.
#include <cstdlib>
#include <cstring>

#include "api/api_internal.h"
#include "api/sized_struct.h"

namespace {

void parallel_trampoline(void* user, uint32_t count, exg::ParallelTaskFn task, void* data) {
  const exg_parallel* p = static_cast<const exg_parallel*>(user);
  p->parallel_for(p->user, count, task, data);
}

}  // namespace

void exg_context::log(exg_log_level level, exg_message_id id, const std::string& message) const {
  if (desc.logger.log) desc.logger.log(desc.logger.user, level, static_cast<uint32_t>(id), message.c_str());
}

exg_result exg_context::fail(exg_result result, exg_message_id id, const std::string& message) const {
  log(EXG_LOG_ERROR, id, message);
  return result;
}

void* exg_context::allocate(size_t size, size_t alignment) const {
  if (desc.allocator.allocate) return desc.allocator.allocate(desc.allocator.user, size, alignment);
  return std::aligned_alloc(alignment < alignof(void*) ? alignof(void*) : alignment,
                            (size + alignment - 1) / alignment * alignment);
}

void exg_context::release(void* p) const {
  if (!p) return;
  if (desc.allocator.release) desc.allocator.release(desc.allocator.user, p);
  else std::free(p);
}

namespace exg::api {

exg_result result_of(StatusCode code) {
  switch (code) {
    case StatusCode::ok: return EXG_OK;
    case StatusCode::invalid_argument: return EXG_ERROR_INVALID_ARGUMENT;
    case StatusCode::io_error: return EXG_ERROR_IO;
    case StatusCode::malformed: return EXG_ERROR_MALFORMED;
    case StatusCode::unsupported: return EXG_ERROR_MALFORMED;
    case StatusCode::version_mismatch: return EXG_ERROR_VERSION_MISMATCH;
    case StatusCode::corrupt: return EXG_ERROR_CORRUPT;
    case StatusCode::out_of_memory: return EXG_ERROR_OVER_BUDGET;
    case StatusCode::internal: return EXG_ERROR_INTERNAL;
  }
  return EXG_ERROR_INTERNAL;
}

}  // namespace exg::api

extern "C" {

const char* exg_result_string(exg_result r) {
  switch (r) {
    case EXG_OK: return "ok";
    case EXG_ERROR_NULL_POINTER: return "a required pointer is NULL";
    case EXG_ERROR_STRUCT_SIZE: return "struct_size is no size of the struct this library accepts";
    case EXG_ERROR_VERSION_MISMATCH: return "version mismatch (API or bundle format)";
    case EXG_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case EXG_ERROR_IO: return "file could not be read";
    case EXG_ERROR_MALFORMED: return "malformed bundle";
    case EXG_ERROR_CORRUPT: return "corrupt bundle (checksum mismatch)";
    case EXG_ERROR_UNTRAINED_BUNDLE: return "the bundle holds no trained network weights";
    case EXG_ERROR_EMPTY_CONDITIONING: return "the conditioning covers no cell";
    case EXG_ERROR_OUTSIDE_GRID: return "the volume lies outside the bundle's grid";
    case EXG_ERROR_OVER_BUDGET: return "the result would exceed the memory budget";
    case EXG_ERROR_OUT_OF_MEMORY: return "out of memory";
    case EXG_ERROR_INTERNAL: return "internal error";
    case EXG_ERROR_NO_DEVICE: return "no suitable Vulkan device, queue or format";
  }
  return "unknown exg_result";
}

uint32_t exg_library_api_version(void) { return EXG_API_VERSION; }

const char* exg_library_version(void) { return EXG_VERSION_STRING; }

const char* exg_message_name(uint32_t id) {
  switch (static_cast<exg_message_id>(id)) {
    case EXG_MSG_NULL_POINTER: return "EXG_MSG_NULL_POINTER";
    case EXG_MSG_STRUCT_SIZE: return "EXG_MSG_STRUCT_SIZE";
    case EXG_MSG_API_VERSION: return "EXG_MSG_API_VERSION";
    case EXG_MSG_INVALID_ARGUMENT: return "EXG_MSG_INVALID_ARGUMENT";
    case EXG_MSG_BUNDLE_LOADED: return "EXG_MSG_BUNDLE_LOADED";
    case EXG_MSG_BUNDLE_REJECTED: return "EXG_MSG_BUNDLE_REJECTED";
    case EXG_MSG_BUNDLE_UNTRAINED: return "EXG_MSG_BUNDLE_UNTRAINED";
    case EXG_MSG_CONDITIONING_EMPTY: return "EXG_MSG_CONDITIONING_EMPTY";
    case EXG_MSG_CONDITIONING_OUTSIDE_GRID: return "EXG_MSG_CONDITIONING_OUTSIDE_GRID";
    case EXG_MSG_CONDITIONING_INVALID: return "EXG_MSG_CONDITIONING_INVALID";
    case EXG_MSG_GENERATED: return "EXG_MSG_GENERATED";
    case EXG_MSG_OVER_BUDGET: return "EXG_MSG_OVER_BUDGET";
    case EXG_MSG_GENERATION_FAILED: return "EXG_MSG_GENERATION_FAILED";
    case EXG_MSG_CACHE_HIT: return "EXG_MSG_CACHE_HIT";
    case EXG_MSG_CACHE_PROBLEM: return "EXG_MSG_CACHE_PROBLEM";
    case EXG_MSG_ALLOCATION_FAILED: return "EXG_MSG_ALLOCATION_FAILED";
    case EXG_MSG_RENDERER_FAILED: return "EXG_MSG_RENDERER_FAILED";
  }
  return "EXG_MSG_UNKNOWN";
}

exg_result exg_context_create(const exg_context_desc* desc, exg_context** out) {
  if (!desc || !out) return EXG_ERROR_NULL_POINTER;
  *out = nullptr;
  // No context yet to log through: log through the host's logger directly.
  auto early_fail = [&](exg_result r, exg_message_id id, const char* msg) {
    if (desc->struct_size >= offsetof(exg_context_desc, logger) + sizeof(exg_logger) && desc->logger.log)
      desc->logger.log(desc->logger.user, EXG_LOG_ERROR, static_cast<uint32_t>(id), msg);
    return r;
  };
  if (!exg::api::accepted_size<exg_context_desc>(desc->struct_size))
    return early_fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                      exg::api::size_message<exg_context_desc>("exg_context_create", "desc", "exg_context_desc",
                                                               desc->struct_size)
                          .c_str());
  const exg_context_desc host = exg::api::widen(*desc);
  desc = &host;
  if ((desc->api_version >> 16) != EXG_API_VERSION_MAJOR || (desc->api_version & 0xFFFF) > EXG_API_VERSION_MINOR)
    return early_fail(EXG_ERROR_VERSION_MISMATCH, EXG_MSG_API_VERSION,
                      "exg_context_create: the host was compiled against another excellgen API version");
  if ((desc->allocator.allocate == nullptr) != (desc->allocator.release == nullptr))
    return early_fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT,
                      "exg_context_create: set both allocator callbacks or neither");
  exg_context probe;
  probe.desc = *desc;
  exg_context* ctx = probe.make<exg_context>();
  if (!ctx) return early_fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_context_create: allocation failed");
  ctx->desc = *desc;
  if (desc->parallel.parallel_for) {
    ctx->parallel.fn = parallel_trampoline;
    ctx->parallel.user = &ctx->desc.parallel;
    ctx->parallel.workers = desc->parallel.workers ? desc->parallel.workers : 1;
  }
  *out = ctx;
  return EXG_OK;
}

void exg_context_destroy(exg_context* ctx) {
  if (!ctx) return;
  exg_context allocator_of;  // the allocator must outlive the context it frees
  allocator_of.desc = ctx->desc;
  allocator_of.destroy(ctx);
}

}  // extern "C"
