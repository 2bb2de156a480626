// Nearest exemplar patch for every generated patch, two ways behind one call:
//   exact  every generated patch gets its true argmin over ALL exemplar patches
//          (ties to the lower exemplar index): the contract. Fast because of the
//          distance's structure: co-occupancy and the occupied counts (popcounts)
//          bound d >= (1-w)(1 - 2co/(ne+ng)) + w (1 - Ke Kg) (Ke, Kg the largest feature
//          half norms), so once a good candidate is known (a hint) only those
//          whose bound can still win are scored, each with a partial-sum cut-off.
//   fast   PatchMatch in 3D: each patch keeps a candidate, improves it from its
//          face neighbours' matches shifted by the offset (propagation) and from
//          random cells around it at halving radii and anywhere (random search),
//          warm-started from the previous iteration. Rounds are Jacobi-style
//          (read the last round, write the next), so results do not depend on
//          the thread count. Not exact: measure it against exact (see stats).
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"
#include "generate/generation_defaults.h"
#include "generate/patch/patch_distance.h"

namespace exg::patch {

enum class SearchMode { exact, fast };

struct FastSearchParams {
  uint32_t rounds = defaults::kFastRounds;            // PatchMatch rounds per call with a warm start
  uint32_t cold_rounds = defaults::kFastColdRounds;   // rounds when there is no warm start
  uint32_t random_global = defaults::kFastRandom;     // uniformly drawn exemplar voxels per patch and round
  uint64_t seed = defaults::kSeed;
};

struct SearchStats {
  uint64_t pairs_bounded = 0;  // candidate pairs whose co-occupancy was counted
  uint64_t pairs_scored = 0;   // candidate pairs whose full distance was computed
};

// Exact search. `match` and `dist` are resized to gen's size. With `known`
// (gen's size), queries where known[g] != 0 keep the match and distance already
// in match[g] / dist[g] (a patch unchanged since an earlier exact search). With
// `hint` (gen's size; entries >= the exemplar's size mean none), hint[g] is
// scored first: a near-optimal hint makes the search much faster and never
// changes its result.
Status search_exact(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par,
                    std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats = nullptr,
                    const std::vector<uint8_t>* known = nullptr, const std::vector<uint32_t>* hint = nullptr);

// PatchMatch search. `match` holds the warm start on entry (gen's size; entries
// >= the exemplar's size mean "none"), or is empty for a cold start; `call` keys
// the random draws (use the iteration number). With `scale` (one positive
// factor per exemplar voxel) candidates rank by d * scale[e] (source balancing);
// `dist` still gets the plain d of each match.
Status search_fast(const PatchSet& ex, const DenseIndex& ex_index, const PatchSet& gen, const DenseIndex& gen_index,
                   float w, const FastSearchParams& params, uint32_t call, const Parallel& par,
                   std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats = nullptr,
                   const std::vector<float>* scale = nullptr);

}  // namespace exg::patch
