// The valid entries of one column of a row-major index table (rows x stride,
// -1 = none), as (row, entry) pairs: the convolution's per-block lists
// (sparse.cpp) and the trainer's weight-gradient pair lists both walk a kernel
// map's columns this way. About half the entries are -1, in no predictable
// pattern, so both paths are branch-free.
#pragma once

#include <algorithm>
#include <cstdint>

#include "generate/gca/simd_madd.h"  // EXG_GCA_X86, the intrinsics

namespace exg::gca {

// For r in [0, count) with e = col[r * stride] >= 0, in r order: rows[m] =
// row0 + r (Row: uint8_t block slots or uint32_t rows) and entries[m] = e.
// Returns m. The AVX-512 form stores whole vectors: both outputs need 16
// entries of slack past m.
template <class Row>
using ColumnPairsFn = uint32_t (*)(const int32_t* col, uint32_t stride, uint32_t count, uint32_t row0, Row* rows,
                                   uint32_t* entries);

template <class Row>
uint32_t column_pairs_scalar(const int32_t* col, uint32_t stride, uint32_t count, uint32_t row0, Row* rows,
                             uint32_t* entries) {
  uint32_t m = 0;
  for (uint32_t r = 0; r < count; ++r, col += stride) {
    const int32_t e = *col;
    rows[m] = static_cast<Row>(row0 + r);
    entries[m] = static_cast<uint32_t>(std::max(e, 0));
    m += e >= 0 ? 1u : 0u;
  }
  return m;
}

#ifdef EXG_GCA_X86
// 16 rows at a time: gather the column, compress the valid lanes (whole-vector
// stores of the compressed lanes: a masked compress-store is microcoded on many
// CPUs). The scalar loop was a third of the weight gradient's time.
template <class Row>
__attribute__((target("avx512f"))) uint32_t column_pairs_avx512(const int32_t* col, uint32_t stride, uint32_t count,
                                                                uint32_t row0, Row* rows, uint32_t* entries) {
  static_assert(sizeof(Row) == 1 || sizeof(Row) == 4, "rows are bytes or 32-bit");
  const __m512i lane = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
  const __m512i step = _mm512_mullo_epi32(lane, _mm512_set1_epi32(static_cast<int32_t>(stride)));
  uint32_t m = 0;
  for (uint32_t r0 = 0; r0 < count; r0 += 16) {
    const uint32_t left = count - r0;
    const __mmask16 live = left >= 16 ? __mmask16(0xFFFF) : static_cast<__mmask16>((1u << left) - 1u);
    const __m512i v = _mm512_mask_i32gather_epi32(_mm512_set1_epi32(-1), live, step, col + size_t{r0} * stride, 4);
    const __mmask16 ok = _mm512_mask_cmpge_epi32_mask(live, v, _mm512_setzero_si512());
    const __m512i r = _mm512_maskz_compress_epi32(ok, _mm512_add_epi32(lane, _mm512_set1_epi32(static_cast<int32_t>(row0 + r0))));
    _mm512_storeu_si512(entries + m, _mm512_maskz_compress_epi32(ok, v));
    if constexpr (sizeof(Row) == 1) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(rows + m), _mm512_mask_cvtepi32_epi8(_mm_setzero_si128(), __mmask16(0xFFFF), r));
    } else {
      _mm512_storeu_si512(rows + m, r);
    }
    m += static_cast<uint32_t>(__builtin_popcount(ok));
  }
  return m;
}
#endif

// The form for a conv_simd_level() (2: AVX-512F).
template <class Row>
ColumnPairsFn<Row> column_pairs_for(int simd_level) {
#ifdef EXG_GCA_X86
  if (simd_level == 2) return column_pairs_avx512<Row>;
#endif
  (void)simd_level;
  return column_pairs_scalar<Row>;
}

}  // namespace exg::gca
