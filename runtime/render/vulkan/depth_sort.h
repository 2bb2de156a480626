// Back-to-front order of splats by view depth, on the CPU: a stable LSD radix
// sort (three 11-bit passes over the float bits of depths > near, which order
// like the floats) split into a fixed number of chunks run through exg::Parallel.
// A stable sort has one result, so the order is the same for any thread count:
// descending (depth, index), the exact reverse of the reference's front-to-back
// (depth, index) order. Measured about 10 ns a key single-threaded on lavapipe's
// host: cheaper than a GPU sort there and needs no subgroup assumptions.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"

namespace exg {

class DepthSorter {
 public:
  // order <- indices i < n with depth[i] > near_z (NaN excluded), farthest first.
  void sort(const float* depth, uint32_t n, float near_z, const Parallel& par, std::vector<uint32_t>& order);

 private:
  std::vector<uint32_t> keys_[2], vals_[2];
  std::vector<uint32_t> counts_;
};

}  // namespace exg
