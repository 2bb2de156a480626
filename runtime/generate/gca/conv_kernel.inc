// The convolution kernel's templates (no include guard: sparse.cpp includes
// this once per SIMD target, each time inside its own namespace and
// EXG_TARGET_BEGIN_* region (simd_madd.h), so the FMA intrinsics of simd_madd.h inline).
// Needs BlockLists, ConvArgs, kTrash, kBlockRows, kSlab and simd::madd.

// One column slab [c0, c0 + SW) of a block.
template <class V, int NV, int INNER>
EXG_ALWAYS_INLINE void conv_slab(const BlockLists& L, const ConvArgs& a, uint32_t c0, const float* wslab) {
  constexpr uint32_t VW = sizeof(V) / sizeof(float), SW = NV * VW;
  constexpr int R = NV >= 8 ? 1 : 8 / NV;
  const uint32_t inner = INNER > 0 ? uint32_t{INNER} : a.inner;
  alignas(64) float buf[(kBlockRows + 1) * SW];
  std::memset(buf + kTrash * SW, 0, SW * sizeof(float));
  for (uint32_t r = 0; r < L.count; ++r) {
    if (a.bias != nullptr) {
      std::memcpy(buf + r * SW, a.bias + c0, SW * sizeof(float));
    } else {
      std::memset(buf + r * SW, 0, SW * sizeof(float));
    }
  }
  for (uint32_t k = 0; k < a.kernel; ++k) {
    const uint32_t n = L.n[k];
    const float* wk = wslab + size_t{k} * inner * SW;
    for (uint32_t e0 = 0; e0 < n; e0 += R) {
      float* dst[R];
      const float* s[R];
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r) {
        const bool ok = e0 + r < n;
        dst[r] = buf + (ok ? L.slot[k][e0 + r] : kTrash) * SW;
        s[r] = a.src + size_t{L.src[k][ok ? e0 + r : 0]} * inner;
      }
      V acc[R][NV];
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) std::memcpy(&acc[r][v], dst[r] + v * VW, sizeof(V));
      // A compile-time inner width unrolls fully (immediate displacements).
#pragma GCC unroll 32
      for (uint32_t ci = 0; ci < inner; ++ci) {
        V w[NV];
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) std::memcpy(&w[v], wk + ci * SW + v * VW, sizeof(V));
#pragma GCC unroll 8
        for (int r = 0; r < R; ++r) {
          const float sv = s[r][ci];
#pragma GCC unroll 8
          for (int v = 0; v < NV; ++v) madd(acc[r][v], sv, w[v]);
        }
      }
#pragma GCC unroll 8
      for (int r = 0; r < R; ++r)
#pragma GCC unroll 8
        for (int v = 0; v < NV; ++v) std::memcpy(dst[r] + v * VW, &acc[r][v], sizeof(V));
    }
  }
  const uint32_t cols = std::min<uint32_t>(SW, a.width - c0);
  for (uint32_t r = 0; r < L.count; ++r) {
    float* out = a.out + size_t{L.row0 + r} * a.width + c0;
    const float* b = buf + r * SW;
    if (a.accumulate) {
      for (uint32_t c = 0; c < cols; ++c) out[c] += b[c];
    } else if (cols == SW) {
      std::memcpy(out, b, SW * sizeof(float));
    } else {
      for (uint32_t c = 0; c < cols; ++c) out[c] = b[c];
    }
  }
}

template <class V, int INNER>
EXG_ALWAYS_INLINE void conv_slabs(const BlockLists& L, const ConvArgs& a) {
  constexpr uint32_t VW = sizeof(V) / sizeof(float);
  for (uint32_t c0 = 0; c0 < a.ldw; c0 += kSlab) {
    const float* wslab = a.w + size_t{a.kernel} * a.inner * c0;
    if (a.ldw - c0 >= 32) {
      conv_slab<V, 32 / VW, INNER>(L, a, c0, wslab);
    } else {
      conv_slab<V, 16 / VW, INNER>(L, a, c0, wslab);
    }
  }
}

template <class V>
EXG_ALWAYS_INLINE void conv_block_t(const BlockLists& L, const ConvArgs& a) {
  switch (a.inner) {
    case 9: conv_slabs<V, 9>(L, a); break;
    case 10: conv_slabs<V, 10>(L, a); break;
    case 16: conv_slabs<V, 16>(L, a); break;
    case 32: conv_slabs<V, 32>(L, a); break;
    default: conv_slabs<V, 0>(L, a); break;
  }
}
