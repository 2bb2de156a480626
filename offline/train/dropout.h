// Inverted dropout for training the GCA network: the forward kernel the
// trainer hands to gca::forward (ForwardOptions::dropout) and the mask the
// backward pass (layers_backward.h) recomputes. Inference never drops.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "core/parallel.h"

namespace exg::gca {

// Inverted dropout: y = x * mask / (1 - p) where mask[i] = hash(seed, i) >= p.
// Only used in training; the mask is a pure function of (seed, index).
void dropout_forward(const float* x, size_t count, float p, uint64_t seed, float* y, const Parallel& par = Parallel{});

// The hash behind the mask: 32-bit arithmetic, so the loops over it vectorise
// (a 64-bit hash per element cost 4% of a training iteration).
inline uint32_t dropout_hash(uint64_t seed, size_t index) {
  uint32_t h = static_cast<uint32_t>(index) * 0x9E3779B1u ^ static_cast<uint32_t>(seed);
  h ^= h >> 16;
  h *= 0x85EBCA6Bu;
  h ^= h >> 13;
  h *= 0xC2B2AE35u;
  h ^= h >> 16;
  h ^= static_cast<uint32_t>(seed >> 32);
  h *= 0x27D4EB2Fu;
  return h ^ (h >> 15);
}
// Element i is kept when its 24-bit uniform (hash >> 8) / 2^24 >= p, i.e. when
// hash >> 8 >= ceil(p 2^24) (exact: the scaling is by a power of two).
inline uint32_t dropout_threshold(float p) {
  return p <= 0.0f ? 0u : p >= 1.0f ? (1u << 24) : static_cast<uint32_t>(std::ceil(p * 16777216.0f));
}
inline bool dropout_kept(uint64_t seed, size_t index, uint32_t threshold) {
  return (dropout_hash(seed, index) >> 8) >= threshold;
}
inline bool dropout_keep(uint64_t seed, size_t index, float p) { return dropout_kept(seed, index, dropout_threshold(p)); }

}  // namespace exg::gca
