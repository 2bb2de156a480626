// The weight gradient's tile kernel templates (no include guard:
// layers_backward.cpp includes this once per SIMD target, each time inside its
// own namespace and EXG_TARGET_BEGIN_* region (simd_madd.h), so the FMA intrinsics of
// gca/simd_madd.h inline). Needs DwArgs and simd::madd.

template <class V, int NV, int CB>
EXG_ALWAYS_INLINE void dw_tile(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, uint32_t a0,
                               uint32_t b0, float* tile) {
  constexpr uint32_t VW = sizeof(V) / sizeof(float);
  V acc[CB][NV];
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c)
#pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) acc[c][v] = V{};
  for (uint32_t p = 0; p < np; ++p) {
    const uint32_t vr = a.vec_is_out ? po[p] : pi[p];
    const uint32_t br = a.vec_is_out ? pi[p] : po[p];
    const float* vrow = a.vec + size_t{vr} * a.vld + a0;
    const float* brow = a.bc + size_t{br} * a.bld + b0;
    V vv[NV];
#pragma GCC unroll 16
    for (int v = 0; v < NV; ++v) std::memcpy(&vv[v], vrow + v * VW, sizeof(V));
#pragma GCC unroll 16
    for (int c = 0; c < CB; ++c) {
      const float s = brow[c];
#pragma GCC unroll 16
      for (int v = 0; v < NV; ++v) madd(acc[c][v], s, vv[v]);
    }
  }
#pragma GCC unroll 16
  for (int c = 0; c < CB; ++c) std::memcpy(tile + size_t{b0 + c} * a.apad + a0, acc[c], sizeof(acc[c]));
}

// Rows of the tile in chunks of CB, CB/2, ..., 1.
template <class V, int NV, int CB>
EXG_ALWAYS_INLINE void dw_rows(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, uint32_t a0,
                               uint32_t& b0, float* tile) {
  for (; b0 + CB <= a.b; b0 += CB) dw_tile<V, NV, CB>(a, po, pi, np, a0, b0, tile);
  if constexpr (CB > 1) dw_rows<V, NV, CB / 2>(a, po, pi, np, a0, b0, tile);
}

// Column slabs of 32 (or a last one of 16); accumulators <= `budget` registers.
template <class V, int budget>
EXG_ALWAYS_INLINE void dw_k(const DwArgs& a, const uint32_t* po, const uint32_t* pi, uint32_t np, float* tile) {
  constexpr uint32_t VW = sizeof(V) / sizeof(float);
  constexpr int nv32 = 32 / VW, nv16 = 16 / VW;
  for (uint32_t a0 = 0; a0 < a.apad; a0 += 32) {
    uint32_t b0 = 0;
    if (a.apad - a0 >= 32) {
      dw_rows<V, nv32, std::max(1, budget / nv32)>(a, po, pi, np, a0, b0, tile);
    } else {
      dw_rows<V, nv16, std::max(1, budget / nv16)>(a, po, pi, np, a0, b0, tile);
    }
  }
}
