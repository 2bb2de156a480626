// A sparse set of voxels of a cubic grid over canonical space [-1, 1)^3: sorted
// keys x + R (y + R z) and optional 8-d features (8 floats per voxel).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace exg {

struct VoxelSet {
  uint32_t resolution = 0;
  std::vector<uint32_t> keys;    // sorted, unique
  std::vector<float> features;   // empty, or 8 per voxel

  size_t size() const { return keys.size(); }
  bool contains(uint32_t key) const;
  static uint32_t key_of(uint32_t x, uint32_t y, uint32_t z, uint32_t r) { return x + r * (y + r * z); }
  static void coords_of(uint32_t key, uint32_t r, uint32_t out[3]) {
    out[0] = key % r;
    out[1] = (key / r) % r;
    out[2] = key / (r * r);
  }
};

// A 64-bit digest of the resolution, keys and feature bits: equal sets give equal
// digests, different ones differ in practice (determinism checks, eval vs generate).
uint64_t voxel_digest(const VoxelSet& v);

}  // namespace exg
