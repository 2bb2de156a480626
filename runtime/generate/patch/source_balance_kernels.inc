// The balanced scan, included by source_balance.cpp once per target (baseline
// and EXG_TARGET_BEGIN_HOT) inside its own namespace; Scan and the patch
// distance helpers come from the includer.

// Generated patches [begin, end): the candidates by r ascending up to the window.
void scan_range(const Scan& s, size_t begin, size_t end) {
  const PatchSet& ex = *s.ex;
  const PatchSet& gen = *s.gen;
  const size_t E = ex.set->size();
  const float* fe = ex.set->features.data();
  const float* fg = gen.set->features.data();
  for (size_t g = begin; g < end; ++g) {
    uint32_t best_e = s.match[g] < E ? s.match[g] : 0;
    float best_d = patch_distance(ex, best_e, gen, g, s.w);
    float best = best_d * s.scale[best_e];
    // The window of r a candidate must lie in, narrowed as the best improves.
    const double slack = 1e-4;  // float rounding of the scaled values; the window only shrinks the scan
    auto window = [&] {
      const double bw = best + slack;
      return bw < 1 ? s.alpha * bw / (1 - bw) + slack : 1e30;
    };
    double r_hi = window();
    const uint64_t* mg = &gen.table.mask[2 * g];
    const int32_t* cg = gen.table.cells(g);
    const int ng = occupied_cells(mg);
    const uint32_t g_context = s.sorted_context != nullptr ? gen.context[g] : 0u;
    for (size_t k = 0; k < E && s.sorted_r[k] <= r_hi; ++k) {
      // d >= its co-occupancy bound plus its context term, so the scaled bound prunes exactly.
      const uint64_t* me = s.sorted_mask + 2 * k;
      const int cells = s.sorted_occupied[k] + ng;
      const int co = __builtin_popcountll(me[0] & mg[0]) + __builtin_popcountll(me[1] & mg[1]);
      const float ctx = s.sorted_context != nullptr ? context_term(s.sorted_context[k], g_context, 1.0f - s.w) : 0.0f;
      if ((distance_lower_bound(co, cells, s.w, s.feature_bound) + ctx) * s.sorted_scale[k] > best + kBoundSlack) continue;
      const uint32_t e = s.by_r[k];
      // The S it needs for d * scale <= best (+ slack), as a cut-off for the feature sum: a candidate
      // given up on cannot win, and one summed to the end has patch_distance's bits.
      float s_needed = -INFINITY;
      if (s.w > 0) {
        const double c = co, dmax = (static_cast<double>(best) + slack) / s.sorted_scale[k];
        const double first = (1.0 - s.w) * (1.0 - 2.0 * c / cells);
        const double sn = 2.0 * c * (first + ctx + s.w - dmax) / s.w;
        s_needed = static_cast<float>(sn - std::max(1e-5 * c, 1e-6 * std::fabs(sn)));
      }
      const float d = distance_cutoff(me, mg, IndexedCells{fe, ex.table.cells(e)},
                                      IndexedCells{fg, cg}, s.w, co, s.remaining, s_needed) +
                      ctx;
      const float v = d * s.sorted_scale[k];
      if (better_match(v, e, best, best_e)) {
        best = v, best_e = e, best_d = d;
        r_hi = window();
      }
    }
    s.match[g] = best_e;
    s.dist[g] = best_d;
  }
}
