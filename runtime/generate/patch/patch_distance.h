// The patch distance of sdk/docs/method.md section 5, w = weight of the feature term:
//   d = (1 - w) (1 - 2 co / (ne + ng)) + w (1 - S / (2 co)),
// co = cells occupied in both patches, ne and ng the cells occupied in each (a
// Dice overlap: the paper's 1 - co / 125 rewards an exemplar patch for cells
// the generated one lacks, so denser exemplar patches won and the result drew
// on the exemplar's dense parts out of proportion; see method.md), S = sum
// over the co-occupied cells of the 8-d feature dot product (colour half +
// semantic half), plus the coarse context term when both sides carry
// signatures (coarse_context.h; beyond the paper). Every search computes d
// through patch_distance(), in one fixed order (cells ascending, channels
// ascending), so the exact search, its oracle and the fast search agree to the bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "generate/patch/coarse_context.h"
#include "generate/patch/patch_table.h"

namespace exg::patch {

// A voxel set with its patch table: one side of a search.
struct PatchSet {
  const VoxelSet* set = nullptr;
  PatchTable table;
  // Largest length of a feature half in the set: per-cell dot <= 2 Ke Kg bounds S.
  float max_half_norm = 0;
  // Per voxel, its coarse context signature (coarse_context.h); empty: none.
  // The distance has the context term only when both sides carry signatures.
  std::vector<uint32_t> context;
};

// Length of a feature half (colour: f[0..3], semantic: f[4..7]).
inline float half_norm(const float* f) { return std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] + f[3] * f[3]); }

float max_feature_half_norm(const VoxelSet& set);

inline int co_occupied(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig) {
  const uint64_t* a = &e.table.mask[2 * ie];
  const uint64_t* b = &g.table.mask[2 * ig];
  return __builtin_popcountll(a[0] & b[0]) + __builtin_popcountll(a[1] & b[1]);
}

inline int occupied_cells(const uint64_t* mask) { return __builtin_popcountll(mask[0]) + __builtin_popcountll(mask[1]); }

// `cells` = ne + ng, the two patches' occupied cells together.
inline float occupancy_term(int co, int cells) { return 1.0f - 2.0f * static_cast<float>(co) / static_cast<float>(cells); }

inline float distance_from_terms(int co, int cells, float s, float w) {
  const float cof = static_cast<float>(co);
  return (1.0f - w) * occupancy_term(co, cells) + w * (1.0f - s / (2.0f * cof));
}

// Exact lower bound of d over pairs with `co` co-occupied cells and `cells`
// occupied in the two together.
inline float distance_lower_bound(int co, int cells, float w, float feature_bound) {
  return (1.0f - w) * occupancy_term(co, cells) + w * (1.0f - feature_bound);
}

// S accumulates per channel in two interleaved sets (the j-th co-occupied cell,
// in ascending cell order, goes to set j % 2), then the 16 partial sums are added
// in a fixed order: independent lanes vectorise and hide the add latency, and
// the result is still one well-defined float every search and oracle reproduces.
// Eight floats as one value: element-wise IEEE mul and add, the same bits as
// scalar code, but compiled to two SSE or one AVX instruction.
typedef float Float8 __attribute__((vector_size(32)));

struct FeatureLanes {
  Float8 even = {0, 0, 0, 0, 0, 0, 0, 0};
  Float8 odd = {0, 0, 0, 0, 0, 0, 0, 0};
  float total() const {
    float s = 0;
    for (int k = 0; k < 8; ++k) s += even[k] + odd[k];
    return s;
  }
  // The partial sum in a shallow tree: it differs from total() by a few ulps,
  // which the cut-off's slack absorbs, and costs a third of the latency.
  float estimate() const {
    const Float8 t = even + odd;
    return ((t[0] + t[1]) + (t[2] + t[3])) + ((t[4] + t[5]) + (t[6] + t[7]));
  }
};

