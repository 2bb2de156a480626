// GCA states and what training and inference share: the network input built
// from states (occupancy, features, conditioning on the union of state and
// conditioning), the candidate set N(s), the noise schedules and the
// counter-based random numbers keyed by (seed, step, voxel).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "generate/gca/unet.h"

namespace exg::gca {

using Cell = std::array<int32_t, 3>;

struct SampleState {
  std::vector<Cell> voxels;        // occupied cells of the state (sorted, unique)
  std::vector<float> features;     // 8 per voxel
  std::vector<Cell> conditioning;  // fine cells of the conditioning (empty when dropped)
  Cell lo{0, 0, 0}, hi{0, 0, 0};   // candidates are kept inside [lo, hi)
};

// alpha_t = min(0.1 + 0.15 t, 1): how strongly infusion pulls towards the target.
float infusion_alpha(uint32_t t);
// sigma_t = 10^(-1 - 0.01 t): the feature noise.
float feature_sigma(uint32_t t);

// Network input for a batch: sample b of the batch is states[b]. Work is split
// over `par` (the result does not depend on it).
void build_network_input(const std::vector<const SampleState*>& states, NetworkInput& out,
                         const Parallel& par = Parallel{});

// Counter-based randomness (splitmix64 chains; no implementation-defined
// distributions): uniform in [0, 1) and standard normal (Box-Muller).
float random_uniform(uint64_t seed, uint64_t step, uint64_t cell_key, uint64_t channel);
float random_normal(uint64_t seed, uint64_t step, uint64_t cell_key, uint64_t channel);
// Both normals of one Box-Muller draw (half the hashing and logarithms; the
// trainer's rollout draws 8 a voxel): out[0] equals random_normal's value.
void random_normal_pair(uint64_t seed, uint64_t step, uint64_t cell_key, uint64_t channel, float out[2]);
// A stable 64-bit key of a cell (independent of the batch index).
uint64_t cell_key(const Cell& c);

}  // namespace exg::gca
