#include "train/dropout.h"

#include <cstring>

#include "generate/gca/sparse.h"

namespace exg::gca {

void dropout_forward(const float* x, size_t count, float p, uint64_t seed, float* y, const Parallel& par) {
  if (p <= 0.0f) {
    if (y != x) std::memmove(y, x, count * sizeof(float));
    return;
  }
  const float scale = p < 1.0f ? 1.0f / (1.0f - p) : 0.0f;
  const uint32_t threshold = dropout_threshold(p);
  par.for_ranges(count, kElementwiseChunk, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) y[i] = dropout_kept(seed, i, threshold) ? x[i] * scale : 0.0f;
  });
}

}  // namespace exg::gca
