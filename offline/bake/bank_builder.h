// Builds the quantised Gaussian bank (runtime/bundle/bank_codec.h) from the
// selected Gaussians in canonical space: bucketed by the fine voxel holding their
// centre, only in occupied fine voxels, scales clamped to 2 fine voxels.
#pragma once

#include "bundle/write/bundle_contents.h"
#include "scene/gaussian_scene.h"
#include "voxelize/hierarchy.h"

namespace exg {

// Largest axis scale a bank Gaussian keeps, in fine voxels (sdk/docs/method.md section 6).
constexpr float kMaxScaleVoxels = 2.0f;

// `canonical`: the selected Gaussians; `fine`: the occupied fine voxels.
// Also returns, through `kept_order`, which Gaussian fills each bank slot.
void build_bank(const GaussianScene& canonical, const VoxelGrid& fine, contents::GaussianBank& bank,
                std::vector<uint32_t>* kept_order = nullptr);

// The unquantised counterpart of the bank: the same Gaussians with the same
// scale clamp, as a scene (the reference the bank's quantisation is measured against).
GaussianScene bank_reference_scene(const GaussianScene& canonical, const std::vector<uint32_t>& kept_order,
                                   uint32_t fine_resolution);

}  // namespace exg
