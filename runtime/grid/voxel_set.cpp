#include "grid/voxel_set.h"

#include <algorithm>

namespace exg {

bool VoxelSet::contains(uint32_t key) const { return std::binary_search(keys.begin(), keys.end(), key); }

}  // namespace exg
