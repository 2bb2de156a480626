// The whole runtime generation of one volume: GCA steps on the conditioning ->
// patch consistency -> Gaussian assembly from the bank (sdk/docs/method.md sections 4-6)
// -> the volume's placement. A PreparedExemplar holds what every generation from
// one bundle shares (network weights, exemplar patches) and is immutable once
// prepared, so several threads may generate from it at once.
#pragma once

#include <cstddef>
#include <memory>

#include "bundle/bundle.h"
#include "core/math3.h"
#include "generate/gca/generate.h"
#include "generate/generation_config.h"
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


struct SceneGenerateStats {
  double gca_ms = 0, patch_ms = 0, assemble_ms = 0, total_ms = 0;
  double balance_ms = 0;  // of patch_ms: source balancing
  uint32_t conditioning_cells = 0, gca_voxels = 0, voxels = 0;
  size_t splats = 0;
  double coherence = 0;  // mean patch distance of the final matching
  uint64_t voxel_digest = 0;  // grid/voxel_set.h digest of the final voxels (0: served from the cache)
};

struct SceneWorkspace {
  gca::GenerateWorkspace gca;
  patch::PatchWorkspace patch;
};

// Bytes a result of n Gaussians at an SH degree takes (what the budget counts).
size_t scene_bytes(size_t gaussians, int sh_degree);
// out_of_memory naming splats and bytes when such a result exceeds a budget (0: none).
Status check_result_budget(size_t splats, int sh_degree, size_t budget_bytes);

// The pipeline's voxel stages up to `last`: GCA, then patch consistency. After
// the GCA the voxels carry the network's features and `source` is empty; after
// patch consistency every voxel has its exemplar source voxel. eval measures
// each stage through this; generation runs it to the end and assembles.
enum class PipelineStage { gca, patch };
struct GeneratedVoxels {
  VoxelSet voxels;
  std::vector<uint32_t> source;
};
Status generate_voxels(const PreparedExemplar& exemplar, const VoxelSet& conditioning, const GenerationConfig& config,
                       PipelineStage last, const Parallel& par, GeneratedVoxels& out,
                       SceneGenerateStats* stats = nullptr, SceneWorkspace* workspace = nullptr);

// Everything but the placement: the scene in the bundle's canonical space (what
// the generation cache stores; generate_scene = this, then transform_scene).
Status generate_canonical_scene(const PreparedExemplar& exemplar, const VoxelSet& conditioning,
                                const GenerationConfig& config, const Parallel& par, GaussianScene& out,
                                SceneGenerateStats* stats = nullptr, SceneWorkspace* workspace = nullptr);
Status generate_scene(const PreparedExemplar& exemplar, const VoxelSet& conditioning, const GenerationConfig& config,
                      const Parallel& par, GaussianScene& out, SceneGenerateStats* stats = nullptr,
                      SceneWorkspace* workspace = nullptr);

// Gaussians of matched exemplar voxels copied to their generated voxels (canonical
// space), scales clamped to `max_scale_voxels` fine voxels.
Status assemble_gaussians(const Bundle& bundle, const VoxelSet& generated, const std::vector<uint32_t>& source,
                          float max_scale_voxels, GaussianScene& out);

}  // namespace exg
