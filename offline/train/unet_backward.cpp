#include "train/unet_backward.h"

#include "train/layers_backward.h"

#include <algorithm>

namespace exg::gca {

void backward(const Weights& w, Tape& t, std::vector<float>& grad, const Parallel& par) {
  // Gradient buffers keep their memory between iterations (resize, then clear
  // in parallel: one thread clearing them all cost 3% of an iteration).
  for (size_t i = 0; i < t.buffers.size(); ++i) {
    Buffer& b = t.buffers[i];
    if (static_cast<int32_t>(i) == t.output && b.grad.size() == b.data.size()) continue;
    b.grad.resize(b.data.size());
    float* g = b.grad.data();
    par.for_ranges(b.grad.size(), kElementwiseChunk, [g](size_t begin, size_t end) {
      std::fill(g + begin, g + end, 0.0f);
    });
  }
  auto P = [&](int32_t tensor) { return w.data.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  auto G = [&](int32_t tensor) { return grad.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  size_t gn_index = t.gn_offsets.size();
  // Weight-gradient work lists, built for each map by its first convolution
  // (kept between calls: their memory stays touched).
  thread_local std::vector<WeightGradPairs> pairs;
  pairs.resize(t.maps.size());
  std::vector<bool> built(t.maps.size(), false);
  for (size_t k = t.ops.size(); k-- > 0;) {
    const Op& op = t.ops[k];
    Buffer& y = t.buffers[static_cast<size_t>(op.out)];
    Buffer& a = t.buffers[static_cast<size_t>(op.in0)];
    // The network input (buffer 0) needs no gradient.
    float* da = op.in0 == 0 ? nullptr : a.grad.data();
    switch (op.kind) {
      case OpKind::conv: {
        const size_t m = static_cast<size_t>(op.map);
        if (!built[m]) pairs[m].build(t.maps[m], par), built[m] = true;
        conv_backward(t.maps[m], a.data.data(), a.channels, P(op.weight), y.channels, y.grad.data(), da, G(op.weight),
                      G(op.bias), par, &pairs[m]);
        break;
      }
      case OpKind::group_norm: {
        const size_t off = t.gn_offsets[--gn_index];
        group_norm_backward(a.data.data(), a.rows, a.channels, w.config.groups,
                            t.sample_of[static_cast<size_t>(op.level)].data(), t.samples, P(op.weight),
                            &t.gn_mean[off], &t.gn_rstd[off], y.grad.data(), da, G(op.weight), G(op.bias), par);
        break;
      }
      case OpKind::relu:
        relu_backward(a.data.data(), y.grad.data(), y.grad.size(), da, par);
        break;
      case OpKind::dropout:
        dropout_backward(y.grad.data(), y.grad.size(), w.config.dropout, op.seed, da, par);
        break;
      case OpKind::add: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        float *ga = a.grad.data(), *gb = b.grad.data();
        const float* gy = y.grad.data();
        par.for_ranges(y.grad.size(), kElementwiseChunk, [&](size_t begin, size_t end) {
          for (size_t i = begin; i < end; ++i) {
            ga[i] += gy[i];
            gb[i] += gy[i];
          }
        });
        break;
      }
      case OpKind::concat: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        const size_t ca = a.channels, cb = b.channels;
        float *ga = a.grad.data(), *gb = b.grad.data();
        const float* gy = y.grad.data();
        par.for_ranges(y.rows, kElementwiseChunk / (ca + cb), [&](size_t begin, size_t end) {
          for (size_t r = begin; r < end; ++r) {
            for (size_t c = 0; c < ca; ++c) ga[r * ca + c] += gy[r * (ca + cb) + c];
            for (size_t c = 0; c < cb; ++c) gb[r * cb + c] += gy[r * (ca + cb) + ca + c];
          }
        });
        break;
      }
    }
  }
}

}  // namespace exg::gca
