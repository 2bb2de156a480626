// The exemplar's voxel hierarchy (sdk/docs/method.md section 2): at the finest level each
// occupied voxel takes its single highest-opacity Gaussian (not an average, which
// kills diversity); each coarser voxel is occupied iff any child is and takes the
// representative of its highest-opacity child.
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg {

struct VoxelGrid {
  uint32_t resolution = 0;
  std::vector<uint32_t> keys;            // sorted, x + R (y + R z)
  std::vector<uint32_t> representative;  // Gaussian index per voxel
};

// Voxel index of a canonical coordinate in [-1, 1): floor((x + 1) / 2 * R); -1 outside.
int voxel_index(float x, uint32_t resolution);

// resolutions: finest first, each exactly half the previous (e.g. 128, 64, 32, 16).
// A Gaussian counts when sigmoid(opacity) > tau and its centre is inside [-1, 1)^3.
Status build_hierarchy(const GaussianScene& canonical, float tau, const std::vector<uint32_t>& resolutions,
                       std::vector<VoxelGrid>& levels);

}  // namespace exg
