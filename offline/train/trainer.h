// Infusion training of the GCA network on one exemplar (sdk/docs/method.md section 4):
// random crops (side 25-30, >= 250 voxels, 2 voxels of unsupervised context),
// conditioning dropout, a replay buffer of states rolled out for T steps with
// infusion towards the crop, Bernoulli KL + feature loss, AdamW with gradient
// clipping. Deterministic for a seed (all randomness keyed by counters).
#pragma once

#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "generate/gca/unet.h"
#include "grid/voxel_set.h"

namespace exg::gca {

struct TrainOptions {
  uint32_t iterations = 2000;
  uint32_t batch = 16;            // states per iteration
  uint32_t max_batch_voxels = 96000;
  uint32_t buffer = 1024;         // replay buffer capacity
  uint32_t steps = 5;             // T: rollout length of a state
  float learning_rate = 5e-5f;
  float weight_decay = 1e-6f;
  float clip_norm = 0.5f;
  float conditioning_dropout = 0.5f;
  float feature_weight = 0.01f;
  uint32_t crop_min = 25, crop_max = 30;
  uint32_t crop_min_voxels = 250;
  uint32_t context = 2;           // unsupervised padding around a crop
  uint64_t seed = 1;
  std::string checkpoint_path;    // empty: no checkpoints
  uint32_t checkpoint_every = 250;
  bool resume = false;            // continue from checkpoint_path when it exists
  std::string loss_log_path;      // CSV: iteration,kl,feature,total,grad_norm,iter_per_s
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by SIGINT) to checkpoint and stop
};

struct TrainProgress {
  uint32_t iteration, iterations;
  double kl, feature, grad_norm, iterations_per_second, seconds_left;
};

struct TrainReport {
  uint32_t iterations_done = 0;
  bool interrupted = false;
  double seconds = 0;
  std::vector<float> kl, feature;  // per iteration
  double first_loss = 0, last_loss = 0;  // mean of the first / last 5% of iterations
  // Mean milliseconds per iteration of each phase.
  double input_ms = 0, forward_ms = 0, loss_ms = 0, backward_ms = 0, optimizer_ms = 0;
  // Loss on fixed validation crops (one per rollout step) before and after training.
  double validation_before = 0, validation_after = 0;
};

// Checks that the exemplar can be cropped (>= crop_min_voxels voxels in total).
Status check_trainable(const VoxelSet& fine, const TrainOptions& o);

// `weights` holds the initial (or resumed) parameters and receives the trained ones.
Status train(const VoxelSet& exemplar_fine, uint32_t coarse_resolution, const TrainOptions& options,
             const Parallel& par, Weights& weights, TrainReport& report,
             const std::function<void(const TrainProgress&)>& progress = nullptr);

}  // namespace exg::gca
