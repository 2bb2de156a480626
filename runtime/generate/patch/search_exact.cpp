#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <vector>

#include "core/cpu_dispatch.h"
#include "generate/patch/search.h"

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

// 1 / n for the two patches' occupied cells together (2..250).
struct InverseTable {
  double v[2 * kPatchCells + 1];
  constexpr InverseTable() : v() {
    for (int n = 1; n <= 2 * kPatchCells; ++n) v[n] = 1.0 / n;
  }
};
constexpr InverseTable kInverse;

// The screen: cells whose dot products are summed exactly for all of a block's
// queries at once (vectorised, no gathers), the rest of S bounded per cell.
// The centre alone (always co-occupied): adding its six face neighbours halved
// the pairs scored on the plant (5.4% -> 2.7%) but cost more than it saved
// (bench_patch: plant exact 728 -> 871 ms with 7 cells, 799 with 3).
constexpr int kScreenCells = 1;
constexpr int kScreenCell[kScreenCells] = {kPatchCentre};
struct ScreenMask {
  uint64_t word[2] = {0, 0};
  constexpr ScreenMask() {
    for (int c : kScreenCell) word[c / 64] |= uint64_t{1} << (c % 64);
  }
};
constexpr ScreenMask kScreenMask;

struct Query {
  size_t g = 0;
  uint64_t mask[2] = {0, 0};
  float best = 3.0f;
  uint32_t best_e = 0;
  // top[m]: the sum of the m largest per-cell dot bounds over the query's
  // cells (any m co-occupied cells add at most this to S); top_rest[m]: the
  // same over the cells outside the screen.
  float top[kPatchCells + 1];
  float top_rest[kPatchCells + 1];
  int cells = 0;  // occupied cells of the query's patch (ng)
  // The S a candidate with co co-occupied cells, ne occupied and context term
  // ctx needs to reach best (the cut-off); +inf where the bounds alone rule it
  // out (S <= top[co]).
  float s_needed(int co, int ne, float ctx) const {
    const int both = ne + cells;
    if (!(w > 0))  // the distance is the occupancy (and context) term alone
      return (1.0f - w) * occupancy_term(co, both) + ctx > best + kBoundSlack ? INFINITY : -INFINITY;
    // d <= best + slack <=> S >= 2 co (first + ctx + w - best - slack) / w, first = (1 - w)(1 - 2 co / both),
    // i.e. S >= co (k1 + 2 ctx / w - co k2 / both): in double with an inverse table (a division
    // per pair was 15% of the scan), less a margin for rounding.
    const double c = co;
    const double sn = c * (k1 + k3 * ctx - c * k2 * kInverse.v[both]);
    const double sm = sn - std::max(1e-5 * c, 1e-6 * std::fabs(sn));
    return sm > top[co] ? INFINITY : static_cast<float>(sm);
  }

  // cell_bound[c]: an upper bound of cell c's dot product with any exemplar feature (0 where empty).
  void set_cell_bounds(const float* cell_bound) {
    float sorted[kPatchCells];
    for (int pass = 0; pass < 2; ++pass) {
      int n = 0;
      for (int c = 0; c < kPatchCells; ++c) {
        const bool screened = (kScreenMask.word[c / 64] >> (c % 64)) & 1u;
        if (cell_bound[c] > 0 && (pass == 0 || !screened)) sorted[n++] = cell_bound[c];
      }
      std::sort(sorted, sorted + n, [](float x, float y) { return x > y; });
      float* t = pass == 0 ? top : top_rest;
      double sum = 0;
      t[0] = 0;
      for (int m = 1; m <= kPatchCells; ++m) {
        if (m <= n) sum += sorted[m - 1];
        t[m] = static_cast<float>(sum);
      }
    }
  }
  float w = 0;
  double k1 = 0, k2 = 0, k3 = 0;  // 2 (1 - best - slack) / w, 4 (1 - w) / w and 2 / w
  void set_weight(float weight) {
    w = weight;
    k2 = w > 0 ? 4.0 * (1.0 - w) / w : 0.0;
    k3 = w > 0 ? 2.0 / w : 0.0;
  }
  void set_best(float d, uint32_t e) {
    best = d, best_e = e;
    k1 = w > 0 ? 2.0 * (1.0 - static_cast<double>(best) - kBoundSlack) / w : 0.0;
  }
};

// A block's working set: its queries and their dense patch features.
struct BlockScratch {
  float dense[kQueryBlock * kPatchCells * 8];
  Query queries[kQueryBlock];
};

