#include "generate/patch/patch_table.h"

namespace exg::patch {

void DenseIndex::build(const VoxelSet& set) {
  const int32_t r = static_cast<int32_t>(set.resolution);
  const size_t cells = static_cast<size_t>(r) * static_cast<size_t>(r) * static_cast<size_t>(r);
  if (r != r_ || index_.size() != cells) {
    r_ = r;
    index_.assign(cells, -1);
  } else {
    for (uint32_t k : touched_) index_[k] = -1;
  }
  touched_ = set.keys;
  for (size_t i = 0; i < set.keys.size(); ++i) index_[set.keys[i]] = static_cast<int32_t>(i);
}

void build_patch_table(const VoxelSet& set, const DenseIndex& index, const Parallel& par, PatchTable& out) {
  const size_t n = set.size();
  out.mask.assign(2 * n, 0);
  out.neighbour.resize(n * kPatchCells);
  int offsets[kPatchCells][3];
  int64_t linear[kPatchCells];
  for (int c = 0; c < kPatchCells; ++c) {
    patch_offset(c, offsets[c]);
    linear[c] = index.linear_offset(offsets[c][0], offsets[c][1], offsets[c][2]);
  }
  constexpr uint32_t kBlock = 256;
  const uint32_t blocks = static_cast<uint32_t>((n + kBlock - 1) / kBlock);
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(n, static_cast<size_t>(b + 1) * kBlock);
    for (size_t i = static_cast<size_t>(b) * kBlock; i < end; ++i) {
      uint32_t xyz[3];
      VoxelSet::coords_of(set.keys[i], set.resolution, xyz);
      int32_t* cells = &out.neighbour[i * kPatchCells];
      uint64_t m[2] = {0, 0};
      const int32_t x = static_cast<int32_t>(xyz[0]), y = static_cast<int32_t>(xyz[1]), z = static_cast<int32_t>(xyz[2]);
      if (index.interior(x, y, z, 2)) {  // most voxels: no bounds checks
        const int32_t* at = index.data() + set.keys[i];
        for (int c = 0; c < kPatchCells; ++c) cells[c] = at[linear[c]];
      } else {
        for (int c = 0; c < kPatchCells; ++c) cells[c] = index.find(x + offsets[c][0], y + offsets[c][1], z + offsets[c][2]);
      }
      for (int c = 0; c < kPatchCells; ++c)
        if (cells[c] >= 0) m[c >> 6] |= 1ull << (c & 63);
      out.mask[2 * i] = m[0];
      out.mask[2 * i + 1] = m[1];
    }
  });
}

}  // namespace exg::patch
