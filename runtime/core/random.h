// Counter-based randomness: splitmix64's finaliser applied to counters. Every
// random choice in the project is a pure function of (seed, counters), never of
// a generator's state or an implementation-defined std:: distribution, so the
// same inputs give the same bytes on any thread count.
#pragma once

#include <cstdint>

namespace exg {

constexpr uint64_t kGoldenGamma = 0x9E3779B97F4A7C15ull;  // 2^64 / golden ratio, splitmix64's increment

// splitmix64's finaliser alone: a bijective 64-bit mixer (also the hash of the
// sparse tensors' coordinate tables).
inline uint64_t mix64(uint64_t x) {
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

inline uint64_t splitmix64(uint64_t x) { return mix64(x + kGoldenGamma); }

// A uniform double in [0, 1) from 64 random bits (their top 53).
inline double unit_double(uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

}  // namespace exg
