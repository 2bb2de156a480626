// Deterministic random voxel sets with unit-half features, for patch tests.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <vector>

#include "core/random.h"
#include "grid/voxel_set.h"
#include "generate/patch/patch_distance.h"

namespace exg::test {

inline float unit_random(uint64_t seed, uint64_t i) {
  return static_cast<float>(splitmix64(seed * kGoldenGamma + i) >> 40) / 16777216.0f;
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

namespace exg::test {

// A dense "lawn" at resolution r: every column (x, z) filled from the floor up to
// a wavy height (about 4.5 voxels), features varying in clumps of 2x2 columns
// (colour) and with height (semantic). Dense content on which the co-occupancy
// bound prunes little; `seed` changes the clumps and the waves.
inline VoxelSet dense_lawn(uint32_t r, uint64_t seed, uint32_t mean_height = 4) {
  VoxelSet v;
  v.resolution = r;
  std::vector<std::pair<uint32_t, std::array<float, 8>>> cells;
  for (uint32_t z = 0; z < r; ++z)
    for (uint32_t x = 0; x < r; ++x) {
      const float wave = std::sin(0.31f * static_cast<float>(x) + static_cast<float>(seed)) +
                         std::cos(0.23f * static_cast<float>(z) - 0.5f * static_cast<float>(seed));
      const uint32_t h = mean_height + static_cast<uint32_t>(1.0f + wave + unit_random(seed, x + r * z));
      const uint64_t clump = (x / 2) + r * (z / 2);
      for (uint32_t y = 0; y < h && y < r; ++y) {
        std::array<float, 8> f;
        for (uint64_t c = 0; c < 4; ++c) f[c] = unit_random(seed + 11, clump * 4 + c) - 0.3f;
        for (uint64_t c = 0; c < 4; ++c) f[4 + c] = (c == 0 ? static_cast<float>(y) : 1.0f) + 0.3f * unit_random(seed + 13, (x + r * z) * 4 + c);
        for (int hh = 0; hh < 2; ++hh) {
          float n = 0;
          for (int c = 0; c < 4; ++c) n += f[4 * hh + c] * f[4 * hh + c];
          n = std::sqrt(n);
          for (int c = 0; c < 4; ++c) f[4 * hh + c] /= n;
        }
        cells.push_back({VoxelSet::key_of(x, y, z, r), f});
      }
    }
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& c : cells) {
    v.keys.push_back(c.first);
    v.features.insert(v.features.end(), c.second.begin(), c.second.end());
  }
  return v;
}

}  // namespace exg::test

namespace exg::test {

// A set's patch table and index, as the searches take them (`index` must outlive it).
inline patch::PatchSet patch_set_of(const VoxelSet& s, patch::DenseIndex& index) {
  patch::PatchSet p;
  p.set = &s;
  index.build(s);
  p.max_half_norm = patch::max_feature_half_norm(s);
  patch::build_patch_table(s, index, Parallel{}, p.table);
  return p;
}

}  // namespace exg::test
