// What the C API's handles hold, and the helpers every entry point shares:
// logging with message ids, Status -> exg_result mapping, host allocation.
#pragma once

#include <excellgen/excellgen.h>

#include <cstring>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "bundle/bundle.h"
#include "core/parallel.h"
#include "generate/generation_cache.h"
#include "generate/scene_generator.h"
#include "lod/merge_levels.h"
#include "grid/voxel_set.h"

struct exg_context {
  exg_context_desc desc;
  exg::Parallel parallel;
  std::unique_ptr<exg::CacheStore> cache;  // exg_context_set_cache; none when null

  void log(exg_log_level level, exg_message_id id, const std::string& message) const;
  // Logs at error level and returns `result`.
  exg_result fail(exg_result result, exg_message_id id, const std::string& message) const;
  void* allocate(size_t size, size_t alignment) const;
  void release(void* p) const;

  template <class T, class... A>
  T* make(A&&... args) const {
    void* p = allocate(sizeof(T), alignof(T));
    return p ? new (p) T(std::forward<A>(args)...) : nullptr;
  }
  template <class T>
  void destroy(T* t) const {
    if (!t) return;
    t->~T();
    release(t);
  }
};

struct exg_bundle {
  const exg_context* ctx = nullptr;
  std::vector<uint64_t> copy;  // EXG_BUNDLE_LOAD_COPY: 8-byte aligned bytes
  exg::Bundle bundle;
  exg::PreparedExemplar prepared;  // trained bundles only
  bool trained = false;
  std::string credit, licence;
};

struct exg_conditioning {
  const exg_context* ctx = nullptr;
  exg::VoxelSet cells;
  std::vector<uint32_t> xyz;
};

struct exg_splats {
  const exg_context* ctx = nullptr;
  void* block = nullptr;  // one host allocation holding every array
  exg_splats_data data{};
  exg_generate_stats stats{};
  float voxel_size = 0;  // the generation's fine voxel in the splats' space (renderer LOD cells)
  // exg_splats_build_lod's levels, built ahead (off the render thread) for exg_renderer_add_splats.
  bool has_lod = false;
  std::vector<exg::LodLevel> lod;
};

namespace exg::api {

exg_result result_of(StatusCode code);

// A result block from the host's allocator holding the scene's arrays (stats:
// the splat count; the caller fills the rest). EXG_ERROR_OUT_OF_MEMORY, logged as FN's, when it fails.
exg_result make_splats(exg_context* ctx, const GaussianScene& scene, const char* fn, exg_splats** out);
// exg_generate_desc's zero-means-default translation, errors logged as FN's.
exg_result translate_generate_desc(const exg_context* ctx, const exg_generate_desc& d, GenerationConfig& out, const char* fn);

// The value a host stored in an enum parameter or field, as its bits. C lets a
// host store any value of the enum's integer type there; C++ makes loading an
// out-of-range value as the enum undefined (UBSan: "not a valid value for
// type"), so validation must copy the bits out instead of reading the enum.
template <class E>
uint32_t enum_bits(const E& e) {
  static_assert(sizeof(E) == sizeof(uint32_t), "the C API's enums are 32-bit");
  uint32_t bits;
  std::memcpy(&bits, &e, sizeof bits);
  return bits;
}

}  // namespace exg::api
