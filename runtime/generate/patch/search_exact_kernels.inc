// The exact search's inner loops, included by search_exact.cpp once per
// target (baseline and EXG_TARGET_BEGIN_HOT) inside its own namespace; Query,
// kQueryBlock and the patch distance helpers come from the includer.

// The first candidate of a query without a hint: the most co-occupied exemplar patch.
uint32_t most_co_occupied(const PatchSet& ex, const uint64_t* mask) {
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
// screen on S: the exact dot products over the screen cells (kScreenCell) plus
// a per-cell bound for the other co-occupied cells, then the distance with a
// cut-off at the query's best so far. The screen dots of all the block's
// queries come from one vector pass per exemplar patch over the queries'
// screen features laid out channel-major (zeros where a cell is empty, so only
// co-occupied cells add). Returns the pairs scored.
uint64_t scan_exemplar(const PatchSet& ex, const ExemplarOrder& order, const PatchSet& gen, float w, Query* queries,
                       uint32_t n, const float* dense) {
  constexpr uint32_t kVectors = kQueryBlock / 8;
  Float8 screen[kScreenCells][8][kVectors];
  for (int s = 0; s < kScreenCells; ++s)
    for (int c = 0; c < 8; ++c)
      for (uint32_t k = 0; k < kQueryBlock; ++k)
        screen[s][c][k / 8][k % 8] = k < n ? dense[static_cast<size_t>(k) * kPatchCells * 8 + 8 * kScreenCell[s] + c] : 0.0f;
  uint64_t scored = 0;
  const bool context = !ex.context.empty() && !gen.context.empty();
  uint32_t query_context[kQueryBlock] = {};
  for (uint32_t k = 0; k < n && context; ++k) query_context[k] = gen.context[queries[k].g];
  const uint64_t* em = ex.table.mask.data();
  const float* fe = ex.set->features.data();
  // The prefilter's view of the block (structure of arrays, padded to the
  // block with queries no candidate passes): a float lower bound of d from the
  // occupancy and context terms and the feature term's floor w (1 - top[1] / 2)
  // (S <= top[co] <= co top[1]), 8 queries to a vector. It only skips pairs the
  // exact bound below would skip too (its margin exceeds the float error of
  // both), so the result is the same; it saves the scalar bound's double
  // arithmetic and division for the ~90% of pairs it rules out.
  typedef int32_t Int8 __attribute__((vector_size(32)));
  uint64_t qm0[kQueryBlock] = {}, qm1[kQueryBlock] = {};
  uint32_t qctx[kQueryBlock] = {};
  Float8 q_cells[kVectors], q_ctx_cells[kVectors], threshold[kVectors];
  const float floor_margin = 1e-4f;
  auto set_threshold = [&](uint32_t k) {
    const Query& q = queries[k];
    const float feature_floor = w * (1.0f - 0.5f * q.top[1]);
    threshold[k / 8][k % 8] = q.best + kBoundSlack + floor_margin - feature_floor;
  };
  for (uint32_t k = 0; k < kQueryBlock; ++k) {
    q_cells[k / 8][k % 8] = k < n ? static_cast<float>(queries[k].cells) : 0.0f;
    q_ctx_cells[k / 8][k % 8] = k < n && context ? static_cast<float>(__builtin_popcount(query_context[k])) : 0.0f;
    threshold[k / 8][k % 8] = -INFINITY;
    if (k >= n) continue;
    qm0[k] = queries[k].mask[0];
    qm1[k] = queries[k].mask[1];
    qctx[k] = context ? query_context[k] : 0u;
    set_threshold(k);
  }
  const float occupancy_weight = 1.0f - w;
  const uint32_t groups = static_cast<uint32_t>(order.group_end.size());
  for (uint32_t group = 0; group < groups; ++group) {
    const uint32_t first = group == 0 ? 0 : order.group_end[group - 1], last = order.group_end[group];
    // The group's context term for every query (its exemplar patches share one
    // signature): where it alone rules out every query, the group is skipped.
    const uint32_t e_ctx = context ? ex.context[order.order[first]] : 0u;
    const float pe_f = static_cast<float>(__builtin_popcount(e_ctx));
    int32_t ctx_count[kQueryBlock];
    for (uint32_t k = 0; k < kQueryBlock; ++k) ctx_count[k] = __builtin_popcount(e_ctx & qctx[k]);
    Float8 ctx_v[kVectors];
    Int8 any_alive = Int8{};
    for (uint32_t v = 0; v < kVectors; ++v) {
      Int8 cc_v;
      std::memcpy(&cc_v, ctx_count + 8 * v, sizeof cc_v);
      const Float8 cc_f = __builtin_convertvector(cc_v, Float8);
      const Float8 ctx_both = pe_f + q_ctx_cells[v];
      const Float8 ctx_den = ctx_both > 0.0f ? ctx_both : Float8{} + 1.0f;
      ctx_v[v] = ctx_both > 0.0f ? occupancy_weight * (1.0f - 2.0f * cc_f / ctx_den) : Float8{};
      any_alive |= ctx_v[v] <= threshold[v];
    }
    bool alive = false;
    for (uint32_t j = 0; j < 8; ++j) alive |= any_alive[j] != 0;
    if (!alive) continue;
  for (uint32_t slot = first; slot < last; ++slot) {
    const int ne = order.cells[slot];
    const float ne_f = static_cast<float>(ne);
    const uint32_t e = order.order[slot];
    const uint64_t* a = em + 2 * static_cast<size_t>(e);
    const int32_t* ce = ex.table.cells(e);
    // Prefilter: the block's co-occupied counts, then the float bound.
    int32_t co_count[kQueryBlock];
    for (uint32_t k = 0; k < kQueryBlock; ++k)
      co_count[k] = __builtin_popcountll(a[0] & qm0[k]) + __builtin_popcountll(a[1] & qm1[k]);
    uint32_t survivors[kQueryBlock];
    uint32_t n_survivors = 0;
    for (uint32_t v = 0; v < kVectors; ++v) {
      Int8 co_v;
      std::memcpy(&co_v, co_count + 8 * v, sizeof co_v);
      const Float8 co_f = __builtin_convertvector(co_v, Float8);
      const Float8 both = ne_f + q_cells[v];
      const Float8 bound = occupancy_weight * (1.0f - 2.0f * co_f / both) + ctx_v[v];
      const Int8 pass = bound <= threshold[v];
      for (uint32_t j = 0; j < 8; ++j) {
        survivors[n_survivors] = 8 * v + j;
        n_survivors += pass[j] != 0 ? 1u : 0u;
      }
    }
    if (n_survivors == 0) continue;
    Float8 dots[kVectors];
    for (uint32_t v = 0; v < kVectors; ++v) dots[v] = Float8{0, 0, 0, 0, 0, 0, 0, 0};
    for (int s = 0; s < kScreenCells; ++s) {
      if (ce[kScreenCell[s]] < 0) continue;
      const float* f = fe + 8 * static_cast<size_t>(ce[kScreenCell[s]]);
      for (uint32_t v = 0; v < kVectors; ++v)
        for (int c = 0; c < 8; ++c) dots[v] += f[c] * screen[s][c][v];
    }
    const uint64_t a_rest[2] = {a[0] & ~kScreenMask.word[0], a[1] & ~kScreenMask.word[1]};
    for (uint32_t i = 0; i < n_survivors; ++i) {
      const uint32_t k = survivors[i];
      Query& q = queries[k];
      const int co = __builtin_popcountll(a[0] & q.mask[0]) + __builtin_popcountll(a[1] & q.mask[1]);
      const float ctx = context ? context_term(ex.context[e], query_context[k], 1.0f - w) : 0.0f;
      const float s_needed = q.s_needed(co, ne, ctx);
      if (s_needed == INFINITY) continue;  // the bounds say it cannot win or tie
      // S <= the screen's dots + the rest's bound (+1e-4 for the float sums of both).
      const int co_rest = __builtin_popcountll(a_rest[0] & q.mask[0]) + __builtin_popcountll(a_rest[1] & q.mask[1]);
      if (dots[k / 8][k % 8] + q.top_rest[co_rest] + 1e-4f < s_needed) continue;
      ++scored;
      const float* qf = dense + static_cast<size_t>(k) * kPatchCells * 8;
      // The same sum as patch_distance: the fine distance, then the context term.
      const float d = distance_cutoff(a, q.mask, IndexedCells{fe, ce}, DenseCells{qf}, w, co, q.top, s_needed) + ctx;
      if (better_match(d, e, q.best, q.best_e)) {
        q.set_best(d, e);
        set_threshold(k);
      }
    }
  }
  }
  return scored;
}
