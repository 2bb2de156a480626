// Patch consistency (sdk/docs/method.md section 5): turns the GCA's approximate voxels
// into exemplar-consistent ones and gives each generated voxel the exemplar
// voxel whose Gaussians it will copy.
//   iterations 1..vote_iterations: match every generated patch to an exemplar
//     patch; every cell r near the GCA output (squared distance < geometry_limit_sq
//     to one of its voxels) takes the votes of the matched patches covering it:
//     feature = mean of their features at r (zeros included), occupied iff a
//     strict majority of them is occupied there (optionally never emptying a
//     coarse cell, see keep_coverage_cell);
//   remaining iterations: geometry frozen, each voxel takes its match's centre feature.
// The last matching is the result's source table (balanced when source_balance > 0:
// then frozen-geometry voxels take their balanced source's centre feature).
#pragma once

#include <memory>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "generate/patch/search.h"

namespace exg::patch {

class ExemplarPatches;

// Called after every iteration's matching with the generated patches, their
// matches and distances; a diagnostic (offline/reference/diagnostics) may run
// its own searches on them. A failed status ends patch consistency with it.
struct MatchObserver {
  Status (*on_matches)(void* user, const ExemplarPatches& exemplar, const PatchSet& generated, float feature_weight,
                       const std::vector<uint32_t>& match, const std::vector<float>& dist, const Parallel& par) = nullptr;
  void* user = nullptr;
};

// Fixed content for a tile (generate/tiles): inside `region` (a dense R^3 mask
// over the generated grid, index x + R (y + R z)) the voxels are exactly those of
// `voxels` (keys at the generated resolution, 8 features each, all inside the
// region), whatever the GCA or a vote puts there. Patch consistency matches them
// like any other voxel, so the voxels next to them come to agree with them, but
// never changes them: a tile generated next to finished neighbours continues
// their content across the border.
struct FrozenVoxels {
  VoxelSet voxels;
  std::vector<uint8_t> region;
};

struct PatchParams {
  uint32_t iterations = defaults::kPatchIterations;
  uint32_t vote_iterations = defaults::kVoteIterations;
  float feature_weight = defaults::kFeatureWeight;        // w of the distance
  float geometry_limit_sq = defaults::kGeometryLimitSq;   // a voted cell must be this close (squared, in voxels) to the GCA output
  SearchMode mode = SearchMode::exact;
  FastSearchParams fast;
  MatchObserver observer;  // none by default; measures only, never changes the result
  // Beyond the paper: when > 0, a vote never empties a cube of this many voxels a
  // side (the coarse cell) that held generated voxels: where the strict majority
  // would drop them all, the cell with the largest occupied share of its votes
  // (at least one) stays. Keeps thin parts a level designer painted; 0 = off.
  uint32_t keep_coverage_cell = 0;
  // Beyond the paper: when > 0, the distance has the coarse context term
  // (coarse_context.h) over cubes of this many voxels a side (the conditioning
  // cell); the exemplar patches must be built with the same cell. 0 = off.
  uint32_t context_cell = 0;
  // Beyond the paper: when > 0, the final sources are balanced (patch/source_balance.h)
  // with this strength, so a few hub patches do not supply most of the result.
  float source_balance = 0;
  // Fixed content (tiled generation); null: none. Must outlive the call.
  const FrozenVoxels* frozen = nullptr;
  // The voxels whose neighbourhood (geometry_limit_sq) a vote may fill, taken as
  // given (frozen content is not added); null: the input's. A tile that starts
  // part of its window from finished content passes GCA output there, so that
  // part can grow no further than a first pass would.
  const VoxelSet* vote_envelope = nullptr;
};

struct PatchStats {
  double ms = 0;
  std::vector<double> iteration_ms;
  std::vector<uint32_t> voxels_per_iteration;  // after each iteration
  SearchStats search;
  uint64_t patches_reused = 0;  // exact mode: patches unchanged since the last iteration keep their match
  double mean_distance = 0;   // of the last matching: the coherence of the result
  double balance_ms = 0;      // source balancing, of ms (0 when off)
  std::vector<float> voxel_distance;  // per output voxel: the patch distance to its source
};

// The exemplar side, built once per bundle and reused by every generation.
class ExemplarPatches {
 public:
  // With context_cell > 0, every voxel also gets its coarse context signature.
  Status build(const VoxelSet& fine_with_features, const Parallel& par, uint32_t context_cell = 0);
  uint32_t context_cell() const { return context_cell_; }
  const VoxelSet& voxels() const { return voxels_; }
  const DenseIndex& index() const { return index_; }
  const PatchSet& patches() const { return patches_; }
  bool built() const { return patches_.set != nullptr; }

  ExemplarPatches() = default;
  ExemplarPatches(const ExemplarPatches&) = delete;
  ExemplarPatches& operator=(const ExemplarPatches&) = delete;

 private:
  VoxelSet voxels_;
  DenseIndex index_;
  PatchSet patches_;
  uint32_t context_cell_ = 0;
};

// Reused buffers for the generated side (keep one per generating thread).
struct PatchWorkspace {
  DenseIndex gen_index, prev_index;
  PatchTable gen_table, prev_table;
  VoxelSet prev;
};

Status validate_patch_params(const PatchParams& p);

// `gca_output`: fine voxels with 8 features on a grid of the exemplar's voxel
// size (its resolution may differ: a tile's window is larger than the exemplar's
// cube). Output: the consistent voxels and, per voxel, the index of its exemplar
// source voxel; stats->voxel_distance gets each voxel's final patch distance.
Status patch_consistency(const ExemplarPatches& exemplar, const VoxelSet& gca_output, const PatchParams& params,
                         const Parallel& par, VoxelSet& out, std::vector<uint32_t>& source,
                         PatchStats* stats = nullptr, PatchWorkspace* workspace = nullptr);

// A voxel set with its index and patches, built once and searched from either
// side (eval measures both directions against the same exemplar).
struct IndexedPatches {
  DenseIndex index;
  PatchSet patches;
  Status build(const VoxelSet& set, const Parallel& par);  // `set` must outlive this
};

// Mean distance from every patch of `queries` to its nearest patch of `targets`
// (exact search): coherence (generated -> exemplar) and completeness (exemplar -> generated).
Status mean_nearest_patch_distance(const IndexedPatches& queries, const IndexedPatches& targets, float w,
                                   const Parallel& par, double& out);
Status mean_nearest_patch_distance(const VoxelSet& queries, const VoxelSet& targets, float w, const Parallel& par,
                                   double& out);

}  // namespace exg::patch
