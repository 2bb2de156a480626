// The fast search's round, included by search_fast.cpp once per target
// (baseline and EXG_TARGET_BEGIN_HOT) inside its own namespace; Round and the
// patch distance helpers come from the includer.

// One PatchMatch round over generated voxels [begin, end): propagation from the
// face neighbours' matches, then random search; reads r.cur, writes r.next.
void round_range(const Round& r, size_t begin, size_t end, uint64_t& bounded, uint64_t& scored) {
  const PatchSet& ex = *r.ex;
  const PatchSet& gen = *r.gen;
  const DenseIndex& ex_index = *r.ex_index;
  const DenseIndex& gen_index = *r.gen_index;
  const float w = r.w;
  const uint32_t E = static_cast<uint32_t>(ex.set->size());
  for (size_t g = begin; g < end; ++g) {
    Candidate best = r.cur[g];
    auto consider = [&](int32_t e) {
      if (e < 0 || static_cast<uint32_t>(e) == best.e) return;
      ++bounded;
      const int co = co_occupied(ex, static_cast<size_t>(e), gen, g);
      const float sc = r.scale_of(static_cast<size_t>(e));
      const int cells = occupied_cells(&ex.table.mask[2 * static_cast<size_t>(e)]) + occupied_cells(&gen.table.mask[2 * g]);
      const float ctx = pair_context(ex, static_cast<size_t>(e), gen, g, w);
      if ((distance_lower_bound(co, cells, w, r.feature_bound) + ctx) * sc > best.d + kBoundSlack) return;
      ++scored;
      const float d = patch_distance(ex, static_cast<size_t>(e), gen, g, w) * sc;
      if (better_match(d, static_cast<uint32_t>(e), best.d, best.e)) best.d = d, best.e = static_cast<uint32_t>(e);
    };
    const int32_t* gc = &r.gen_xyz[3 * g];
    const int32_t gx = gc[0], gy = gc[1], gz = gc[2];
    // Propagation: neighbour n = g + o matched to q suggests q - o for g.
    for (const auto& o : kFaceOffsets) {
      const int32_t n = gen_index.find(gx + o[0], gy + o[1], gz + o[2]);
      if (n < 0) continue;
      const int32_t* qc = &r.ex_xyz[3 * static_cast<size_t>(r.cur[static_cast<size_t>(n)].e)];
      consider(ex_index.find(qc[0] - o[0], qc[1] - o[1], qc[2] - o[2]));
    }
    // Random search around the current best at halving radii, then anywhere.
    const uint64_t key = gen.set->keys[g];
    uint64_t j = 0;
    for (int32_t radius = r.max_radius; radius >= 1; radius /= 2) {
      const int32_t* bc = &r.ex_xyz[3 * static_cast<size_t>(best.e)];
      const uint64_t v = draw(r.params->seed, r.call, r.round, key, j++);
      const int32_t span = 2 * radius + 1;
      const int32_t dx = static_cast<int32_t>(v % static_cast<uint64_t>(span)) - radius;
      const int32_t dy = static_cast<int32_t>((v >> 20) % static_cast<uint64_t>(span)) - radius;
      const int32_t dz = static_cast<int32_t>((v >> 40) % static_cast<uint64_t>(span)) - radius;
      consider(ex_index.find(bc[0] + dx, bc[1] + dy, bc[2] + dz));
    }
    for (uint32_t k = 0; k < r.params->random_global; ++k)
      consider(static_cast<int32_t>(draw(r.params->seed, r.call, r.round, key, j++) % E));
    r.next[g] = best;
  }
}
