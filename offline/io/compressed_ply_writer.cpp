// PlayCanvas compressed PLY writer: the inverse of compressed_ply_reader.cpp (whose
// header comment documents the layout), packing like splat-transform's
// compressed-chunk.ts: per chunk of 256 the min/max of position, log scale (clamped
// to [-20, 20]) and displayed colour 0.5 + C0 * f_dc, each value stored as an
// unorm of its place in the range, rounded to nearest. All 18 chunk columns are
// written (the colour range is what current readers expect).
//
// Differences from splat-transform, on purpose: Gaussians keep their order (it
// Morton-sorts first, which tightens chunk ranges but renumbers the scene), and SH
// bytes pick the code whose decoded value is nearest (it truncates, which is off by
// up to a whole step next to 0 and 255). Feature channels have no place in the
// format and are dropped. Axes: PLY files are RDF; RUB scenes are flipped.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "io/axis_flip.h"
#include "io/scene_io.h"
#include "util/file.h"

namespace exg::io {
namespace {

constexpr size_t kChunkSize = 256;
constexpr float kMaxAbsLogScale = 20.0f;  // splat-transform clamps scales that are (nearly) infinite
constexpr float kSqrt2 = 1.41421356237309505f;

const char* const kChunkProps[18] = {"min_x",       "min_y",       "min_z",       "max_x",       "max_y",
                                     "max_z",       "min_scale_x", "min_scale_y", "min_scale_z", "max_scale_x",
                                     "max_scale_y", "max_scale_z", "min_r",       "min_g",       "min_b",
                                     "max_r",       "max_g",       "max_b"};

using Bytes = std::vector<uint8_t>;

float clamp01(float t) { return !(t > 0.0f) ? 0.0f : !(t < 1.0f) ? 1.0f : t; }  // NaN -> 0

uint32_t pack_unorm(float t, int bits) {
  const float max = static_cast<float>((1u << bits) - 1u);
  return static_cast<uint32_t>(std::floor(clamp01(t) * max + 0.5f));
}

// Place of v in [lo, hi] as 0..1 (0 for an empty range, like the reader's lerp expects).
float normalize(float v, float lo, float hi) { return hi > lo ? clamp01((v - lo) / (hi - lo)) : 0.0f; }

struct Range {
  float lo = INFINITY, hi = -INFINITY;
  void add(float v) {
    if (!std::isfinite(v)) return;  // keeps the chunk table finite (the reader rejects NaN/Inf)
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void finish() {
    if (lo > hi) lo = hi = 0.0f;
  }
};

// One Gaussian as the format sees it: RDF axes, displayed colour, clamped log scale.
struct Prepared {
  float pos[3], log_scale[3], shown[3], wxyz[4];
  float alpha;
};

Prepared prepare(const GaussianScene& s, size_t i) {
  const bool flip = s.axes == AxisConvention::rub;
  const float f[3] = {1.0f, flip ? -1.0f : 1.0f, flip ? -1.0f : 1.0f};
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  Prepared p;
  for (size_t c = 0; c < 3; ++c) {
    p.pos[c] = f[c] * s.positions[3 * i + c];
    p.log_scale[c] = std::min(kMaxAbsLogScale, std::max(-kMaxAbsLogScale, s.log_scales[3 * i + c]));
    p.shown[c] = 0.5f + kShC0 * s.sh[i * k * 3 + c];
  }
  const float* q = &s.rotations[4 * i];
  p.wxyz[0] = q[0];
  p.wxyz[1] = q[1];
  p.wxyz[2] = f[1] * q[2];
  p.wxyz[3] = f[2] * q[3];
  p.alpha = sigmoid(s.opacity_logits[i]);
  return p;
}

// Chunk table row: 18 floats in kChunkProps order.
struct Chunk {
  Range r[9];  // position xyz, log scale xyz, colour rgb
  void add(const Prepared& p) {
    for (int c = 0; c < 3; ++c) {
      r[c].add(p.pos[c]);
      r[3 + c].add(p.log_scale[c]);
      r[6 + c].add(p.shown[c]);
    }
  }
  void finish() {
    for (Range& x : r) x.finish();
  }
  void row(float out[18]) const {
    for (int g = 0; g < 3; ++g)
      for (int c = 0; c < 3; ++c) {
        out[6 * g + c] = r[3 * g + c].lo;
        out[6 * g + 3 + c] = r[3 * g + c].hi;
      }
  }
};

// 11-10-11 bits, x in the top bits.
uint32_t pack_111011(const float v[3], const Range* r) {
  return (pack_unorm(normalize(v[0], r[0].lo, r[0].hi), 11) << 21) |
         (pack_unorm(normalize(v[1], r[1].lo, r[1].hi), 10) << 11) | pack_unorm(normalize(v[2], r[2].lo, r[2].hi), 11);
}

// Smallest three over rot_0..rot_3 (quaternion_codec.h): the largest |component| is
// made positive and dropped, the others stored as unorm q * sqrt(1/2) + 0.5. A zero
// or non-finite quaternion (no reader makes one) is written as the identity.
uint32_t pack_rotation(const float in[4]) {
  const float norm = std::sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3]);
  float q[4] = {1.0f, 0.0f, 0.0f, 0.0f};
  if (norm > 0.0f && std::isfinite(norm))
    for (int c = 0; c < 4; ++c) q[c] = in[c] / norm;
  uint32_t largest = 0;
  for (uint32_t c = 1; c < 4; ++c)
    if (std::fabs(q[c]) > std::fabs(q[largest])) largest = c;
  const float sign = q[largest] < 0.0f ? -1.0f : 1.0f;
  uint32_t word = largest;
  for (uint32_t c = 0; c < 4; ++c)
    if (c != largest) word = (word << 10) | pack_unorm(sign * q[c] / kSqrt2 + 0.5f, 10);
  return word;
}

uint32_t pack_color(const Prepared& p, const Range* r) {
  uint32_t word = 0;
  for (int c = 0; c < 3; ++c) word = (word << 8) | pack_unorm(normalize(p.shown[c], r[c].lo, r[c].hi), 8);
  return (word << 8) | pack_unorm(p.alpha, 8);
}

// The byte whose decoded value is nearest v. The reader decodes u as (u + 0.5) / 256
// of [-4, 4], except 0 and 255 which mean the ends; so codes 1 and 254 win up to
// 0.75 of a step towards the ends.
uint8_t sh_byte(float v) {
  const float t = v / 8.0f + 0.5f;
  if (!(t >= 0.75f / 256.0f)) return 0;  // NaN -> 0
  if (t >= 1.0f - 0.75f / 256.0f) return 255;
  return static_cast<uint8_t>(std::min(254.0f, std::max(1.0f, std::floor(t * 256.0f))));
}

std::string header_text(size_t n, size_t chunks, int sh_degree) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment Generated by excellgen\nelement chunk " +
                  std::to_string(chunks) + "\n";
  for (const char* p : kChunkProps) h += std::string("property float ") + p + "\n";
  h += "element vertex " + std::to_string(n) + "\n";
  for (const char* p : {"packed_position", "packed_rotation", "packed_scale", "packed_color"})
    h += std::string("property uint ") + p + "\n";
  if (sh_degree > 0) {
    h += "element sh " + std::to_string(n) + "\n";
    for (int k = 0; k < 3 * (sh_coeff_count(sh_degree) - 1); ++k)
      h += "property uchar f_rest_" + std::to_string(k) + "\n";
  }
  return h + "end_header\n";
}

