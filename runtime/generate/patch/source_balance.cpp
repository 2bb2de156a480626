#include "generate/patch/source_balance.h"

#include <algorithm>
#include <cmath>

#include "core/cpu_dispatch.h"


namespace exg::patch {

namespace {
constexpr float kBoundSlack = 1e-5f;

// What the balanced scan reads (match and dist: the hints in, the result out).
struct Scan {
  const PatchSet* ex;
  const PatchSet* gen;
  float w, alpha, feature_bound;
  const uint32_t* by_r;     // exemplar patches by r ascending
  const float* sorted_r;    // their r
  const float* scale;       // 1 / (alpha + r_e) by exemplar index
  // By position in by_r (the scan reads these in order, not gathered by index):
  const uint64_t* sorted_mask;    // the patch masks, two words each
  const int* sorted_occupied;     // occupied cells
  const float* sorted_scale;      // 1 / (alpha + r_e)
  const uint32_t* sorted_context; // context signatures (empty when the search has no context term)
  const float* remaining;   // [m]: the most m co-occupied cells can add to S (2 feature_bound each)
  uint32_t* match;
  float* dist;
};

#define EXG_KERNEL_FILE "generate/patch/source_balance_kernels.inc"
#include "core/hot_kernels.inc"
}  // namespace

Status nearest_to_result(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par, std::vector<float>& r,
                         const std::vector<uint32_t>* hint) {
  // The exact search with the roles swapped: exemplar patches are the queries.
  std::vector<uint32_t> nearest;
  return search_exact(gen, ex, w, par, nearest, r, nullptr, nullptr, hint);
}

Status balanced_sources(const PatchSet& ex, const PatchSet& gen, float w, float alpha, const std::vector<float>& r,
                        const Parallel& par, std::vector<uint32_t>& match, std::vector<float>& dist) {
  if (ex.set == nullptr || gen.set == nullptr || ex.table.size() != ex.set->size() || gen.table.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "source balance: patch tables do not match their sets");
  const size_t G = gen.set->size(), E = ex.set->size();
  if (r.size() != E || match.size() != G)
    return Status(StatusCode::invalid_argument, "source balance: one r per exemplar voxel and one hint per generated voxel");
  if (!(alpha > 0)) return Status(StatusCode::invalid_argument, "source balance: alpha must be positive");
  // Candidates by r ascending: d(g, e) >= r_e (r_e is e's distance to the
  // nearest generated patch), so e needs r_e / (alpha + r_e) <= B, the best
  // scaled value so far, i.e. r_e <= alpha B / (1 - B): the scan stops there.
  std::vector<uint32_t> by_r(E);
  for (uint32_t e = 0; e < E; ++e) by_r[e] = e;
  std::sort(by_r.begin(), by_r.end(), [&](uint32_t a, uint32_t b) { return r[a] < r[b] || (r[a] == r[b] && a < b); });
  std::vector<float> sorted_r(E), scale(E);
  for (size_t k = 0; k < E; ++k) sorted_r[k] = r[by_r[k]];
  for (size_t e = 0; e < E; ++e) scale[e] = 1.0f / (alpha + r[e]);
  const float feature_bound = ex.max_half_norm * gen.max_half_norm * (1.0f + 1e-5f);
  dist.resize(G);
  constexpr uint32_t kBlock = 64;
  const uint32_t blocks = static_cast<uint32_t>((G + kBlock - 1) / kBlock);
  const bool context = !ex.context.empty() && !gen.context.empty();
  std::vector<uint64_t> sorted_mask(2 * E);
  std::vector<int> sorted_occupied(E);
  std::vector<float> sorted_scale(E);
  std::vector<uint32_t> sorted_context(context ? E : 0);
  for (size_t k = 0; k < E; ++k) {
    const uint32_t e = by_r[k];
    sorted_mask[2 * k] = ex.table.mask[2 * static_cast<size_t>(e)];
    sorted_mask[2 * k + 1] = ex.table.mask[2 * static_cast<size_t>(e) + 1];
    sorted_occupied[k] = occupied_cells(&sorted_mask[2 * k]);
    sorted_scale[k] = scale[e];
    if (context) sorted_context[k] = ex.context[e];
  }
  float remaining[kPatchCells + 1];
  for (int m = 0; m <= kPatchCells; ++m) remaining[m] = 2.0f * feature_bound * static_cast<float>(m) * (1.0f + 1e-5f) + 1e-6f;
  const Scan scan{&ex,
                  &gen,
                  w,
                  alpha,
                  feature_bound,
                  by_r.data(),
                  sorted_r.data(),
                  scale.data(),
                  sorted_mask.data(),
                  sorted_occupied.data(),
                  sorted_scale.data(),
                  context ? sorted_context.data() : nullptr,
                  remaining,
                  match.data(),
                  dist.data()};
  auto* kernel = hot_kernel_level() >= 1 ? kernel_hot::scan_range : kernel_base::scan_range;
  par.for_each(blocks, [&](uint32_t b) {
    kernel(scan, static_cast<size_t>(b) * kBlock, std::min(G, static_cast<size_t>(b + 1) * kBlock));
  });
  return Status::ok_status();
}

// alpha: `strength` times the median of r (how far the result's patches
// typically are from the exemplar's), so the balance adapts to each exemplar.
float balance_alpha(std::vector<float> r, float strength) {
  if (r.empty()) return strength;
  std::nth_element(r.begin(), r.begin() + static_cast<std::ptrdiff_t>(r.size() / 2), r.end());
  return strength * std::max(r[r.size() / 2], 1e-6f);
}

Status balance_sources(const PatchSet& ex, const DenseIndex& ex_index, const PatchSet& gen, const DenseIndex& gen_index,
                       float w, float strength, SearchMode mode, const FastSearchParams& fast, const Parallel& par,
                       std::vector<uint32_t>& match, std::vector<float>& dist) {
  if (!(strength > 0)) return Status(StatusCode::invalid_argument, "source balance: the strength must be positive");
  std::vector<float> r;
  if (mode == SearchMode::exact) {
    // A cold PatchMatch the other way gives the reverse exact search its hints
    // (as patch consistency's first iteration does): the same r, found faster.
    std::vector<uint32_t> hint;
    std::vector<float> unused;
    EXG_RETURN_IF_ERROR(search_fast(gen, gen_index, ex, ex_index, w, FastSearchParams(), 0xBA1C, par, hint, unused));
    EXG_RETURN_IF_ERROR(nearest_to_result(ex, gen, w, par, r, &hint));
    return balanced_sources(ex, gen, w, balance_alpha(r, strength), r, par, match, dist);
  }
  // PatchMatch both ways; the forward search starts from the plain matching,
  // which the hubs dominate, so it gets more rounds and global draws than a
  // patch-consistency iteration to find its way out of them.
  FastSearchParams f = fast;
  f.rounds = f.cold_rounds = std::max(fast.rounds, 8u);
  f.random_global = std::max(fast.random_global, 8u);
  std::vector<uint32_t> reverse;  // cold start: the exemplar side has no earlier matching
  EXG_RETURN_IF_ERROR(search_fast(gen, gen_index, ex, ex_index, w, f, 0xBA1A, par, reverse, r));
  const float alpha = balance_alpha(r, strength);
  std::vector<float> scale(r.size());
  for (size_t e = 0; e < r.size(); ++e) scale[e] = 1.0f / (alpha + r[e]);
  return search_fast(ex, ex_index, gen, gen_index, w, f, 0xBA1B, par, match, dist, nullptr, &scale);
}

}  // namespace exg::patch
