// Source balancing (beyond the paper; sdk/docs/method.md section 7): the final matching gives every
// generated voxel the exemplar voxel whose Gaussians it copies. A plain nearest
// neighbour lets a few "hub" exemplar patches, close to many imperfect GCA
// patches, supply much of the result (on the plant a quarter of the exemplar's
// voxels supplied half of it), which skews the result's parts and colours
// toward those hubs. As in GPNN's completeness score, each candidate's distance
// is divided by how close that exemplar patch comes to the result at all:
//   source(g) = argmin_e d(g, e) / (alpha + r_e),  r_e = min_g' d(g', e),
// so an exemplar patch that matches everything is not preferred over one that
// matches this patch almost as well and is otherwise unused. alpha = strength x
// the median r_e, so it scales with how far this result typically is from the
// exemplar (no constant tuned to one exemplar); a large strength approaches the
// plain nearest neighbour, a small one balances hard (0.5 by default). Exact mode: r_e by the exact search and the normalised
// argmin over all exemplar patches, ties to the lower index. Fast mode: both by
// PatchMatch (the forward one warm-started from the plain matching), measured
// against exact in tests and README. Both are thread-count independent.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "generate/patch/patch_distance.h"
#include "generate/patch/search.h"

namespace exg::patch {

// r_e for every exemplar patch: its distance to the nearest generated patch.
Status nearest_to_result(const PatchSet& ex, const PatchSet& gen, float w, const Parallel& par, std::vector<float>& r,
                         const std::vector<uint32_t>* hint = nullptr);

// The normalised argmin for every generated patch. `match` holds a hint on
// entry (gen's size, e.g. the plain matching; it only speeds the search up) and
// the result on exit; `dist` gets the plain distance d(g, source(g)).
Status balanced_sources(const PatchSet& ex, const PatchSet& gen, float w, float alpha, const std::vector<float>& r,
                        const Parallel& par, std::vector<uint32_t>& match, std::vector<float>& dist);

// Both steps in the given mode with alpha = strength x median r; `match` is the
// plain matching on entry and the balanced one on exit, `dist` the plain
// distances of the balanced matches.
Status balance_sources(const PatchSet& ex, const DenseIndex& ex_index, const PatchSet& gen, const DenseIndex& gen_index,
                       float w, float strength, SearchMode mode, const FastSearchParams& fast, const Parallel& par,
                       std::vector<uint32_t>& match, std::vector<float>& dist);

}  // namespace exg::patch
