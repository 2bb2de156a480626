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

// S accumulates per channel in two interleaved sets (the j-th co-occupied cell,
// in ascending cell order, goes to set j % 2), then the 16 partial sums are added
// in a fixed order: independent lanes vectorise and hide the add latency, and
// the result is still one well-defined float every search and oracle reproduces.
struct FeatureSum {
  float lane[2][8] = {{0, 0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, 0, 0, 0}};
  int count = 0;
  void add(const float* a, const float* b) {
    float* l = lane[count & 1];
    for (int k = 0; k < 8; ++k) l[k] += a[k] * b[k];
    ++count;
  }
  float total() const {
    float s = 0;
    for (int k = 0; k < 8; ++k) s += lane[0][k] + lane[1][k];
    return s;
  }
};

// The same d, but gives up (returns a value > cutoff) as soon as the cells
// still to add cannot bring it down to cutoff: after every 8 cells, S is at
// most the partial sum + feature_bound * 2 per remaining cell. `co` must be the
// pair's co-occupancy. A returned d <= cutoff is bit-identical to patch_distance.
inline float patch_distance_cutoff(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig, float w, int co,
                                   float feature_bound, float cutoff) {
  const uint64_t* a = &e.table.mask[2 * ie];
  const uint64_t* b = &g.table.mask[2 * ig];
  const int32_t* ce = e.table.cells(ie);
  const int32_t* cg = g.table.cells(ig);
  const float* fe = e.set->features.data();
  const float* fg = g.set->features.data();
  const float first = (1.0f - w) * (1.0f - static_cast<float>(co) / static_cast<float>(kPatchCells));
  FeatureSum sum;
  for (int word = 0; word < 2; ++word) {
    uint64_t bits = a[word] & b[word];
    while (bits) {
      const int c = word * 64 + __builtin_ctzll(bits);
      bits &= bits - 1;
      sum.add(fe + 8 * static_cast<size_t>(ce[c]), fg + 8 * static_cast<size_t>(cg[c]));
      if ((sum.count & 7) == 0 && sum.count < co && cutoff < INFINITY) {
        const float best_s = sum.total() + 2.0f * feature_bound * static_cast<float>(co - sum.count);
        if (first + w * (1.0f - best_s / (2.0f * static_cast<float>(co))) > cutoff + 1e-5f) return 4.0f;
      }
    }
  }
  return distance_from_terms(sum.count, sum.total(), w);
}

// d between exemplar patch ie and generated patch ig (the centres are always
// occupied, so co >= 1): the cut-off version with nothing to cut.
inline float patch_distance(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig, float w) {
  return patch_distance_cutoff(e, ie, g, ig, w, co_occupied(e, ie, g, ig), 1.0f, INFINITY);
}

// Better match: smaller distance, ties to the lower exemplar index.
inline bool better_match(float d, uint32_t e, float best_d, uint32_t best_e) {
  return d < best_d || (d == best_d && e < best_e);
}

}  // namespace exg::patch
