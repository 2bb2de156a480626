// Quantisation of the Gaussian bank (one place for encode and decode so the
// baker and the runtime cannot disagree):
//   position  3 x u8  offset inside the fine voxel, decoded at bin centres (q + 0.5) / 256
//   log-scale 3 x u8  linear in the bank's [min, max]
//   opacity   u8      sigmoid(opacity) * 255 (the precision of .splat)
//   rotation  3 x u8  smallest-three in 24 bits (little endian): 2-bit index of the
//                     largest |component| (made positive) in bits 22-23, then the other
//                     three in index order, 7 bits each in bits 15-21, 8-14 and 1-7, in
//                     [-1/sqrt2, 1/sqrt2]; bit 0 is zero. 7 bits match the precision of
//                     the 8-bit quaternions of .splat captures.
//   SH        u8      DC and higher bands each linear in their own [min, max]
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace exg::bank_codec {

constexpr float kInvSqrt2 = 0.70710678118654752f;

inline uint8_t encode_unit(float t) {  // t in [0, 1] -> round to 0..255
  const float v = std::min(std::max(t, 0.0f), 1.0f) * 255.0f + 0.5f;
  return static_cast<uint8_t>(std::min(v, 255.0f));
}
inline uint8_t encode_range(float v, float lo, float hi) { return encode_unit(hi > lo ? (v - lo) / (hi - lo) : 0.0f); }
inline float decode_range(uint8_t q, float lo, float hi) { return lo + (hi - lo) * static_cast<float>(q) / 255.0f; }

inline uint8_t encode_position(float offset_in_voxel) {  // [0, 1) -> bin
  const float t = std::floor(offset_in_voxel * 256.0f);
  return static_cast<uint8_t>(std::min(std::max(t, 0.0f), 255.0f));
}
inline float decode_position(uint8_t q) { return (static_cast<float>(q) + 0.5f) / 256.0f; }

// Opacity logit from the 8-bit opacity; 0 and 255 are clamped like .splat readers do.
inline float decode_opacity_logit(uint8_t q) {
  const float a = std::min(std::max(static_cast<float>(q) / 255.0f, 1e-6f), 1.0f - 1e-6f);
  return std::log(a / (1.0f - a));
}

// Returns the 24-bit code.
inline uint32_t encode_rotation(const float q_in[4]) {
  float q[4];
  const float n = std::sqrt(q_in[0] * q_in[0] + q_in[1] * q_in[1] + q_in[2] * q_in[2] + q_in[3] * q_in[3]);
  for (int i = 0; i < 4; ++i) q[i] = n > 0 ? q_in[i] / n : (i == 0 ? 1.0f : 0.0f);
  int largest = 0;
  for (int i = 1; i < 4; ++i)
    if (std::fabs(q[i]) > std::fabs(q[largest])) largest = i;
  const float sign = q[largest] < 0 ? -1.0f : 1.0f;
  uint32_t bits = static_cast<uint32_t>(largest) << 22;
  int shift = 15;
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const float t = (sign * q[i] * kInvSqrt2 + 0.5f) * 127.0f + 0.5f;  // [-1/sqrt2, 1/sqrt2] -> [0, 127]
    const uint32_t v = static_cast<uint32_t>(std::min(std::max(t, 0.0f), 127.0f));
    bits |= v << shift;
    shift -= 7;
  }
  return bits;
}

inline void decode_rotation(uint32_t bits, float q[4]) {  // bits: the 24-bit code
  const int largest = static_cast<int>((bits >> 22) & 3u);
  int shift = 15;
  float sum = 0;
  for (int i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const float v = static_cast<float>((bits >> shift) & 127u) / 127.0f;
    q[i] = (v - 0.5f) / kInvSqrt2;
    sum += q[i] * q[i];
    shift -= 7;
  }
  q[largest] = std::sqrt(std::max(0.0f, 1.0f - sum));
}

}  // namespace exg::bank_codec
