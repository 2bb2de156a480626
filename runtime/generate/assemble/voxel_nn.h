// Gaussian assembly by voxel-wise nearest neighbour (the paper's "voxel-nn"
// ablation): each generated fine voxel takes the exemplar voxel whose 8-d
// feature is closest (largest dot product, ties to the lower index) and copies
// that voxel's bank Gaussians, moved by the voxel offset. Patch consistency
// (sdk/docs/method.md section 5) improves on it; this is its baseline and the fallback.
#pragma once

#include <vector>

#include "bundle/bundle.h"
#include "core/parallel.h"
#include "core/status.h"
#include "grid/voxel_set.h"
#include "scene/gaussian_scene.h"

namespace exg {

// `match` receives, per generated voxel, the index of its exemplar fine voxel.
Status match_voxels_nn(const VoxelSet& exemplar_fine, const VoxelSet& generated, const Parallel& par,
                       std::vector<uint32_t>& match);

// Copies the bank Gaussians of each matched exemplar voxel to its generated voxel
// (canonical space). `match[i]` indexes the bundle's fine voxels.
Status assemble_matched(const Bundle& bundle, const VoxelSet& generated, const std::vector<uint32_t>& match,
                        GaussianScene& out);

}  // namespace exg
