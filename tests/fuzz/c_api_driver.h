// The fuzz_c_api driver, shared with the unit tests (which replay the inputs
// fuzzing found through it). One input drives one C API entry point: the first
// byte picks it, the second a mode (bit 0-1: pass NULL for an argument, bit 2:
// raw 32-bit indices and enum values instead of small ones), the rest are the
// arguments and arrays:
//   0 exg_conditioning_from_cells     1 exg_conditioning_from_box
//   2 exg_conditioning_from_mesh      3 exg_conditioning_from_height_field
//   4 exg_bundle_load_memory (a flags byte, then the bundle, its CRCs resealed)
//   5 exg_generate on a conditioning (the seed bundle is untrained: refusal path)
//   6 exg_conditioning_from_points
// run() returns what went wrong (nullptr: nothing): a failure that left a handle
// behind, a success with an out-of-grid cell, a leaked handle, a bad log message.
#pragma once

#include <excellgen/excellgen.h>

#include <cstdlib>
#include <vector>

#include "fuzz_support.h"

// c_api_shim.c: the entry points taking enums, with the enum as its bits.
extern "C" exg_result exg_fuzz_conditioning_from_mesh(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                                      size_t vertex_count, const uint32_t* indices, size_t index_count,
                                                      uint32_t fill, exg_conditioning** out);
extern "C" exg_result exg_fuzz_generate(exg_context* ctx, const exg_bundle* bundle, const exg_generate_desc* desc,
                                        uint32_t search, exg_splats** out);

namespace exg::fuzz {

class CApiDriver {
 public:
  // Loads the bundle the builders run against; nullptr on success, else why not.
  const char* init(const char* bundle_path) {
    exg_context_desc d{};
    d.struct_size = sizeof d;
    d.api_version = EXG_API_VERSION;
    d.allocator.allocate = host_alloc;
    d.allocator.release = host_free;
    d.allocator.user = this;
    d.logger.log = host_log;
    d.logger.user = this;
    if (exg_context_create(&d, &ctx_) != EXG_OK) return "exg_context_create failed";
    if (exg_bundle_load_file(ctx_, bundle_path, &bundle_) != EXG_OK) return "cannot load the bundle";
    exg_bundle_info info{};
    info.struct_size = sizeof info;
    if (exg_bundle_get_info(bundle_, &info) != EXG_OK || info.coarse_resolution == 0) return "exg_bundle_get_info failed";
    coarse_ = info.coarse_resolution;
    return nullptr;
  }
  ~CApiDriver() {
    exg_bundle_destroy(bundle_);
    exg_context_destroy(ctx_);
  }

  const char* run(const uint8_t* data, size_t size) {
    bad_ = nullptr;
    const long live = live_;
    dispatch(Input{data, size});
    if (!bad_ && live_ != live) bad_ = "a handle leaked (or was released twice)";
    return bad_;
  }

 private:
  static void* host_alloc(void* user, size_t size, size_t alignment) {
    ++static_cast<CApiDriver*>(user)->live_;
    return std::aligned_alloc(alignment, (size + alignment - 1) / alignment * alignment);
  }
  static void host_free(void* user, void* p) {
    if (p) --static_cast<CApiDriver*>(user)->live_;
    std::free(p);
  }
  static void host_log(void* user, exg_log_level, uint32_t id, const char* message) {
    if (!message || !message[0] || id < EXG_MSG_NULL_POINTER || id > EXG_MSG_ALLOCATION_FAILED)
      static_cast<CApiDriver*>(user)->bad_ = "a log message without text or a known id";
  }

  static std::vector<float> floats(Input& in, size_t n) {
    std::vector<float> v(n);
    for (float& f : v) f = in.take<float>();
    return v;
  }
  // Small values (a byte each) reach the in-grid paths; raw 32-bit values the rest.
  static std::vector<uint32_t> indices(Input& in, size_t n, bool raw) {
    std::vector<uint32_t> v(n);
    for (uint32_t& x : v) x = raw ? in.take<uint32_t>() : in.take<uint8_t>();
    return v;
  }

  // Checks the result of a builder against `coarse`, then frees the conditioning.
  void check(exg_result r, exg_conditioning* c, uint32_t coarse) {
    if (r != EXG_OK) {
      if (c) bad_ = "a failed builder left a conditioning";
      return;
    }
    const uint32_t* xyz = nullptr;
    size_t count = 0;
    if (!c || exg_conditioning_cells(c, &xyz, &count) != EXG_OK || count == 0) {
      bad_ = "a successful builder returned no cells";
    } else {
      for (size_t i = 0; i < 3 * count; ++i)
        if (xyz[i] >= coarse) bad_ = "a conditioning cell lies outside the grid";
    }
    exg_conditioning_destroy(c);
  }

