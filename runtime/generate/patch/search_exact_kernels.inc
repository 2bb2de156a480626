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
// screen on the centre cell alone (always co-occupied: S <= centre dot + 2 Kq
// per other cell), then the distance with a cut-off at the query's best so far.
// The centre dots of all the block's queries come from one vector pass per
// exemplar patch over the queries' centre features laid out channel-major.
// Returns the pairs scored.
uint64_t scan_exemplar(const PatchSet& ex, float w, Query* queries, uint32_t n, const float* dense) {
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
    const int ne = occupied_cells(a);
    for (uint32_t k = 0; k < n; ++k) {
      Query& q = queries[k];
      const int co = __builtin_popcountll(a[0] & q.mask[0]) + __builtin_popcountll(a[1] & q.mask[1]);
      float s_needed = 0, need = 0;
      q.thresholds(co, ne, s_needed, need);
      if (dots[k / 8][k % 8] < need) continue;  // the bounds say it cannot win or tie
      ++scored;
      const float* qf = dense + static_cast<size_t>(k) * kPatchCells * 8;
      const float d = distance_cutoff(
          a, q.mask, IndexedCells{fe, ce}, DenseCells{qf}, w, co, q.top, s_needed);
      if (better_match(d, e, q.best, q.best_e)) q.set_best(d, e);
    }
  }
  return scored;
}

