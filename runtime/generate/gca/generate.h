// GCA inference (sdk/docs/method.md section 4): from coarse conditioning cells, the state
// starts as one fine voxel per coarse cell (its block's min corner, features
// drawn from N(0, 1)), then runs `stochastic_steps` sampling steps (occupancy ~
// Bernoulli(p), features = mu + sigma_t noise) and `mode_steps` mode-seeking
// steps (occupancy = p > 0.5, features = mu). All randomness is keyed by
// (seed, step, voxel), so the result is the same with any thread count. The
// output features' halves are scaled to unit length, like the exemplar's.
#pragma once

#include <array>
#include <vector>

#include "core/status.h"
#include "generate/generation_defaults.h"
#include "generate/gca/unet.h"
#include "grid/voxel_set.h"

namespace exg::gca {

// Part of a GCA state: cells (x, y, z), sorted by z, then y, then x, unique, with 8 features each.
struct StateCells {
  std::vector<std::array<int32_t, 3>> voxels;
  std::vector<float> features;
};

// Fixed content (tiled generation, generate/tiles): inside `region` (a dense
// R^3 mask over the fine grid, index x + R (y + R z)) the state at step k
// (0: the start, k: after step k) is exactly steps[k], a neighbour's own
// trajectory there: the automaton grows the rest next to content that grew as
// it would have, step by step (a finished neighbour's voxels at every step
// would be out of the states it was trained on, and group norm spreads that to
// the whole sample).
struct FrozenTrajectory {
  std::vector<uint8_t> region;
  std::vector<StateCells> steps;  // stochastic_steps + mode_steps + 1, each inside the region
};

// Records the state at every step (0: the start), restricted to `region`.
struct TrajectoryRecorder {
  std::vector<uint8_t> region;
  std::vector<StateCells> steps;  // output
};

struct GenerateParams {
  uint32_t stochastic_steps = defaults::kGcaSteps;
  uint32_t mode_steps = defaults::kGcaModeSteps;
  uint64_t seed = defaults::kSeed;
  uint32_t max_voxels = defaults::kMaxGcaVoxels;  // refuse to grow a state beyond this (memory bound)
  const FrozenTrajectory* frozen = nullptr;        // none by default; must outlive the call
  TrajectoryRecorder* record = nullptr;            // none by default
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
