// The balanced scan, included by source_balance.cpp once per target (baseline
// and EXG_TARGET_BEGIN_HOT) inside its own namespace; Scan and the patch
// distance helpers come from the includer.

// Generated patches [begin, end): the candidates by r ascending up to the window.
void scan_range(const Scan& s, size_t begin, size_t end) {
  const PatchSet& ex = *s.ex;
  const PatchSet& gen = *s.gen;
  const size_t E = ex.set->size();
  for (size_t g = begin; g < end; ++g) {
    uint32_t best_e = s.match[g] < E ? s.match[g] : 0;
    float best_d = patch_distance(ex, best_e, gen, g, s.w);
    float best = best_d * s.scale[best_e];
    const double slack = 1e-4;  // float rounding of the scaled values; the window only shrinks the scan
    const double bw = best + slack;
    const double r_hi = bw < 1 ? s.alpha * bw / (1 - bw) + slack : 1e30;
    const int ng = occupied_cells(&gen.table.mask[2 * g]);
    for (size_t k = 0; k < E && s.sorted_r[k] <= r_hi; ++k) {
      const uint32_t e = s.by_r[k];
      // d >= its co-occupancy bound, so the scaled bound prunes exactly.
      const int cells = s.occupied[e] + ng;
      if (distance_lower_bound(co_occupied(ex, e, gen, g), cells, s.w, s.feature_bound) * s.scale[e] > best + kBoundSlack)
        continue;
      const float d = patch_distance(ex, e, gen, g, s.w);
      const float v = d * s.scale[e];
      if (better_match(v, e, best, best_e)) best = v, best_e = e, best_d = d;
    }
    s.match[g] = best_e;
    s.dist[g] = best_d;
  }
}