// The exemplar patches in the order the scan visits them: grouped by coarse
// context signature (then by index), so a group whose context term alone rules
// out every query of a block is skipped as a whole. The order does not change
// the result: the argmin with ties to the lower index is the same whatever
// order the candidates come in. (Runs of equal occupied-cell count within a
// group, skipped on their occupancy term's floor, cost more than they saved:
// bench_patch plant exact 524 -> 560 ms.)
struct ExemplarOrder {
  std::vector<uint32_t> order;      // exemplar index by slot
  std::vector<uint32_t> group_end;  // one past each context group's last slot
  std::vector<int32_t> cells;       // occupied cells by slot
  // by_context: group by signature (the search has the context term); otherwise one group.
  ExemplarOrder(const PatchSet& ex, bool by_context) {
    const uint32_t E = static_cast<uint32_t>(ex.set->size());
    order.resize(E);
    for (uint32_t e = 0; e < E; ++e) order[e] = e;
    const bool context = by_context && !ex.context.empty();
    auto signature = [&](uint32_t e) { return context ? ex.context[e] : 0u; };
    if (context)
      std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
        return signature(a) < signature(b) || (signature(a) == signature(b) && a < b);
      });
    cells.resize(E);
    for (uint32_t s = 0; s < E; ++s) cells[s] = occupied_cells(&ex.table.mask[2 * static_cast<size_t>(order[s])]);
    for (uint32_t s = 1; s <= E; ++s)
      if (s == E || signature(order[s]) != signature(order[s - 1])) group_end.push_back(s);
  }
};

#define EXG_KERNEL_FILE "generate/patch/search_exact_kernels.inc"
#include "core/hot_kernels.inc"

// The kernels' form, picked once per search from the CPU check.
struct Kernels {
  uint32_t (*most_co_occupied)(const PatchSet&, const uint64_t*);
  uint64_t (*scan_exemplar)(const PatchSet&, const ExemplarOrder&, const PatchSet&, float, Query*, uint32_t, const float*);
};
Kernels kernels() {
  if (hot_kernel_level() >= 1) return {kernel_hot::most_co_occupied, kernel_hot::scan_exemplar};
  return {kernel_base::most_co_occupied, kernel_base::scan_exemplar};
}

}  // namespace

Status search_exact(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par,
                    std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats,
                    const std::vector<uint8_t>* known, const std::vector<uint32_t>* hint) {
  if (ex.set == nullptr || gen.set == nullptr || ex.table.size() != ex.set->size() || gen.table.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "patch search: patch tables do not match their sets");
  if ((!ex.context.empty() && ex.context.size() != ex.set->size()) ||
      (!gen.context.empty() && gen.context.size() != gen.set->size()))
    return Status(StatusCode::invalid_argument, "patch search: context signatures do not match their sets");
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
  const Kernels kernel = kernels();
  // The context term counts only when both sides carry signatures (pair_context).
  const ExemplarOrder order(ex, !ex.context.empty() && !gen.context.empty());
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
      float cell_bound[kPatchCells];
      for (int c = 0; c < kPatchCells; ++c) {
        cell_bound[c] = 0;
        if (cg[c] < 0) continue;
        const float* f = &gen.set->features[8 * static_cast<size_t>(cg[c])];
        std::copy_n(f, 8, qf + 8 * c);
        HalfNorms cell;
        cell.include(f);
        // Cauchy-Schwarz per half, with a margin for the float sums of S.
        cell_bound[c] = (ex_norms.colour * cell.colour + ex_norms.semantic * cell.semantic) * (1.0f + 1e-5f) + 1e-30f;
      }
      q = Query();
      q.set_cell_bounds(cell_bound);
      q.g = g;
      q.mask[0] = gen.table.mask[2 * g];
      q.mask[1] = gen.table.mask[2 * g + 1];
      // A good first candidate (the previous iteration's or PatchMatch's match)
      // tightens the bound and the cut-off from the start; it cannot change the
      // result, which is the argmin over every exemplar patch either way.
      uint32_t first = hint != nullptr && (*hint)[g] < E ? (*hint)[g] : kernel.most_co_occupied(ex, q.mask);
      q.cells = occupied_cells(q.mask);
      q.set_weight(w);
      q.set_best(patch_distance(ex, first, gen, g, w), first);
      ++n;
    }
    const uint64_t local_scored = kernel.scan_exemplar(ex, order, gen, w, queries, n, dense);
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
