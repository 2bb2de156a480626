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
    colour = std::max(colour, half_norm(f));
    semantic = std::max(semantic, half_norm(f + 4));
  }
};

struct Query {
  size_t g = 0;
  uint64_t mask[2] = {0, 0};
  float feature_bound = 0;  // a cell's dot product is at most 2 feature_bound for this query
  float best = 3.0f;
  uint32_t best_e = 0;
  // top[m]: the sum of the m largest per-cell dot bounds over the query's
  // cells (any m co-occupied cells add at most this to S); top_other[m]: the
  // same without the centre cell.
  float top[kPatchCells + 1];
  float top_other[kPatchCells + 1];
  // need[co]: the smallest centre dot with which a candidate of that co can
  // still reach best (S <= centre dot + top_other[co - 1]); +inf where the
  // co-occupancy bound alone rules the candidate out.
  float need[kPatchCells + 1];
  // s_needed[co]: the S a candidate of that co needs to reach best (the cut-off).
  float s_needed[kPatchCells + 1];

  // cell_bound[c]: an upper bound of cell c's dot product with any exemplar feature (0 where empty).
  void set_cell_bounds(const float* cell_bound) {
    float sorted[kPatchCells];
    for (int pass = 0; pass < 2; ++pass) {
      int n = 0;
      for (int c = 0; c < kPatchCells; ++c)
        if (cell_bound[c] > 0 && (pass == 0 || c != kPatchCentre)) sorted[n++] = cell_bound[c];
      std::sort(sorted, sorted + n, [](float x, float y) { return x > y; });
      float* t = pass == 0 ? top : top_other;
      double sum = 0;
      t[0] = 0;
      for (int m = 1; m <= kPatchCells; ++m) {
        if (m <= n) sum += sorted[m - 1];
        t[m] = static_cast<float>(sum);
      }
    }
  }
  void set_best(float d, uint32_t e, float w) {
    best = d, best_e = e;
    for (int co = 1; co <= kPatchCells; ++co) {
      // d <= best + slack  <=>  S >= 2 co (first(co) + w - best - slack) / w; in double, less a margin for rounding.
      const double first = (1.0 - w) * (1.0 - co / static_cast<double>(kPatchCells));
      const double s = w > 0 ? 2.0 * co * (first + w - best - kBoundSlack) / w - 1e-5 * co : -INFINITY;
      s_needed[co] = static_cast<float>(s);
      const bool ruled_out = distance_lower_bound(co, w, feature_bound) > best + kBoundSlack || s > top[co];
      need[co] = ruled_out ? INFINITY : static_cast<float>(s - top_other[co - 1]);
    }
  }
};

// A block's working set: its queries and their dense patch features.
struct BlockScratch {
  float dense[kQueryBlock * kPatchCells * 8];
  Query queries[kQueryBlock];
};

// The first candidate of a query without a hint: the most co-occupied exemplar patch.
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

// Every exemplar patch against the block's queries: co-occupancy bound, then a
// screen on the centre cell alone (always co-occupied: S <= centre dot + 2 Kq
// per other cell), then the distance with a cut-off at the query's best so far.
// The centre dots of all the block's queries come from one vector pass per
// exemplar patch over the queries' centre features laid out channel-major.
// Returns the pairs scored.
EXG_HOT_KERNEL uint64_t scan_exemplar(const PatchSet& ex, float w, Query* queries, uint32_t n, const float* dense) {
  constexpr uint32_t kVectors = kQueryBlock / 8;
  Float8 centres[8][kVectors];
  for (int c = 0; c < 8; ++c)
    for (uint32_t k = 0; k < kQueryBlock; ++k)
      centres[c][k / 8][k % 8] = k < n ? dense[static_cast<size_t>(k) * kPatchCells * 8 + 8 * kPatchCentre + c] : 0.0f;
  uint64_t scored = 0;
  const size_t E = ex.set->size();
  const uint64_t* em = ex.table.mask.data();
  const float* fe = ex.set->features.data();
  for (uint32_t e = 0; e < E; ++e) {
    const uint64_t* a = em + 2 * static_cast<size_t>(e);
    const int32_t* ce = ex.table.cells(e);
    const float* centre = fe + 8 * static_cast<size_t>(e);
    Float8 dots[kVectors];
    for (uint32_t v = 0; v < kVectors; ++v) {
      dots[v] = centre[0] * centres[0][v];
      for (int c = 1; c < 8; ++c) dots[v] += centre[c] * centres[c][v];
    }
    for (uint32_t k = 0; k < n; ++k) {
      Query& q = queries[k];
      const int co = __builtin_popcountll(a[0] & q.mask[0]) + __builtin_popcountll(a[1] & q.mask[1]);
      if (dots[k / 8][k % 8] < q.need[co]) continue;  // the bounds say it cannot win or tie
      ++scored;
      const float* qf = dense + static_cast<size_t>(k) * kPatchCells * 8;
      const float d = distance_cutoff(
          a, q.mask, [&](int c) { return fe + 8 * static_cast<size_t>(ce[c]); }, [&](int c) { return qf + 8 * c; }, w,
          co, q.top, q.s_needed[co]);
      if (better_match(d, e, q.best, q.best_e)) q.set_best(d, e, w);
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
    // About 160 KB a block: kept per thread (host job systems may run tasks on
    // small stacks, and a fresh allocation this size would fault its pages in
    // again for every block).
    thread_local std::unique_ptr<BlockScratch> scratch;
    if (!scratch) scratch.reset(new BlockScratch);
    float* dense = scratch->dense;
    Query* queries = scratch->queries;
    uint32_t n = 0;
    const size_t end = std::min(G, static_cast<size_t>(b + 1) * kQueryBlock);
    for (size_t g = static_cast<size_t>(b) * kQueryBlock; g < end; ++g) {
      if (known != nullptr && (*known)[g]) continue;
      Query& q = queries[n];
      float* qf = dense + static_cast<size_t>(n) * kPatchCells * 8;
      std::fill(qf, qf + kPatchCells * 8, 0.0f);
      const int32_t* cg = gen.table.cells(g);
      HalfNorms norms;
      float cell_bound[kPatchCells];
      for (int c = 0; c < kPatchCells; ++c) {
        cell_bound[c] = 0;
        if (cg[c] < 0) continue;
        const float* f = &gen.set->features[8 * static_cast<size_t>(cg[c])];
        std::copy_n(f, 8, qf + 8 * c);
        HalfNorms cell;
        cell.include(f);
        norms.include(f);
        // Cauchy-Schwarz per half, with a margin for the float sums of S.
        cell_bound[c] = (ex_norms.colour * cell.colour + ex_norms.semantic * cell.semantic) * (1.0f + 1e-5f) + 1e-30f;
      }
      q = Query();
      q.set_cell_bounds(cell_bound);
      q.g = g;
      q.mask[0] = gen.table.mask[2 * g];
      q.mask[1] = gen.table.mask[2 * g + 1];
      q.feature_bound = 0.5f * (ex_norms.colour * norms.colour + ex_norms.semantic * norms.semantic) * (1.0f + 1e-5f);
      // A good first candidate (the previous iteration's or PatchMatch's match)
      // tightens the bound and the cut-off from the start; it cannot change the
      // result, which is the argmin over every exemplar patch either way.
      uint32_t first = hint != nullptr && (*hint)[g] < E ? (*hint)[g] : most_co_occupied(ex, q.mask);
      q.set_best(patch_distance(ex, first, gen, g, w), first, w);
      ++n;
    }
    const uint64_t local_scored = scan_exemplar(ex, w, queries, n, dense);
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
