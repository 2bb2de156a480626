#include <algorithm>

#include "generate/patch/patch_distance.h"

namespace exg::patch {

float max_feature_half_norm(const VoxelSet& set) {
  float m = 0;
  for (size_t i = 0; i + 8 <= set.features.size(); i += 8)
    for (int h = 0; h < 2; ++h) m = std::max(m, half_norm(&set.features[i + 4 * static_cast<size_t>(h)]));
  return m;
}

}  // namespace exg::patch