inline void add_products(Float8& lane, const float* a, const float* b) {
  Float8 x, y;
  std::memcpy(&x, a, sizeof x);
  std::memcpy(&y, b, sizeof y);
  lane += x * y;
}

// d over the co-occupied cells of masks a & b (co of them; a and b give ne and ng), the features of
// cell c coming from ex_cell(c) and gen_cell(c). Gives up (returns 4, more
// than any d) once the cells still to add cannot lift S to s_needed: S is at
// most the partial sum + remaining_bound[cells still to add], checked every 4
// cells up to 16 (most losers go there) and every 8 beyond (dense patches).
// s_needed = -inf never gives up. A d it returns is bit-identical to
// patch_distance.
template <class ExCell, class GenCell>
inline float distance_cutoff(const uint64_t* a, const uint64_t* b, ExCell ex_cell, GenCell gen_cell, float w, int co,
                             const float* remaining_bound, float s_needed) {
  // Cells in ascending order, alternately into the even and odd lanes, with
  // both lanes in registers (a lane picked by index would live in memory).
  uint64_t low = a[0] & b[0], high = a[1] & b[1];
  auto next_cell = [&]() {
    int c;
    if (low) {
      c = __builtin_ctzll(low);
      low &= low - 1;
    } else {
      c = 64 + __builtin_ctzll(high);
      high &= high - 1;
    }
    return c;
  };
  FeatureLanes sum;
  for (int i = 0; i < co;) {
    const int c0 = next_cell();
    add_products(sum.even, ex_cell(c0), gen_cell(c0));
    if (++i == co) break;
    const int c1 = next_cell();
    add_products(sum.odd, ex_cell(c1), gen_cell(c1));
    ++i;
    if ((i & 3) == 0 && (i < 16 || (i & 7) == 0) && i < co && sum.estimate() + remaining_bound[co - i] < s_needed) return 4.0f;
  }
  return distance_from_terms(co, occupied_cells(a) + occupied_cells(b), sum.total(), w);
}

// Cell accessors for distance_cutoff: a patch's features through its voxel
// indices, or a dense copy (cell c at 8 c). Plain structs defined here, outside
// any wider-target region: a lambda written inside one (cpu_dispatch.h) gets
// that target, so GCC cannot inline it into this baseline template and called
// it out of line (18% of the exact search's time).
struct IndexedCells {
  const float* features;
  const int32_t* cells;
  const float* operator()(int c) const { return features + 8 * static_cast<size_t>(cells[c]); }
};
struct DenseCells {
  const float* dense;
  const float* operator()(int c) const { return dense + 8 * c; }
};

inline constexpr float kNoRemainingBound[kPatchCells + 1] = {};  // with s_needed = -inf: never read as a bound

// The coarse context term of a pair (0 unless both sets carry signatures),
// added last to the fine distance by every search, so all agree to the bit.
inline float pair_context(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig, float w) {
  if (e.context.empty() || g.context.empty()) return 0.0f;
  return context_term(e.context[ie], g.context[ig], 1.0f - w);
}

// d between exemplar patch ie and generated patch ig (the centres are always
// occupied, so co >= 1).
inline float patch_distance(const PatchSet& e, size_t ie, const PatchSet& g, size_t ig, float w) {
  const int32_t* ce = e.table.cells(ie);
  const int32_t* cg = g.table.cells(ig);
  const float* fe = e.set->features.data();
  const float* fg = g.set->features.data();
  return distance_cutoff(&e.table.mask[2 * ie], &g.table.mask[2 * ig],
                         IndexedCells{fe, ce}, IndexedCells{fg, cg}, w, co_occupied(e, ie, g, ig),
                         kNoRemainingBound, -INFINITY) +
         pair_context(e, ie, g, ig, w);
}

// Better match: smaller distance, ties to the lower exemplar index.
inline bool better_match(float d, uint32_t e, float best_d, uint32_t best_e) {
  return d < best_d || (d == best_d && e < best_e);
}

}  // namespace exg::patch
