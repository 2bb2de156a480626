// Counter-based randomness: splitmix64's finaliser applied to counters. Every
// random choice in the project is a pure function of (seed, counters), never of
// a generator's state or an implementation-defined std:: distribution, so the
// same inputs give the same bytes on any thread count.
#pragma once

#include <cstdint>

namespace exg {

inline uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

}  // namespace exg
