// The GCA transition kernel (sdk/docs/method.md section 4): a shallow sparse U-Net.
//
//   input  [occupancy | 8 features | conditioning] on U = state u conditioning
//   level 0: conv3 in->w, blocks x residual(w)                       (skip 0)
//   level l: down2 w_{l-1}->w_l, blocks x residual(w_l)              (skip l)
//   up:      up2 w_{l+1}->w_l, concat skip l, conv3 2w_l->w_l, blocks x residual
//   head:    group norm, relu, output conv over the L1 ball of radius 2 from U
//            onto the candidate set N(s): 1 occupancy logit + 8 feature means
//   residual(c): x + conv3(dropout(relu(gn(conv3(relu(gn(x)))))))
//
// Normalisation is group norm per sample: it behaves identically in training
// (batches of 32 states of very different sizes) and in inference (one state),
// with no running statistics to fold or to drift, unlike batch norm.
//
// The forward pass records a tape of operations and buffers; training runs the
// backward pass over the same tape (offline/train), so training and inference
// share one forward implementation.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "generate/gca/sparse.h"

namespace exg::gca {

constexpr uint32_t kInputChannels = 10;   // occupancy, 8 features, conditioning
constexpr uint32_t kOutputChannels = 9;   // logit, 8 feature means

struct UNetConfig {
  uint32_t width = 16;
  uint32_t levels = 2;
  uint32_t blocks = 1;
  uint32_t groups = 4;    // group-norm groups (must divide every level's width)
  float dropout = 0.1f;
  std::string describe() const;  // "gca-unet-v1 width=16 levels=2 blocks=1 groups=4 dropout=0.1"
  static Status parse(const std::string& text, UNetConfig& out);
  Status validate() const;
};

struct TensorInfo {
  std::string name;
  std::vector<uint32_t> shape;
  size_t offset = 0;
  size_t size = 0;
};

// All parameters in one flat array (so the optimiser is a loop over floats).
struct Weights {
  UNetConfig config;
  std::vector<TensorInfo> tensors;
  std::vector<float> data;
  const TensorInfo* find(const std::string& name) const;
  size_t parameter_count() const { return data.size(); }
};

// Declares every tensor of the network for `config` (data zeroed).
Weights declare_weights(const UNetConfig& config);

// One batch of states prepared for the network.
struct NetworkInput {
  CoordSet coords;                 // level 0: union of state and conditioning, per sample
  std::vector<float> features;     // coords.size() x kInputChannels
  CoordSet candidates;             // N(s) per sample
  uint32_t samples = 1;
};

enum class OpKind : uint8_t { conv, group_norm, relu, dropout, add, concat };

struct Op {
  OpKind kind;
  int32_t in0 = -1, in1 = -1, out = -1;  // buffer ids
  int32_t map = -1;                      // conv: kernel map id
  int32_t weight = -1, bias = -1;        // tensor ids (conv W/b, gn gamma/beta)
  int32_t level = 0;                     // coordinate level of the op's rows (gn, dropout seed)
  uint64_t seed = 0;                     // dropout
};

struct Buffer {
  uint32_t rows = 0, channels = 0;
  std::vector<float> data;
  std::vector<float> grad;  // filled by the backward pass
};

// Everything one forward pass produced: coordinate levels, kernel maps, the tape,
// and the buffers (kept for the backward pass).
struct Tape {
  std::vector<CoordSet> levels;              // level 0 = NetworkInput.coords
  std::vector<std::vector<int32_t>> sample_of;  // per level
  std::vector<KernelMap> maps;
  std::vector<Op> ops;
  std::vector<Buffer> buffers;
  std::vector<float> gn_mean, gn_rstd;       // saved statistics, per gn op
  std::vector<size_t> gn_offsets;            // into gn_mean / gn_rstd
  int32_t output = -1;                        // buffer id: candidates x kOutputChannels
  uint32_t samples = 1;
};

// Training's dropout kernel (offline/train/dropout.h): inference passes none,
// so the library a game links carries no training code.
using DropoutFn = void (*)(const float* x, size_t count, float p, uint64_t seed, float* y, const Parallel& par);

struct ForwardOptions {
  DropoutFn dropout = nullptr;  // set: training (dropout layers active with the config's rate)
  uint64_t dropout_seed = 0;
};

// Runs the network; on return tape.buffers[tape.output] holds the outputs for
// input.candidates (row i = candidate i).
Status forward(const Weights& w, const NetworkInput& input, const ForwardOptions& options, const Parallel& par,
               Tape& tape);

}  // namespace exg::gca
