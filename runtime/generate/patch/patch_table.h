// Patch descriptors for patch consistency (sdk/docs/method.md section 5): the 5x5x5 cube
// of cells around each voxel of a set, as an occupancy bit mask (125 bits in two
// words, cell c = (ux+2) + 5 (uy+2) + 25 (uz+2)) and, per occupied cell, the
// index of the voxel there (its 8 features live in the set). Cells outside the
// grid count as empty. Storing indices instead of copied features keeps a patch
// at 516 bytes, so tables of dense exemplars stay small.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "grid/voxel_set.h"

namespace exg::patch {

constexpr int kPatchSide = 5;
constexpr int kPatchCells = kPatchSide * kPatchSide * kPatchSide;  // 125
constexpr int kPatchCentre = kPatchCells / 2;                      // 62
constexpr int kMaxResolution = 256;

// Offset (ux, uy, uz) in [-2, 2]^3 of patch cell c.
inline void patch_offset(int c, int u[3]) {
  u[0] = c % kPatchSide - 2;
  u[1] = (c / kPatchSide) % kPatchSide - 2;
  u[2] = c / (kPatchSide * kPatchSide) - 2;
}

// key -> voxel index over the whole grid (-1 where empty): O(1) lookups, about
// 3x faster to build than a hash map on these grids.
class DenseIndex {
 public:
  void build(const VoxelSet& set);
  int32_t find(int32_t x, int32_t y, int32_t z) const {
    if (x < 0 || y < 0 || z < 0 || x >= r_ || y >= r_ || z >= r_) return -1;
    return index_[static_cast<size_t>(x) + static_cast<size_t>(r_) * (static_cast<size_t>(y) + static_cast<size_t>(r_) * static_cast<size_t>(z))];
  }
  int32_t resolution() const { return r_; }
  // The same lookups without bounds checks, for callers that know a whole
  // neighbourhood is inside: entry key + linear_offset(dx, dy, dz).
  const int32_t* data() const { return index_.data(); }
  int64_t linear_offset(int32_t dx, int32_t dy, int32_t dz) const {
    return dx + static_cast<int64_t>(r_) * (dy + static_cast<int64_t>(r_) * dz);
  }
  // Is every cell within `reach` (Chebyshev) of (x, y, z) inside the grid?
  bool interior(int32_t x, int32_t y, int32_t z, int32_t reach) const {
    return x >= reach && y >= reach && z >= reach && x < r_ - reach && y < r_ - reach && z < r_ - reach;
  }

 private:
  int32_t r_ = 0;
  std::vector<int32_t> index_;
  std::vector<uint32_t> touched_;  // keys set last time, so a rebuild clears only those
};

struct PatchTable {
  std::vector<uint64_t> mask;      // 2 per patch
  std::vector<int32_t> neighbour;  // kPatchCells per patch: voxel index or -1
  size_t size() const { return mask.size() / 2; }
  const int32_t* cells(size_t p) const { return &neighbour[p * kPatchCells]; }
};

// Builds the patches of every voxel of `set` (resolution <= kMaxResolution).
void build_patch_table(const VoxelSet& set, const DenseIndex& index, const Parallel& par, PatchTable& out);

}  // namespace exg::patch