  exg_result generate(const exg_bundle* b, const exg_conditioning* c, Input& in, bool raw) {
    exg_generate_desc d{};
    d.struct_size = sizeof d;
    d.conditioning = c;
    d.seed = in.take<uint64_t>();
    d.gca_steps = in.take<uint8_t>();
    d.patch_iterations = in.take<uint8_t>();
    d.patch_vote_iterations = in.take<uint8_t>();
    const uint32_t search = raw ? in.take<uint32_t>() : in.take<uint8_t>() % 2u;
    exg_splats* s = nullptr;
    const exg_result r = exg_fuzz_generate(ctx_, b, &d, search, &s);
    if (r == EXG_OK) exg_splats_destroy(s);
    else if (s) bad_ = "a failed exg_generate left splats";
    return r;
  }

  void dispatch(Input in) {
    const uint8_t which = in.take<uint8_t>() % 7;
    const uint8_t mode = in.take<uint8_t>();
    const bool null_a = (mode & 1) != 0, null_b = (mode & 2) != 0, raw = (mode & 4) != 0;
    exg_conditioning* c = nullptr;
    switch (which) {
      case 0: {
        const size_t count = in.take<uint8_t>() % 64;
        const std::vector<uint32_t> xyz = indices(in, 3 * count, raw);
        check(exg_conditioning_from_cells(ctx_, bundle_, null_a ? nullptr : xyz.data(), count, &c), c, coarse_);
        break;
      }
      case 1: {
        const std::vector<float> center = floats(in, 3), half = floats(in, 3), rot = floats(in, 9);
        check(exg_conditioning_from_box(ctx_, bundle_, center.data(), half.data(), null_a ? nullptr : rot.data(), &c), c,
              coarse_);
        break;
      }
      case 2: {
        const size_t verts = in.take<uint8_t>() % 32, index_count = in.take<uint8_t>() % 96;
        const uint32_t fill = raw ? in.take<uint32_t>() : in.take<uint8_t>() % 2u;
        const std::vector<float> pos = floats(in, 3 * verts);
        const std::vector<uint32_t> idx = indices(in, index_count, raw);
        check(exg_fuzz_conditioning_from_mesh(ctx_, bundle_, null_a ? nullptr : pos.data(), verts,
                                              null_b ? nullptr : idx.data(), index_count, fill, &c),
              c, coarse_);
        break;
      }
      case 6: {
        const size_t count = in.take<uint8_t>() % 64;
        const std::vector<float> pos = floats(in, 3 * count);
        check(exg_conditioning_from_points(ctx_, bundle_, null_a ? nullptr : pos.data(), count, &c), c, coarse_);
        break;
      }
      case 3: {
        const uint32_t sx = in.take<uint8_t>() % 65, sz = in.take<uint8_t>() % 65;
        const uint32_t thickness = raw ? in.take<uint32_t>() : in.take<uint8_t>();
        const std::vector<float> h = floats(in, static_cast<size_t>(sx) * sz);
        check(exg_conditioning_from_height_field(ctx_, bundle_, null_a ? nullptr : h.data(), sx, sz, thickness, &c), c,
              coarse_);
        break;
      }
      case 4: {
        uint32_t flags = in.take<uint8_t>();
        if (!(flags & 0x80)) flags &= EXG_BUNDLE_LOAD_COPY;  // mostly known flags
        std::vector<uint64_t> bytes = aligned_copy(in.p, in.n);
        reseal_bundle(reinterpret_cast<uint8_t*>(bytes.data()), in.n);
        exg_bundle* b = nullptr;
        if (exg_bundle_load_memory(ctx_, null_a ? nullptr : bytes.data(), in.n, flags, &b) != EXG_OK) {
          if (b) bad_ = "a failed load left a bundle";
          break;
        }
        if (flags & EXG_BUNDLE_LOAD_COPY) bytes.assign(bytes.size(), ~0ull);  // a copy must not read our bytes again
        exg_bundle_info info{};
        info.struct_size = sizeof info;
        if (exg_bundle_get_info(b, &info) != EXG_OK || !info.credit || !info.licence) bad_ = "exg_bundle_get_info failed";
        const float center[3] = {0, 0, 0}, half[3] = {1, 1, 1};
        if (exg_conditioning_from_box(ctx_, b, center, half, nullptr, &c) == EXG_OK) {
          if (!info.trained && generate(b, c, in, raw) != EXG_ERROR_UNTRAINED_BUNDLE)
            bad_ = "exg_generate ran on an untrained bundle";
          check(EXG_OK, c, info.coarse_resolution);
        }
        exg_bundle_destroy(b);
        break;
      }
      default: {
        const size_t count = 1 + in.take<uint8_t>() % 8;
        const std::vector<uint32_t> xyz = indices(in, 3 * count, false);
        if (exg_conditioning_from_cells(ctx_, bundle_, xyz.data(), count, &c) != EXG_OK) break;
        if (generate(null_a ? nullptr : bundle_, null_b ? nullptr : c, in, raw) == EXG_OK)
          bad_ = "exg_generate ran on the untrained seed bundle";
        exg_conditioning_destroy(c);
        break;
      }
    }
  }

  exg_context* ctx_ = nullptr;
  exg_bundle* bundle_ = nullptr;
  uint32_t coarse_ = 0;
  long live_ = 0;
  const char* bad_ = nullptr;
};

}  // namespace exg::fuzz
