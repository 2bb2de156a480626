// The whole runtime generation of one volume: GCA steps on the conditioning ->
// patch consistency -> Gaussian assembly from the bank (METHOD.md sections 4-6)
// -> the volume's placement. A PreparedExemplar holds what every generation from
// one bundle shares (network weights, exemplar patches) and is immutable once
// prepared, so several threads may generate from it at once.
#pragma once

#include <cstddef>
#include <memory>

#include "bundle/bundle.h"
#include "core/math3.h"
#include "generate/gca/generate.h"
#include "generate/patch/patch_consistency.h"
#include "scene/gaussian_scene.h"

namespace exg {

class PreparedExemplar {
 public:
  // Fails with unsupported when the bundle holds no trained weights.
  Status prepare(const Bundle& bundle, const Parallel& par);
  const Bundle& bundle() const { return *bundle_; }
  const gca::Weights& weights() const { return weights_; }
  const patch::ExemplarPatches& patches() const { return patches_; }
  uint32_t fine_resolution() const { return fine_; }
  uint32_t coarse_resolution() const { return coarse_; }

 private:
  const Bundle* bundle_ = nullptr;
  gca::Weights weights_;
  patch::ExemplarPatches patches_;
  uint32_t fine_ = 0, coarse_ = 0;
};

struct SceneGenerateParams {
  gca::GenerateParams gca;
  patch::PatchParams patch;
  // Voting never empties a conditioning-sized cell the GCA filled (sets
  // patch.keep_coverage_cell to the fine/coarse ratio); false: METHOD's strict
  // majority alone, as in the paper.
  bool keep_coverage = true;
  // Final sources balanced against hub patches (patch.source_balance set to
  // kDefaultSourceBalance when 0); false: METHOD's plain nearest neighbour.
  bool balance_sources = true;
  Similarity placement;             // canonical -> world
  float max_scale_voxels = 2.0f;    // exported Gaussian scales are clamped to this many fine voxels
  size_t memory_budget_bytes = 0;   // 0: no limit; else refuse (out_of_memory) a result larger than this
};

struct SceneGenerateStats {
  double gca_ms = 0, patch_ms = 0, assemble_ms = 0, total_ms = 0;
  double balance_ms = 0;  // of patch_ms: source balancing
  uint32_t conditioning_cells = 0, gca_voxels = 0, voxels = 0;
  size_t splats = 0;
  double coherence = 0;  // mean patch distance of the final matching
};

struct SceneWorkspace {
  gca::GenerateWorkspace gca;
  patch::PatchWorkspace patch;
};

// Bytes a result of n Gaussians at an SH degree takes (what the budget counts).
size_t scene_bytes(size_t gaussians, int sh_degree);
// out_of_memory naming splats and bytes when such a result exceeds a budget (0: none).
Status check_result_budget(size_t splats, int sh_degree, size_t budget_bytes);

// Everything but the placement: the scene in the bundle's canonical space (what
// the generation cache stores; generate_scene = this, then transform_scene).
Status generate_canonical_scene(const PreparedExemplar& exemplar, const VoxelSet& conditioning,
                                const SceneGenerateParams& params, const Parallel& par, GaussianScene& out,
                                SceneGenerateStats* stats = nullptr, SceneWorkspace* workspace = nullptr);
Status generate_scene(const PreparedExemplar& exemplar, const VoxelSet& conditioning, const SceneGenerateParams& params,
                      const Parallel& par, GaussianScene& out, SceneGenerateStats* stats = nullptr,
                      SceneWorkspace* workspace = nullptr);

// Gaussians of matched exemplar voxels copied to their generated voxels (canonical
// space), scales clamped to `max_scale_voxels` fine voxels.
Status assemble_gaussians(const Bundle& bundle, const VoxelSet& generated, const std::vector<uint32_t>& source,
                          float max_scale_voxels, GaussianScene& out);

}  // namespace exg
