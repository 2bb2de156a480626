#include "train/unet_backward.h"

#include "train/layers_backward.h"

#include <algorithm>

namespace exg::gca {
namespace {

void clear(std::vector<float>& g, const Parallel& par) {
  float* p = g.data();
  par.for_ranges(g.size(), kElementwiseChunk, [p](size_t begin, size_t end) { std::fill(p + begin, p + end, 0.0f); });
}

// dst = src (first contribution) or dst += src.
void add_into(float* dst, const float* src, size_t n, bool accumulate, const Parallel& par) {
  par.for_ranges(n, kElementwiseChunk, [&](size_t begin, size_t end) {
    if (accumulate) {
      for (size_t i = begin; i < end; ++i) dst[i] += src[i];
    } else {
      std::copy(src + begin, src + end, dst + begin);
    }
  });
}

}  // namespace

void attach_head_transpose(const NetworkInput& input, Tape& tape, const Parallel& par) {
  for (const Op& op : tape.ops) {
    if (op.out != tape.output || op.kind != OpKind::conv) continue;
    thread_local KernelMap reverse;
    gather_map(input.candidates, tape.levels[0], offsets_l1_ball2(), reverse, par);
    KernelMap& head = tape.maps[static_cast<size_t>(op.map)];
    head.transpose_idx.swap(reverse.idx);
    head.transpose_mirrored = true;
    return;
  }
}

void backward(const Weights& w, Tape& t, std::vector<float>& grad, const Parallel& par) {
  // Gradient buffers keep their memory between iterations. None is cleared:
  // walking the ops backwards, the first contribution to a buffer writes it
  // and later ones add (clearing and re-reading every buffer cost 5% of an
  // iteration); a buffer read before anything wrote it is cleared then.
  std::vector<bool> written(t.buffers.size(), false);
  for (size_t i = 0; i < t.buffers.size(); ++i) {
    Buffer& b = t.buffers[i];
    if (static_cast<int32_t>(i) == t.output && b.grad.size() == b.data.size()) {
      written[i] = true;  // the loss's gradient
      continue;
    }
    b.grad.resize(b.data.size());
  }
  // First contribution to buffer `id`?  Marks it written.
  auto first = [&written](int32_t id) {
    const bool was = written[static_cast<size_t>(id)];
    written[static_cast<size_t>(id)] = true;
    return !was;
  };
  auto P = [&](int32_t tensor) { return w.data.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  auto G = [&](int32_t tensor) { return grad.data() + w.tensors[static_cast<size_t>(tensor)].offset; };
  size_t gn_index = t.gn_offsets.size();
  for (size_t k = t.ops.size(); k-- > 0;) {
    const Op& op = t.ops[k];
    Buffer& y = t.buffers[static_cast<size_t>(op.out)];
    Buffer& a = t.buffers[static_cast<size_t>(op.in0)];
    if (first(op.out)) clear(y.grad, par);  // nothing downstream used this output
    // The network input (buffer 0) needs no gradient.
    float* da = op.in0 == 0 ? nullptr : a.grad.data();
    const bool acc_a = da != nullptr && !first(op.in0);
    switch (op.kind) {
      case OpKind::conv:
        conv_backward(t.maps[static_cast<size_t>(op.map)], a.data.data(), a.channels, P(op.weight), y.channels,
                      y.grad.data(), da, G(op.weight), G(op.bias), par, acc_a);
        break;
      case OpKind::group_norm: {
        const size_t off = t.gn_offsets[--gn_index];
        group_norm_backward(a.data.data(), a.rows, a.channels, w.config.groups,
                            t.sample_of[static_cast<size_t>(op.level)].data(), t.samples, P(op.weight),
                            &t.gn_mean[off], &t.gn_rstd[off], y.grad.data(), da, G(op.weight), G(op.bias), par, acc_a);
        break;
      }
      case OpKind::relu:
        relu_backward(a.data.data(), y.grad.data(), y.grad.size(), da, par, acc_a);
        break;
      case OpKind::dropout:
        dropout_backward(y.grad.data(), y.grad.size(), w.config.dropout, op.seed, da, par, acc_a);
        break;
      case OpKind::add: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        if (da != nullptr) add_into(da, y.grad.data(), y.grad.size(), acc_a, par);
        if (op.in1 != 0) add_into(b.grad.data(), y.grad.data(), y.grad.size(), !first(op.in1), par);
        break;
      }
      case OpKind::concat: {
        Buffer& b = t.buffers[static_cast<size_t>(op.in1)];
        const size_t ca = a.channels, cb = b.channels;
        const bool acc_b = op.in1 != 0 && !first(op.in1);
        float* db = op.in1 == 0 ? nullptr : b.grad.data();
        const float* gy = y.grad.data();
        par.for_ranges(y.rows, kElementwiseChunk / (ca + cb), [&](size_t begin, size_t end) {
          for (size_t r = begin; r < end; ++r) {
            const float* row = gy + r * (ca + cb);
            if (da != nullptr)
              for (size_t c = 0; c < ca; ++c) da[r * ca + c] = (acc_a ? da[r * ca + c] : 0.0f) + row[c];
            if (db != nullptr)
              for (size_t c = 0; c < cb; ++c) db[r * cb + c] = (acc_b ? db[r * cb + c] : 0.0f) + row[ca + c];
          }
        });
        break;
      }
    }
  }
}

}  // namespace exg::gca
