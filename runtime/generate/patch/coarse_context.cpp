#include "generate/patch/coarse_context.h"

namespace exg::patch {

void CoarseOccupancy::build(const VoxelSet& fine, uint32_t cell_side) {
  cell = cell_side;
  side = cell_side == 0 ? 0 : (fine.resolution + cell_side - 1) / cell_side;
  occupied.assign(static_cast<size_t>(side) * side * side, 0);
  if (cell == 0) return;
  for (uint32_t key : fine.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(key, fine.resolution, c);
    occupied[c[0] / cell + side * (c[1] / cell + static_cast<size_t>(side) * (c[2] / cell))] = 1;
  }
}

void context_signatures(const VoxelSet& fine, const CoarseOccupancy& coarse, std::vector<uint32_t>& out) {
  out.assign(fine.size(), 0);
  if (coarse.cell == 0) return;
  for (size_t i = 0; i < fine.size(); ++i) {
    uint32_t c[3];
    VoxelSet::coords_of(fine.keys[i], fine.resolution, c);
    const int32_t x = static_cast<int32_t>(c[0] / coarse.cell), y = static_cast<int32_t>(c[1] / coarse.cell),
                  z = static_cast<int32_t>(c[2] / coarse.cell);
    uint32_t bits = 0, bit = 0;
    for (int32_t dz = -1; dz <= 1; ++dz)
      for (int32_t dy = -1; dy <= 1; ++dy)
        for (int32_t dx = -1; dx <= 1; ++dx, ++bit)
          if (coarse.at(x + dx, y + dy, z + dz)) bits |= 1u << bit;
    out[i] = bits;
  }
}

}  // namespace exg::patch
