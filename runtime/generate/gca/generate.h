// GCA inference (sdk/docs/method.md section 4): from coarse conditioning cells, the state
// starts as one fine voxel per coarse cell (its block's min corner, features
// drawn from N(0, 1)), then runs `stochastic_steps` sampling steps (occupancy ~
// Bernoulli(p), features = mu + sigma_t noise) and `mode_steps` mode-seeking
// steps (occupancy = p > 0.5, features = mu). All randomness is keyed by
// (seed, step, voxel), so the result is the same with any thread count. The
// output features' halves are scaled to unit length, like the exemplar's.
#pragma once

#include "core/status.h"
#include "generate/generation_defaults.h"
#include "generate/gca/unet.h"
#include "grid/voxel_set.h"

namespace exg::gca {

struct GenerateParams {
  uint32_t stochastic_steps = defaults::kGcaSteps;
  uint32_t mode_steps = defaults::kGcaModeSteps;
  uint64_t seed = defaults::kSeed;
  uint32_t max_voxels = defaults::kMaxGcaVoxels;  // refuse to grow a state beyond this (memory bound)
};

struct GenerateStats {
  double ms = 0;
  std::vector<uint32_t> voxels_per_step;
};

// Buffers kept between calls (a host generating many volumes keeps one per
// thread): re-touching freed memory costs more than many layers do.
struct GenerateWorkspace {
  NetworkInput input;
  Tape tape;
};

// `conditioning`: coarse cells (resolution = fine_resolution / ratio). Output:
// fine voxels inside [0, fine_resolution)^3 with their 8-d features.
Status generate(const Weights& w, const VoxelSet& conditioning, uint32_t fine_resolution, const GenerateParams& p,
                const Parallel& par, VoxelSet& out, GenerateStats* stats = nullptr,
                GenerateWorkspace* workspace = nullptr);

}  // namespace exg::gca
