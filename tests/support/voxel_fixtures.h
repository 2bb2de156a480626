// Deterministic random voxel sets with unit-half features, for patch tests.
#pragma once

#include <cmath>

#include "core/random.h"
#include "grid/voxel_set.h"

namespace exg::test {

inline float unit_random(uint64_t seed, uint64_t i) {
  return static_cast<float>(splitmix64(seed * 0x9E3779B97F4A7C15ull + i) >> 40) / 16777216.0f;
}

// Voxels of an r^3 grid occupied with probability `density`; features random
// with each half of length 1. `few_colours` draws features from 3 prototypes
// so many patches tie exactly (exercises the lower-index tie rule).
inline VoxelSet random_voxels(uint32_t r, float density, uint64_t seed, bool few_colours) {
  VoxelSet v;
  v.resolution = r;
  for (uint32_t k = 0; k < r * r * r; ++k) {
    if (unit_random(seed, k) >= density) continue;
    v.keys.push_back(k);
    float f[8];
    const uint64_t base = few_colours ? (k % 3) : k;
    for (uint64_t c = 0; c < 8; ++c) f[c] = unit_random(seed + 7, base * 8 + c) - 0.5f;
    for (int h = 0; h < 2; ++h) {
      float n = 0;
      for (int c = 0; c < 4; ++c) n += f[4 * h + c] * f[4 * h + c];
      n = std::sqrt(n);
      for (int c = 0; c < 4; ++c) f[4 * h + c] /= n;
    }
    v.features.insert(v.features.end(), f, f + 8);
  }
  return v;
}

}  // namespace exg::test
