// FNV-1a over every array of a C API result: equal hashes mean equal bytes
// (tests compare results across threads, caches and placements with it).
#pragma once

#include <excellgen/excellgen.h>

#include <cstddef>
#include <cstdint>

namespace exg::test {

inline uint64_t hash_splats(const exg_splats* s) {
  exg_splats_data d;
  if (exg_splats_view(s, &d) != EXG_OK) return 0;
  uint64_t h = 1469598103934665603ull;
  auto eat = [&](const float* p, size_t n) {
    const unsigned char* b = reinterpret_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n * sizeof(float); ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  eat(d.positions, 3 * d.count);
  eat(d.log_scales, 3 * d.count);
  eat(d.rotations, 4 * d.count);
  eat(d.opacity_logits, d.count);
  eat(d.sh, 3 * static_cast<size_t>((d.sh_degree + 1) * (d.sh_degree + 1)) * d.count);
  return h;
}

}  // namespace exg::test
