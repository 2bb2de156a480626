// Training checkpoints: weights, AdamW moments and the iteration, in one file
// written atomically ("EXGCKPT1", config, counts, arrays, CRC-32). Resuming
// restores the optimisation exactly; the replay buffer starts afresh.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"
#include "generate/gca/unet.h"

namespace exg::gca {

struct AdamState {
  uint64_t step = 0;
  std::vector<float> m, v;
};

bool checkpoint_exists(const std::string& path);
Status save_checkpoint(const std::string& path, const Weights& w, const AdamState& adam, uint32_t iteration);
// Fails when the checkpoint's network differs from `w.config`.
Status load_checkpoint(const std::string& path, Weights& w, AdamState& adam, uint32_t& iteration);

}  // namespace exg::gca
