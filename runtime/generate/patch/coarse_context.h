// Coarse context for the patch distance (beyond the paper; sdk/docs/method.md
// section 5). A fine voxel's context is which of the 27 coarse cells around
// its own coarse cell (the conditioning's grid, `cell` fine voxels a side) are
// occupied: a 27-bit signature. The distance adds
//   (1 - w) (1 - 2 |c_e & c_g| / (|c_e| + |c_g|))   (0 when both are empty),
// the Dice overlap of the two signatures with the fine occupancy term's weight:
// one occupancy term at two scales. Why: the 5^3 fine patch cannot tell a
// pot's rim from a leaf's edge, while the coarse shape the level designer gave
// can, so without it the result drew its sources from the wrong parts (issue
// 14: layout error 0.53 of a shuffled layout; with it 0.35-0.43).
#pragma once

#include <cstdint>
#include <vector>

#include "grid/voxel_set.h"

namespace exg::patch {

constexpr uint32_t kContextBits = 27;

// Occupied coarse cells (side `cell`) of a fine set: a dense (R / cell)^3 grid.
struct CoarseOccupancy {
  uint32_t cell = 0, side = 0;
  std::vector<uint8_t> occupied;
  void build(const VoxelSet& fine, uint32_t cell_side);
  bool at(int32_t x, int32_t y, int32_t z) const {
    if (x < 0 || y < 0 || z < 0 || x >= static_cast<int32_t>(side) || y >= static_cast<int32_t>(side) ||
        z >= static_cast<int32_t>(side))
      return false;
    return occupied[static_cast<size_t>(x) + side * (static_cast<size_t>(y) + side * static_cast<size_t>(z))] != 0;
  }
};

// The signature of every voxel of `fine` against `coarse` (the same grid).
void context_signatures(const VoxelSet& fine, const CoarseOccupancy& coarse, std::vector<uint32_t>& out);

// The term for weight `scale` (the distance passes 1 - w).
inline float context_term(uint32_t a, uint32_t b, float scale) {
  const int na = __builtin_popcount(a), nb = __builtin_popcount(b);
  if (na + nb == 0) return 0.0f;
  return scale * (1.0f - 2.0f * static_cast<float>(__builtin_popcount(a & b)) / static_cast<float>(na + nb));
}

}  // namespace exg::patch
