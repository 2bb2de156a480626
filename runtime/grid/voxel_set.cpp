#include "grid/voxel_set.h"

#include <algorithm>
#include <cstring>

#include "core/random.h"

namespace exg {

bool VoxelSet::contains(uint32_t key) const { return std::binary_search(keys.begin(), keys.end(), key); }

uint64_t voxel_digest(const VoxelSet& v) {
  uint64_t h = splitmix64(v.resolution ^ (static_cast<uint64_t>(v.keys.size()) << 32));
  for (uint32_t k : v.keys) h = splitmix64(h ^ k);
  for (float f : v.features) {
    uint32_t bits;
    std::memcpy(&bits, &f, sizeof bits);
    h = splitmix64(h ^ bits);
  }
  return h;
}

}  // namespace exg
