#include "bake/bake_train.h"

namespace exg {

Status training_preset(const std::string& name, gca::TrainOptions& o) {
  if (name == "paper") {
    o.iterations = 10000, o.batch = 32, o.learning_rate = 5e-5f;
  } else if (name == "default") {
    o.iterations = 4000, o.batch = 16, o.learning_rate = 3e-4f;
  } else if (name == "tiny") {
    o.iterations = 60, o.batch = 4, o.learning_rate = 1e-3f, o.buffer = 16;
  } else {
    return Status(StatusCode::invalid_argument, "unknown training preset '" + name + "' (paper, default, tiny)");
  }
  return Status();
}

VoxelSet fine_voxels_of(const BundleContents& c) {
  const contents::VoxelLevel& l = c.voxels.levels[0];
  VoxelSet v;
  v.resolution = l.resolution;
  v.keys = l.keys;
  v.features.resize(l.features.size());
  for (size_t i = 0; i < l.features.size(); ++i) v.features[i] = static_cast<float>(l.features[i]) / 127.0f;
  return v;
}

void store_weights(const gca::Weights& w, uint32_t iterations, contents::NetworkWeights& out) {
  out = contents::NetworkWeights();
  out.trained = true;
  out.architecture = w.config.describe();
  out.iterations = iterations;
  for (const gca::TensorInfo& t : w.tensors) {
    contents::Tensor st;
    st.name = t.name;
    st.shape = t.shape;
    st.data.assign(w.data.begin() + static_cast<std::ptrdiff_t>(t.offset),
                    w.data.begin() + static_cast<std::ptrdiff_t>(t.offset + t.size));
    out.tensors.push_back(std::move(st));
  }
}

Status train_into_bundle(BundleContents& contents, gca::Weights& weights, const gca::TrainOptions& options,
                         const Parallel& par, gca::TrainReport& report,
                         const std::function<void(const gca::TrainProgress&)>& progress) {
  const VoxelSet fine = fine_voxels_of(contents);
  EXG_RETURN_IF_ERROR(gca::train(fine, contents.metadata.coarse_resolution, options, par, weights, report, progress));
  if (report.interrupted)
    return Status(StatusCode::internal, "training was interrupted at iteration " +
                                            std::to_string(report.iterations_done) +
                                            "; the checkpoint is kept, run the same command with --resume to continue");
  store_weights(weights, options.iterations, contents.weights);
  return Status();
}

}  // namespace exg
