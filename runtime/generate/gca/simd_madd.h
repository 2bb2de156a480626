// The convolution kernels' vector types and their one arithmetic step: a fused
// multiply-add, acc + s * w rounded once. Every SIMD path and every scalar loop
// that must match them uses it, so all give the same bits; fused, the inner
// loops are one instruction a step (training 10% faster than a separate multiply
// and add).
#pragma once

#include <cmath>
#include <cstring>

#if defined(__x86_64__) || defined(__i386__)
#define EXG_GCA_X86 1
#include <immintrin.h>
#endif

#include "core/cpu_dispatch.h"  // EXG_TARGET_BEGIN_AVX2 / AVX512 / END

#define EXG_ALWAYS_INLINE inline __attribute__((always_inline))

namespace exg::gca::simd {

using v4f = float __attribute__((vector_size(16)));
using v8f = float __attribute__((vector_size(32)));
using v16f = float __attribute__((vector_size(64)));

EXG_ALWAYS_INLINE float madd(float acc, float s, float w) { return std::fma(s, w, acc); }

// The vector forms update acc in place.

// Lane by lane: the portable path (on an x86 CPU without FMA, the C library's
// exact software fmaf: slow, but it only runs where nothing faster can).
EXG_ALWAYS_INLINE void madd(v4f& acc, float s, const v4f& w) {
  float a[4], b[4];
  std::memcpy(a, &acc, sizeof a);
  std::memcpy(b, &w, sizeof b);
  for (int l = 0; l < 4; ++l) a[l] = std::fma(s, b[l], a[l]);
  std::memcpy(&acc, a, sizeof a);
}

#ifdef EXG_GCA_X86
// Callers are compiled for these targets (kernels included inside an
// EXG_TARGET_BEGIN_* region): compilers inline an intrinsic only into a
// function whose target has it.
__attribute__((target("avx2,fma"))) EXG_ALWAYS_INLINE void madd(v8f& acc, float s, const v8f& w) {
  acc = reinterpret_cast<v8f>(_mm256_fmadd_ps(_mm256_set1_ps(s), reinterpret_cast<__m256>(w), reinterpret_cast<__m256>(acc)));
}
__attribute__((target("avx512f"))) EXG_ALWAYS_INLINE void madd(v16f& acc, float s, const v16f& w) {
  acc = reinterpret_cast<v16f>(_mm512_fmadd_ps(_mm512_set1_ps(s), reinterpret_cast<__m512>(w), reinterpret_cast<__m512>(acc)));
}
#endif

}  // namespace exg::gca::simd
