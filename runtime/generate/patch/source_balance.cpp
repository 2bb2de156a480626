#include "generate/patch/source_balance.h"

#include <algorithm>


namespace exg::patch {

namespace {
constexpr float kBoundSlack = 1e-5f;
}  // namespace

Status nearest_to_result(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par, std::vector<float>& r) {
  // The exact search with the roles swapped: exemplar patches are the queries.
  std::vector<uint32_t> nearest;
  return search_exact(gen, ex, w, par, nearest, r);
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
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(G, static_cast<size_t>(b + 1) * kBlock);
    for (size_t g = static_cast<size_t>(b) * kBlock; g < end; ++g) {
      uint32_t best_e = match[g] < E ? match[g] : 0;
      float best_d = patch_distance(ex, best_e, gen, g, w);
      float best = best_d * scale[best_e];
      const double slack = 1e-4;  // float rounding of the scaled values; the window only shrinks the scan
      const double bw = best + slack;
      const double r_hi = bw < 1 ? alpha * bw / (1 - bw) + slack : 1e30;
      for (size_t k = 0; k < E && sorted_r[k] <= r_hi; ++k) {
        const uint32_t e = by_r[k];
        // d >= its co-occupancy bound, so the scaled bound prunes exactly.
        const int cells = occupied_cells(&ex.table.mask[2 * static_cast<size_t>(e)]) + occupied_cells(&gen.table.mask[2 * g]);
        if (distance_lower_bound(co_occupied(ex, e, gen, g), cells, w, feature_bound) * scale[e] > best + kBoundSlack)
          continue;
        const float d = patch_distance(ex, e, gen, g, w);
        const float v = d * scale[e];
        if (better_match(v, e, best, best_e)) best = v, best_e = e, best_d = d;
      }
      match[g] = best_e;
      dist[g] = best_d;
    }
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
    EXG_RETURN_IF_ERROR(nearest_to_result(ex, gen, w, par, r));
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
