// Backward passes of the GCA network's layers (runtime/gca/sparse.h). Every
// function ACCUMULATES (+=) into its gradient outputs, and every reduction runs
// in a fixed order, so gradients are bit-identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "gca/sparse.h"

namespace exg::gca {

// The weight gradient's work lists of one map: for each block of output rows
// and kernel offset, the valid (output, input) row pairs. They depend on the
// map only, so every convolution over the map shares them (building them per
// convolution was a third of the weight gradient's time).
struct WeightGradPairs {
  static constexpr uint32_t kBlockRows = 2048;  // fixed: results are thread-independent
  uint32_t blocks = 0, kernel = 0;
  std::vector<uint32_t> count;   // blocks x kernel
  std::vector<uint32_t> po, pi;  // list (block, k) at ((block * kernel) + k) * kBlockRows
  void build(const KernelMap& map, const Parallel& par);
};

// Gradients of conv_forward. x is in_count x cin, dy out_count x cout, W kernel x
// cin x cout. dx (in_count x cin) goes through the transpose (each input row is
// owned by one task); dW (kernel x cin x cout) and db (cout) are reduced over
// fixed blocks of output rows merged in block order. dx, dW and db may be null.
// `pairs`, when given, must be built from `map` (else they are built here).
void conv_backward(const KernelMap& map, const float* x, uint32_t cin, const float* W, uint32_t cout, const float* dy,
                   float* dx, float* dW, float* db, const Parallel& par, const WeightGradPairs* pairs = nullptr);

// Gradients of group_norm_forward given its saved mean and rstd (samples x groups).
// dx, dgamma and dbeta may be null.
void group_norm_backward(const float* x, uint32_t n, uint32_t channels, uint32_t groups, const int32_t* sample_of,
                         uint32_t samples, const float* gamma, const float* saved_mean, const float* saved_rstd,
                         const float* dy, float* dx, float* dgamma, float* dbeta, const Parallel& par);

// dx += dy where the forward input was > 0.
void relu_backward(const float* x_forward_input, const float* dy, size_t count, float* dx,
                   const Parallel& par = Parallel{});

// dx += dy * mask / (1 - p), the mask of dropout_forward with the same seed.
void dropout_backward(const float* dy, size_t count, float p, uint64_t seed, float* dx,
                      const Parallel& par = Parallel{});

}  // namespace exg::gca
