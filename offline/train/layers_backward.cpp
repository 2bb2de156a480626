#include "train/layers_backward.h"

#include <algorithm>
#include <cstring>
#include <vector>

#include "generate/gca/column_pairs.h"
#include "generate/gca/simd_madd.h"
#include "train/dropout.h"

namespace exg::gca {
namespace {

// ------------------------------------------------------------ weight gradient

// dW[k] = sum over valid (o, i = idx[o][k]) of x[i] (outer) dy[o], as a tile
// T[b][a] = sum_p bc[p][b] * vec[p][a]: the vector operand (contiguous columns a)
// is whichever of dy / x has a width that is a multiple of 16, the other is
// broadcast. Each tile element sums its pairs in ascending o: the SIMD width,
// blocking and thread count do not change results.
struct DwArgs {
  const float* vec = nullptr;  // vector operand rows
  uint32_t vld = 0;            // its row stride (>= apad)
  const float* bc = nullptr;   // broadcast operand rows
  uint32_t bld = 0;
  bool vec_is_out = true;  // vector rows indexed by output o (dy), else by input i (x)
  uint32_t apad = 0;       // tile row width, a multiple of 16
  uint32_t b = 0;          // tile rows
};

using simd::madd;
using simd::v16f;
using simd::v4f;
using simd::v8f;

// The kernels, compiled once per target (dw_kernel.inc).
namespace kernel_sse {
#include "train/dw_kernel.inc"
}  // namespace kernel_sse
void dw_k_sse(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  kernel_sse::dw_k<v4f, 8>(a, po, pi, np, tile);
}
#ifdef EXG_GCA_X86
EXG_TARGET_BEGIN_AVX2
namespace kernel_avx2 {
#include "train/dw_kernel.inc"
}  // namespace kernel_avx2
void dw_k_avx2(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  kernel_avx2::dw_k<v8f, 8>(a, po, pi, np, tile);
}
EXG_TARGET_END
EXG_TARGET_BEGIN_AVX512
namespace kernel_avx512 {
#include "train/dw_kernel.inc"
}  // namespace kernel_avx512
void dw_k_avx512(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  kernel_avx512::dw_k<v16f, 16>(a, po, pi, np, tile);
}
EXG_TARGET_END
#else
void dw_k_avx2(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  dw_k_sse(a, po, pi, np, tile);
}
void dw_k_avx512(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  dw_k_sse(a, po, pi, np, tile);
}
#endif

constexpr uint32_t kDwRows = 2048;  // output rows per partial (fixed: thread-independent)

uint32_t round16(uint32_t v) { return (v + 15u) & ~15u; }

void conv_weight_grad(const KernelMap& map, const float* x, uint32_t cin, uint32_t cout, const float* dy, float* dW,
                      float* db, const Parallel& par) {
  const uint32_t kk = map.kernel, n = map.out_count;
  if (n == 0) return;
  DwArgs a;
  thread_local std::vector<float> dy_pad;
  a.vec_is_out = cout % 16 == 0 || cin % 16 != 0;
  if (a.vec_is_out) {
    a.apad = round16(cout);
    a.b = cin;
    a.vec = dy;
    a.vld = cout;
    a.bc = x;
    a.bld = cin;
    if (a.apad != cout) {
      dy_pad.assign(size_t{n} * a.apad, 0.0f);
      for (size_t o = 0; o < n; ++o) std::memcpy(&dy_pad[o * a.apad], dy + o * cout, cout * sizeof(float));
      a.vec = dy_pad.data();
      a.vld = a.apad;
    }
  } else {
    a.apad = cin;
    a.b = cout;
    a.vec = x;
    a.vld = cin;
    a.bc = dy;
    a.bld = cout;
  }
  using DwFn = void (*)(const DwArgs&, const uint32_t*, const uint32_t*, uint32_t, float*);
  const int level = conv_simd_level();
  const DwFn fn = level == 2 ? dw_k_avx512 : level == 1 ? dw_k_avx2 : dw_k_sse;
  const ColumnPairsFn<uint32_t> pairs = column_pairs_for<uint32_t>(level);
  const uint32_t blocks = (n + kDwRows - 1) / kDwRows;
  const size_t tile = size_t{a.b} * a.apad, per_block = kk * tile;
  // Per-thread buffers of the calling thread (tasks must not name thread_locals).
  thread_local std::vector<float> tl_partial, tl_dbp;
  std::vector<float>& partial = tl_partial;
  std::vector<float>& dbp = tl_dbp;
  if (dW != nullptr) partial.resize(blocks * per_block);
  if (db != nullptr) dbp.assign(size_t{blocks} * cout, 0.0f);
  par.for_each(blocks, [&](uint32_t blk) {
    const uint32_t o0 = blk * kDwRows, o1 = std::min(n, o0 + kDwRows);
    if (db != nullptr) {
      float* d = dbp.data() + size_t{blk} * cout;
      for (uint32_t o = o0; o < o1; ++o)
        for (uint32_t c = 0; c < cout; ++c) d[c] += dy[size_t{o} * cout + c];
    }
    if (dW == nullptr) return;
    uint32_t po[kDwRows + 16], pi[kDwRows + 16];  // slack: column_pairs.h
    for (uint32_t k = 0; k < kk; ++k) {
      const uint32_t np = pairs(map.idx.data() + size_t{o0} * kk + k, kk, o1 - o0, o0, po, pi);
      fn(a, po, pi, np, partial.data() + blk * per_block + k * tile);
    }
  });
  // Merge the blocks in order, in double; one task per kernel offset.
  if (dW != nullptr) {
    par.for_each(kk, [&](uint32_t k) {
      std::vector<double> sum(tile, 0.0);
      for (uint32_t blk = 0; blk < blocks; ++blk) {
        const float* p = partial.data() + blk * per_block + k * tile;
        for (size_t e = 0; e < tile; ++e) sum[e] += p[e];
      }
      float* d = dW + size_t{k} * cin * cout;
      for (uint32_t ci = 0; ci < cin; ++ci)
        for (uint32_t co = 0; co < cout; ++co) {
          const size_t e = a.vec_is_out ? size_t{ci} * a.apad + co : size_t{co} * a.apad + ci;
          d[size_t{ci} * cout + co] += static_cast<float>(sum[e]);
        }
    });
  }
  if (db != nullptr) {
    for (uint32_t c = 0; c < cout; ++c) {
      double s = 0.0;
      for (uint32_t blk = 0; blk < blocks; ++blk) s += dbp[size_t{blk} * cout + c];
      db[c] += static_cast<float>(s);
    }
  }
}

constexpr uint32_t kNormBlock = 1024;  // rows per float partial (fixed: thread-independent)

}  // namespace

void conv_backward(const KernelMap& map, const float* x, uint32_t cin, const float* W, uint32_t cout, const float* dy,
                   float* dx, float* dW, float* db, const Parallel& par, bool accumulate_dx) {
  if (dx != nullptr) conv_transpose_accumulate(map, dy, cout, W, cin, dx, par, accumulate_dx);
  if (dW != nullptr || db != nullptr) conv_weight_grad(map, x, cin, cout, dy, dW, db, par);
}

void group_norm_backward(const float* x, uint32_t n, uint32_t channels, uint32_t groups, const int32_t* sample_of,
                         uint32_t samples, const float* gamma, const float* saved_mean, const float* saved_rstd,
                         const float* dy, float* dx, float* dgamma, float* dbeta, const Parallel& par,
                         bool accumulate_dx) {
  if (channels == 0 || groups == 0 || samples == 0 || n == 0) return;
  const uint32_t cpg = channels / groups;
  const size_t sc = size_t{samples} * channels;
  // Per (sample, channel) mean and rstd of its group, so rows vectorise over channels.
  std::vector<float> mean_c(sc), rstd_c(sc), gam(channels, 1.0f);
  if (gamma != nullptr) std::copy(gamma, gamma + channels, gam.begin());
  for (size_t s = 0; s < samples; ++s)
    for (uint32_t c = 0; c < channels; ++c) {
      mean_c[s * channels + c] = saved_mean[s * groups + c / cpg];
      rstd_c[s * channels + c] = saved_rstd[s * groups + c / cpg];
    }
  // Pass 1, per block of rows (float), merged in block order (double): per
  // (sample, channel) sum(dy xhat) and sum(dy). Everything else follows from
  // these: dgamma, dbeta, and the group sums of gamma dy and gamma dy xhat.
  const uint32_t blocks = (n + kNormBlock - 1) / kNormBlock;
  thread_local std::vector<float> tl_partial;
  std::vector<float>& partial = tl_partial;
  partial.assign(size_t{blocks} * sc * 2, 0.0f);
  par.for_each(blocks, [&](uint32_t blk) {
    float* p = partial.data() + size_t{blk} * sc * 2;
    const uint32_t i1 = std::min(n, (blk + 1) * kNormBlock);
    for (uint32_t i = blk * kNormBlock; i < i1; ++i) {
      const size_t so = size_t(sample_of[i]) * channels;
      const float* xr = x + size_t{i} * channels;
      const float* dr = dy + size_t{i} * channels;
      const float* m = mean_c.data() + so;
      const float* r = rstd_c.data() + so;
      float* p3 = p + 2 * so;
      float* p4 = p3 + channels;
      for (uint32_t c = 0; c < channels; ++c) {
        p3[c] += dr[c] * ((xr[c] - m[c]) * r[c]);
        p4[c] += dr[c];
      }
    }
  });
  std::vector<double> total(sc * 2, 0.0);
  for (uint32_t blk = 0; blk < blocks; ++blk)
    for (size_t e = 0; e < sc * 2; ++e) total[e] += partial[size_t{blk} * sc * 2 + e];
  for (uint32_t c = 0; c < channels; ++c) {
    double sg = 0.0, sb = 0.0;
    for (size_t s = 0; s < samples; ++s) {
      sg += total[2 * s * channels + c];
      sb += total[2 * s * channels + channels + c];
    }
    if (dgamma != nullptr) dgamma[c] += static_cast<float>(sg);
    if (dbeta != nullptr) dbeta[c] += static_cast<float>(sb);
  }
  if (dx == nullptr) return;
  // dx = rstd * (g dy - mean(g dy) - xhat * mean(g dy xhat)), means over each
  // (sample, group); m1, m2 expanded per (sample, channel).
  std::vector<uint32_t> count(samples, 0);
  for (uint32_t i = 0; i < n; ++i) ++count[size_t(sample_of[i])];
  std::vector<float> m1(sc), m2(sc);
  for (size_t s = 0; s < samples; ++s) {
    const double m = static_cast<double>(count[s]) * cpg;
    for (uint32_t g = 0; g < groups; ++g) {
      double s1 = 0.0, s2 = 0.0;
      for (uint32_t c = g * cpg; c < (g + 1) * cpg; ++c) {
        s1 += double{gam[c]} * total[2 * s * channels + channels + c];
        s2 += double{gam[c]} * total[2 * s * channels + c];
      }
      for (uint32_t c = g * cpg; c < (g + 1) * cpg; ++c) {
        m1[s * channels + c] = m > 0 ? static_cast<float>(s1 / m) : 0.0f;
        m2[s * channels + c] = m > 0 ? static_cast<float>(s2 / m) : 0.0f;
      }
    }
  }
  par.for_each(blocks, [&](uint32_t blk) {
    const uint32_t i1 = std::min(n, (blk + 1) * kNormBlock);
    for (uint32_t i = blk * kNormBlock; i < i1; ++i) {
      const size_t so = size_t(sample_of[i]) * channels;
      const float* xr = x + size_t{i} * channels;
      const float* dr = dy + size_t{i} * channels;
      const float* m = mean_c.data() + so;
      const float* r = rstd_c.data() + so;
      const float* a1 = m1.data() + so;
      const float* a2 = m2.data() + so;
      float* out = dx + size_t{i} * channels;
      for (uint32_t c = 0; c < channels; ++c) {
        const float xhat = (xr[c] - m[c]) * r[c];
        out[c] = (accumulate_dx ? out[c] : 0.0f) + r[c] * (gam[c] * dr[c] - a1[c] - xhat * a2[c]);
      }
    }
  });
}

void relu_backward(const float* x_forward_input, const float* dy, size_t count, float* dx, const Parallel& par,
                   bool accumulate_dx) {
  if (dx == nullptr) return;
  par.for_ranges(count, kElementwiseChunk, [&](size_t begin, size_t end) {
    if (accumulate_dx) {
      for (size_t i = begin; i < end; ++i) dx[i] += x_forward_input[i] > 0.0f ? dy[i] : 0.0f;
    } else {
      for (size_t i = begin; i < end; ++i) dx[i] = x_forward_input[i] > 0.0f ? dy[i] : 0.0f;
    }
  });
}

void dropout_backward(const float* dy, size_t count, float p, uint64_t seed, float* dx, const Parallel& par,
                      bool accumulate_dx) {
  if (dx == nullptr) return;
  const float scale = p <= 0.0f ? 1.0f : p < 1.0f ? 1.0f / (1.0f - p) : 0.0f;
  const uint32_t threshold = dropout_threshold(p);
  par.for_ranges(count, kElementwiseChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      const float g = dropout_kept(seed, i, threshold) ? dy[i] * scale : 0.0f;
      dx[i] = accumulate_dx ? dx[i] + g : g;
    }
  });
}

}  // namespace exg::gca