void put_u32(uint8_t* dst, uint32_t v) {
  for (int b = 0; b < 4; ++b) dst[b] = static_cast<uint8_t>(v >> (8 * b));
}

// Chunk row and vertex words of Gaussians [first, first + count).
void encode_chunk(const GaussianScene& s, size_t first, size_t count, uint8_t* chunk_row, uint8_t* vertices) {
  std::vector<Prepared> ps(count);
  Chunk ch;
  for (size_t j = 0; j < count; ++j) {
    ps[j] = prepare(s, first + j);
    ch.add(ps[j]);
  }
  ch.finish();
  float row[18];
  ch.row(row);
  std::memcpy(chunk_row, row, sizeof row);
  for (size_t j = 0; j < count; ++j) {
    uint8_t* v = vertices + 16 * j;
    put_u32(v, pack_111011(ps[j].pos, &ch.r[0]));
    put_u32(v + 4, pack_rotation(ps[j].wxyz));
    put_u32(v + 8, pack_111011(ps[j].log_scale, &ch.r[3]));
    put_u32(v + 12, pack_color(ps[j], &ch.r[6]));
  }
}

// f_rest bytes, channel-major per Gaussian as the PLY stores them.
void encode_sh(const GaussianScene& s, uint8_t* out) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  const bool flip = s.axes == AxisConvention::rub;
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t c = 0; c < 3; ++c)
      for (size_t j = 1; j < k; ++j) {
        const float sign = flip ? kFlipShSign[j - 1] : 1.0f;
        *out++ = sh_byte(sign * s.sh[(i * k + j) * 3 + c]);
      }
}

}  // namespace

std::vector<uint8_t> encode_compressed_ply(const GaussianScene& scene) {
  static_assert(sizeof(float) == 4, "chunk table is float32");
  if (!scene.check_consistent().empty()) return {};
  const size_t n = scene.size();
  const size_t chunks = (n + kChunkSize - 1) / kChunkSize;
  const size_t rest = 3 * static_cast<size_t>(scene.sh_coeffs() - 1);
  const std::string h = header_text(n, chunks, scene.sh_degree);
  Bytes bytes(h.size() + chunks * 18 * 4 + n * 16 + n * rest);
  std::memcpy(bytes.data(), h.data(), h.size());
  uint8_t* table = bytes.data() + h.size();
  uint8_t* vertices = table + chunks * 18 * 4;
  for (size_t c = 0; c < chunks; ++c) {
    const size_t first = c * kChunkSize;
    encode_chunk(scene, first, std::min(kChunkSize, n - first), table + c * 18 * 4, vertices + first * 16);
  }
  encode_sh(scene, vertices + n * 16);
  return bytes;
}

Status write_compressed_ply_file(const GaussianScene& scene, const std::string& path) {
  const std::string bad = scene.check_consistent();
  if (!bad.empty()) return make_error(StatusCode::invalid_argument, path, "cannot write an inconsistent scene: " + bad);
  const std::vector<uint8_t> bytes = encode_compressed_ply(scene);
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg::io
