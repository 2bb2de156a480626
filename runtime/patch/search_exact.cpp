#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

#include "core/cpu_dispatch.h"
#include "patch/search.h"

namespace exg::patch {
namespace {

// Slack on the bound against float rounding of d (d values are O(1), their
// rounding error O(1e-7)): a candidate is skipped only when it cannot tie.
constexpr float kBoundSlack = 1e-5f;
// Queries scanned together: each exemplar patch (mask, neighbour row) is read
// once per block instead of once per query, and the block's dense query
// features (4 KB each) stay in L2.
constexpr uint32_t kQueryBlock = 32;

struct HalfNorms {
  float colour = 0, semantic = 0;
  void include(const float* f) {
    colour = std::max(colour, std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] + f[3] * f[3]));
    semantic = std::max(semantic, std::sqrt(f[4] * f[4] + f[5] * f[5] + f[6] * f[6] + f[7] * f[7]));
  }
};

struct Query {
  size_t g = 0;
  uint64_t mask[2] = {0, 0};
  float feature_bound = 0;  // a cell's dot product is at most 2 feature_bound for this query
  float best = 3.0f;
  uint32_t best_e = 0;
  int threshold = 1;  // smallest co whose lower bound can still reach best
};

int min_useful_co(float best, float w, float feature_bound) {
  int co = 1;
  while (co <= kPatchCells && distance_lower_bound(co, w, feature_bound) > best + kBoundSlack) ++co;
  return co;
}

EXG_HOT_KERNEL uint32_t most_co_occupied(const PatchSet& ex, const uint64_t* mask) {
  uint32_t arg = 0;
  int most = -1;
  const uint64_t* em = ex.table.mask.data();
  for (uint32_t e = 0; e < ex.table.size(); ++e) {
    const int co = __builtin_popcountll(em[2 * e] & mask[0]) + __builtin_popcountll(em[2 * e + 1] & mask[1]);
    if (co > most) most = co, arg = e;
  }
  return arg;
}

// Every exemplar patch against the block's queries: co-occupancy bound, then
// the distance with a cut-off at the query's best so far. Returns pairs scored.
EXG_HOT_KERNEL uint64_t scan_exemplar(const PatchSet& ex, float w, Query* queries, uint32_t n, const float* dense) {
  uint64_t scored = 0;
  const size_t E = ex.set->size();
  const uint64_t* em = ex.table.mask.data();
  const float* fe = ex.set->features.data();
  for (uint32_t e = 0; e < E; ++e) {
    const uint64_t* a = em + 2 * static_cast<size_t>(e);
    const int32_t* ce = ex.table.cells(e);
    for (uint32_t k = 0; k < n; ++k) {
      Query& q = queries[k];
      const int co = __builtin_popcountll(a[0] & q.mask[0]) + __builtin_popcountll(a[1] & q.mask[1]);
      if (co < q.threshold) continue;  // the bound says it cannot win or tie
      ++scored;
      const float* qf = dense + static_cast<size_t>(k) * kPatchCells * 8;
      const float d = distance_cutoff(
          a, q.mask, [&](int c) { return fe + 8 * static_cast<size_t>(ce[c]); }, [&](int c) { return qf + 8 * c; }, w,
          co, q.feature_bound, q.best);
      if (better_match(d, e, q.best, q.best_e)) {
        q.best = d, q.best_e = e;
        q.threshold = min_useful_co(q.best, w, q.feature_bound);
      }
    }
  }
  return scored;
}

}  // namespace

Status search_exact(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par,
                    std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats,
                    const std::vector<uint8_t>* known, const std::vector<uint32_t>* hint) {
  if (ex.set == nullptr || gen.set == nullptr || ex.table.size() != ex.set->size() || gen.table.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "patch search: patch tables do not match their sets");
  if (ex.set->size() == 0) return Status(StatusCode::invalid_argument, "patch search: the exemplar has no voxels");
  if (!(w >= 0 && w <= 1)) return Status(StatusCode::invalid_argument, "patch search: weight w must be in [0, 1]");
  const size_t E = ex.set->size(), G = gen.set->size();
  if (known != nullptr && (known->size() != G || match.size() != G || dist.size() != G))
    return Status(StatusCode::invalid_argument, "patch search: known matches need one entry per generated voxel");
  if (hint != nullptr && hint->size() != G)
    return Status(StatusCode::invalid_argument, "patch search: hints need one entry per generated voxel");
  if (known == nullptr) {
    match.assign(G, 0);
    dist.assign(G, 0);
  }
  HalfNorms ex_norms;
  for (size_t e = 0; e < E; ++e) ex_norms.include(&ex.set->features[8 * e]);
  const uint32_t blocks = static_cast<uint32_t>((G + kQueryBlock - 1) / kQueryBlock);
  std::atomic<uint64_t> scored{0}, bounded{0};
  par.for_each(blocks, [&](uint32_t b) {
    // Dense copies of the block's query patches: cell c's features at 8 c (zeros where empty).
    std::unique_ptr<float[]> dense(new float[kQueryBlock * kPatchCells * 8]);
    Query queries[kQueryBlock];
    uint32_t n = 0;
    const size_t end = std::min(G, static_cast<size_t>(b + 1) * kQueryBlock);
    for (size_t g = static_cast<size_t>(b) * kQueryBlock; g < end; ++g) {
      if (known != nullptr && (*known)[g]) continue;
      Query& q = queries[n];
      float* qf = &dense[static_cast<size_t>(n) * kPatchCells * 8];
      std::fill(qf, qf + kPatchCells * 8, 0.0f);
      const int32_t* cg = gen.table.cells(g);
      HalfNorms norms;
      for (int c = 0; c < kPatchCells; ++c)
        if (cg[c] >= 0) {
          const float* f = &gen.set->features[8 * static_cast<size_t>(cg[c])];
          std::copy_n(f, 8, qf + 8 * c);
          norms.include(f);
        }
      q = Query();
      q.g = g;
      q.mask[0] = gen.table.mask[2 * g];
      q.mask[1] = gen.table.mask[2 * g + 1];
      q.feature_bound = 0.5f * (ex_norms.colour * norms.colour + ex_norms.semantic * norms.semantic) * (1.0f + 1e-5f);
      // A good first candidate (the previous iteration's or PatchMatch's match)
      // tightens the bound and the cut-off from the start; it cannot change the
      // result, which is the argmin over every exemplar patch either way.
      // Without a hint, the most co-occupied exemplar patch stands in for one.
      uint32_t first = hint != nullptr && (*hint)[g] < E ? (*hint)[g] : most_co_occupied(ex, q.mask);
      q.best = patch_distance(ex, first, gen, g, w);
      q.best_e = first;
      q.threshold = min_useful_co(q.best, w, q.feature_bound);
      ++n;
    }
    const uint64_t local_scored = scan_exemplar(ex, w, queries, n, dense.get());
    for (uint32_t k = 0; k < n; ++k) {
      match[queries[k].g] = queries[k].best_e;
      dist[queries[k].g] = queries[k].best;
    }
    scored.fetch_add(local_scored, std::memory_order_relaxed);
    bounded.fetch_add(static_cast<uint64_t>(n) * E, std::memory_order_relaxed);
  });
  if (stats) {
    stats->pairs_bounded += bounded.load();
    stats->pairs_scored += scored.load();
  }
  return Status();
}

}  // namespace exg::patch
