#include "train/unet_backward.h"

#include "train/layers_backward.h"

namespace exg::gca {

void backward(const Weights& w, Tape& t, std::vector<float>& grad, const Parallel& par) {
  for (size_t i = 0; i < t.buffers.size(); ++i) {
    Buffer& b = t.buffers[i];
    if (static_cast<int32_t>(i) != t.output || b.grad.size() != b.data.size()) b.grad.assign(b.data.size(), 0.0f);
  }
  auto P = [&](int32_t tensor) { return w.data.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  auto G = [&](int32_t tensor) { return grad.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  size_t gn_index = t.gn_offsets.size();
  for (size_t k = t.ops.size(); k-- > 0;) {
    const Op& op = t.ops[k];
    Buffer& y = t.buffers[static_cast<size_t>(op.out)];
    Buffer& a = t.buffers[static_cast<size_t>(op.in0)];
    // The network input (buffer 0) needs no gradient.
    float* da = op.in0 == 0 ? nullptr : a.grad.data();
    switch (op.kind) {
      case OpKind::conv:
        conv_backward(t.maps[static_cast<size_t>(op.map)], a.data.data(), a.channels, P(op.weight), y.channels,
                      y.grad.data(), da, G(op.weight), G(op.bias), par);
        break;
      case OpKind::group_norm: {
        const size_t off = t.gn_offsets[--gn_index];
        group_norm_backward(a.data.data(), a.rows, a.channels, w.config.groups,
                            t.sample_of[static_cast<size_t>(op.level)].data(), t.samples, P(op.weight),
                            &t.gn_mean[off], &t.gn_rstd[off], y.grad.data(), da, G(op.weight), G(op.bias), par);
        break;
      }
      case OpKind::relu:
        relu_backward(a.data.data(), y.grad.data(), y.grad.size(), da);
        break;
      case OpKind::dropout:
        dropout_backward(y.grad.data(), y.grad.size(), w.config.dropout, op.seed, da);
        break;
      case OpKind::add: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        for (size_t i = 0; i < y.grad.size(); ++i) {
          a.grad[i] += y.grad[i];
          b.grad[i] += y.grad[i];
        }
        break;
      }
      case OpKind::concat: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        const size_t ca = a.channels, cb = b.channels;
        for (size_t r = 0; r < y.rows; ++r) {
          for (size_t c = 0; c < ca; ++c) a.grad[r * ca + c] += y.grad[r * (ca + cb) + c];
          for (size_t c = 0; c < cb; ++c) b.grad[r * cb + c] += y.grad[r * (ca + cb) + ca + c];
        }
        break;
      }
    }
  }
}

}  // namespace exg::gca
