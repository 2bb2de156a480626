// The patch distance of METHOD.md section 5, w = weight of the feature term:
//   d = (1 - w) (1 - co / 125) + w (1 - S / (2 co)),
// co = cells occupied in both patches, S = sum over those cells of the 8-d
// feature dot product (colour half + semantic half). Every search computes d
// through patch_distance(), in one fixed order (cells ascending, channels
// ascending), so the exact search, its oracle and the fast search agree to the bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "patch/patch_table.h"

namespace exg::patch {

// A voxel set with its patch table: one side of a search.
struct PatchSet {
  const VoxelSet* set = nullptr;
  PatchTable table;
  // Largest length of a feature half in the set: per-cell dot <= 2 Ke Kg bounds S.
  float max_half_norm = 0;
};

float max_feature_half_norm(const VoxelSet& set);

inline int co_occupied(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig) {
  const uint64_t* a = &e.table.mask[2 * ie];
  const uint64_t* b = &g.table.mask[2 * ig];
  return __builtin_popcountll(a[0] & b[0]) + __builtin_popcountll(a[1] & b[1]);
}

inline float distance_from_terms(int co, float s, float w) {
  const float cof = static_cast<float>(co);
  return (1.0f - w) * (1.0f - cof / static_cast<float>(kPatchCells)) + w * (1.0f - s / (2.0f * cof));
}

// Exact lower bound of d over all pairs with `co` co-occupied cells.
inline float distance_lower_bound(int co, float w, float feature_bound) {
  return (1.0f - w) * (1.0f - static_cast<float>(co) / static_cast<float>(kPatchCells)) + w * (1.0f - feature_bound);
}

inline float dot8(const float* a, const float* b) {
  float s = a[0] * b[0];
  for (int k = 1; k < 8; ++k) s += a[k] * b[k];
  return s;
}

// d between exemplar patch ie and generated patch ig (the centres are always
// occupied, so co >= 1).
inline float patch_distance(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig, float w) {
  const uint64_t* a = &e.table.mask[2 * ie];
  const uint64_t* b = &g.table.mask[2 * ig];
  const int32_t* ce = e.table.cells(ie);
  const int32_t* cg = g.table.cells(ig);
  const float* fe = e.set->features.data();
  const float* fg = g.set->features.data();
  float s = 0;
  int co = 0;
  for (int word = 0; word < 2; ++word) {
    uint64_t bits = a[word] & b[word];
    while (bits) {
      const int c = word * 64 + __builtin_ctzll(bits);
      bits &= bits - 1;
      s += dot8(fe + 8 * static_cast<size_t>(ce[c]), fg + 8 * static_cast<size_t>(cg[c]));
      ++co;
    }
  }
  return distance_from_terms(co, s, w);
}

// Better match: smaller distance, ties to the lower exemplar index.
inline bool better_match(float d, uint32_t e, float best_d, uint32_t best_e) {
  return d < best_d || (d == best_d && e < best_e);
}

}  // namespace exg::patch
