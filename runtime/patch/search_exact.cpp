#include <algorithm>
#include <atomic>

#include "patch/search.h"

namespace exg::patch {
namespace {

// Slack on the bound against float rounding of d (d values are O(1), their
// rounding error O(1e-7)): a candidate is skipped only when it cannot tie.
constexpr float kBoundSlack = 1e-5f;

}  // namespace

Status search_exact(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par,
                    std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats,
                    const std::vector<uint8_t>* known) {
  if (ex.set == nullptr || gen.set == nullptr || ex.table.size() != ex.set->size() || gen.table.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "patch search: patch tables do not match their sets");
  if (ex.set->size() == 0) return Status(StatusCode::invalid_argument, "patch search: the exemplar has no voxels");
  if (!(w >= 0 && w <= 1)) return Status(StatusCode::invalid_argument, "patch search: weight w must be in [0, 1]");
  const size_t E = ex.set->size(), G = gen.set->size();
  if (known != nullptr && (known->size() != G || match.size() != G || dist.size() != G))
    return Status(StatusCode::invalid_argument, "patch search: known matches need one entry per generated voxel");
  if (known == nullptr) {
    match.assign(G, 0);
    dist.assign(G, 0);
  }
  const float feature_bound = ex.max_half_norm * gen.max_half_norm * (1.0f + 1e-5f);
  // Smallest co whose bound can still reach distance `best`: lb(co) <= best + slack.
  auto min_useful_co = [&](float best) {
    int co = 1;
    while (co <= kPatchCells && distance_lower_bound(co, w, feature_bound) > best + kBoundSlack) ++co;
    return co;
  };
  constexpr uint32_t kBlock = 64;
  const uint32_t blocks = static_cast<uint32_t>((G + kBlock - 1) / kBlock);
  std::atomic<uint64_t> scored{0}, bounded{0};
  par.for_each(blocks, [&](uint32_t b) {
    std::vector<uint8_t> co(E);
    std::vector<uint32_t> order(E);
    uint64_t local_scored = 0, local_bounded = 0;
    const size_t end = std::min(G, static_cast<size_t>(b + 1) * kBlock);
    for (size_t g = static_cast<size_t>(b) * kBlock; g < end; ++g) {
      if (known != nullptr && (*known)[g]) continue;
      local_bounded += E;
      const uint64_t m0 = gen.table.mask[2 * g], m1 = gen.table.mask[2 * g + 1];
      const uint64_t* em = ex.table.mask.data();
      int max_co = 0;
      for (size_t e = 0; e < E; ++e) {
        const int c = __builtin_popcountll(em[2 * e] & m0) + __builtin_popcountll(em[2 * e + 1] & m1);
        co[e] = static_cast<uint8_t>(c);
        max_co = std::max(max_co, c);
      }
      // Candidates in decreasing co-occupancy (counting sort, index order within a
      // bin): the best match is usually found among the first, which raises the
      // bound's threshold early and lets the cut-off stop poor candidates soon.
      uint32_t start[kPatchCells + 2] = {};
      for (size_t e = 0; e < E; ++e) ++start[kPatchCells - co[e] + 1];
      for (int c = 1; c <= kPatchCells + 1; ++c) start[c] += start[c - 1];
      for (size_t e = 0; e < E; ++e) order[start[kPatchCells - co[e]]++] = static_cast<uint32_t>(e);
      float best = 3.0f;
      uint32_t best_e = 0;
      int threshold = 1;
      for (size_t k = 0; k < E; ++k) {
        const uint32_t e = order[k];
        if (co[e] < threshold) break;  // every later candidate has smaller co: none can win or tie
        const float d = patch_distance_cutoff(ex, e, gen, g, w, co[e], feature_bound, best);
        ++local_scored;
        if (better_match(d, e, best, best_e)) {
          best = d, best_e = e;
          threshold = min_useful_co(best);
        }
      }
      (void)max_co;
      match[g] = best_e;
      dist[g] = best;
    }
    scored.fetch_add(local_scored, std::memory_order_relaxed);
    bounded.fetch_add(local_bounded, std::memory_order_relaxed);
  });
  if (stats) {
    stats->pairs_bounded += bounded.load();
    stats->pairs_scored += scored.load();
  }
  return Status();
}

}  // namespace exg::patch
