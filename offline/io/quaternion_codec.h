// "Smallest three" quaternion decoding shared by the SPZ and PlayCanvas readers.
// Both formats drop the component with the largest magnitude (it is recovered
// from unit length) and store a 2-bit index of it plus three 10-bit fields, but
// they disagree on the component order, the field order and the field coding:
//
//   SPZ v3+ (nianticlabs/spz load-spz.cc): components indexed x,y,z,w. Bits 30-31
//   hold the largest index; the other three follow in increasing index order from
//   bit 29 down (the lowest-index one in bits 20-29, the highest in bits 0-9).
//   Each field is sign (bit 9) + 9-bit magnitude of |q_i| / (1/sqrt 2).
//
//   PlayCanvas compressed PLY (splat-transform decompress-ply.ts): components
//   indexed like rot_0..rot_3, i.e. w,x,y,z. Same index and field placement; each
//   field is a 10-bit unorm u with q_i = (u / 1023 - 0.5) * sqrt 2.
//
// Either way the stored three have |q_i| <= 1/sqrt 2 for a valid encoding; a
// hostile one can exceed unit length, so the recovered component is clamped at 0
// (never NaN).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace exg::io {

constexpr float kSqrtHalf = 0.70710678118654752f;

// Fills q[0..3] (in the format's own component order) from the three stored
// values (in increasing component order) and the largest component's index.
inline void place_smallest_three(uint32_t largest, const float stored[3], float q[4]) {
  float sum_sq = 0.0f;
  int s = 0;
  for (uint32_t i = 0; i < 4; ++i) {
    if (i == largest) continue;
    q[i] = stored[s++];
    sum_sq += q[i] * q[i];
  }
  q[largest] = std::sqrt(std::max(0.0f, 1.0f - sum_sq));
}

// The three 10-bit fields of a smallest-three word, lowest component index first.
inline void smallest_three_fields(uint32_t packed, uint32_t fields[3]) {
  fields[0] = (packed >> 20) & 0x3ffu;
  fields[1] = (packed >> 10) & 0x3ffu;
  fields[2] = packed & 0x3ffu;
}

// SPZ v3+ rotation (4 little-endian bytes already assembled) -> x,y,z,w.
inline void decode_spz_smallest_three(uint32_t packed, float xyzw[4]) {
  uint32_t fields[3];
  smallest_three_fields(packed, fields);
  float stored[3];
  for (int k = 0; k < 3; ++k) {
    const float mag = kSqrtHalf * static_cast<float>(fields[k] & 0x1ffu) / 511.0f;
    stored[k] = (fields[k] & 0x200u) ? -mag : mag;
  }
  place_smallest_three(packed >> 30, stored, xyzw);
}

// PlayCanvas packed_rotation -> rot_0..rot_3 (w,x,y,z, the PLY order).
inline void decode_playcanvas_smallest_three(uint32_t packed, float wxyz[4]) {
  uint32_t fields[3];
  smallest_three_fields(packed, fields);
  float stored[3];
  for (int k = 0; k < 3; ++k) stored[k] = (static_cast<float>(fields[k]) / 1023.0f - 0.5f) * (2.0f * kSqrtHalf);
  place_smallest_three(packed >> 30, stored, wxyz);
}

}  // namespace exg::io
