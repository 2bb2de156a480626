// Training as part of a bake: presets, and storing the trained weights in the
// bundle's weights section.
#pragma once

#include <functional>
#include <string>

#include "bake/bundle_file.h"
#include "train/trainer.h"

namespace exg {

// Presets (measured on the 2-core development machine, see README):
//   paper    10,000 iterations, batch 32, lr 5e-5 (the paper's schedule)
//   default   4,000 iterations, batch 16, lr 3e-4 (about 3.5 minutes on a 2-core machine)
//   tiny        60 iterations, batch  4, lr 1e-3 (tests and smoke runs)
Status training_preset(const std::string& name, gca::TrainOptions& out);

// The exemplar's fine voxels as the trainer sees them (features de-quantised
// exactly as the runtime reads them from the bundle).
VoxelSet fine_voxels_of(const BundleContents& contents);

// Trains from `initial` weights on the bundle's exemplar and stores the result.
Status train_into_bundle(BundleContents& contents, gca::Weights& weights, const gca::TrainOptions& options,
                         const Parallel& par, gca::TrainReport& report,
                         const std::function<void(const gca::TrainProgress&)>& progress = nullptr);

// Writes weights into the schema object (trained flag, architecture, tensors).
void store_weights(const gca::Weights& w, uint32_t iterations, contents::NetworkWeights& out);

}  // namespace exg
