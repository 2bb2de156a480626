// Backward passes of the GCA network's layers (runtime/generate/gca/sparse.h). Every
// function ACCUMULATES (+=) into its gradient outputs (dx only while
// `accumulate_dx`; false writes dx = the gradient, so the first contribution to
// a buffer needs no cleared memory), and every reduction runs in a fixed order,
// so gradients are bit-identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/parallel.h"
#include "generate/gca/sparse.h"

namespace exg::gca {

// Gradients of conv_forward. x is in_count x cin, dy out_count x cout, W kernel x
// cin x cout. dx (in_count x cin) goes through the transpose (each input row is
// owned by one task); dW (kernel x cin x cout) and db (cout) are reduced over
// fixed blocks of output rows merged in block order. dx, dW and db may be null.
void conv_backward(const KernelMap& map, const float* x, uint32_t cin, const float* W, uint32_t cout, const float* dy,
                   float* dx, float* dW, float* db, const Parallel& par, bool accumulate_dx = true);

// Gradients of group_norm_forward given its saved mean and rstd (samples x groups).
// dx, dgamma and dbeta may be null.
void group_norm_backward(const float* x, uint32_t n, uint32_t channels, uint32_t groups, const int32_t* sample_of,
                         uint32_t samples, const float* gamma, const float* saved_mean, const float* saved_rstd,
                         const float* dy, float* dx, float* dgamma, float* dbeta, const Parallel& par,
                         bool accumulate_dx = true);

// dx += dy where the forward input was > 0.
void relu_backward(const float* x_forward_input, const float* dy, size_t count, float* dx,
                   const Parallel& par = Parallel{}, bool accumulate_dx = true);

// dx += dy * mask / (1 - p), the mask of dropout_forward with the same seed.
void dropout_backward(const float* dy, size_t count, float p, uint64_t seed, float* dx,
                      const Parallel& par = Parallel{}, bool accumulate_dx = true);

}  // namespace exg::gca
