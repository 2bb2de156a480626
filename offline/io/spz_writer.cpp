// SPZ writer: the inverse of spz_reader.cpp (whose header comment documents the
// layouts). Version 3 is one gzip member (what every SPZ loader reads); version 4
// is the plain header, TOC and one zstd stream per non-empty array, as the spz
// library writes it (SH omitted at degree 0, so 5 or 6 streams, TOC at byte 32).
//
// Quantisation is the reader's decode inverted with round to nearest, values
// clamped to each byte's range. SH bytes use all 8 bits (the spz library's default
// packer rounds SH1 to 5 and higher bands to 4 bits to help gzip; both decode the
// same way). Flags are 0: GaussianScene has no anti-aliasing field and no
// extension records are written. Feature channels have no place in SPZ and are
// dropped.
//
// Axes: SPZ stores RUB. RDF and unknown scenes are flipped by F = diag(1,-1,-1)
// (its own inverse, so the reader's sign table applies unchanged); RUB scenes are
// written as they are.
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstring>

#include "io/quaternion_codec.h"
#include "io/axis_flip.h"
#include "io/scene_io.h"
#include "util/file.h"

namespace exg::io {
namespace {

constexpr uint32_t kSpzMagic = 0x5053474eu;  // "NGSP" little endian
constexpr int kMaxFractionalBits = 23;       // keeps the 24-bit value's sign bit
constexpr double kMaxFixed = 8388607.0;      // 2^23 - 1
constexpr float kColorScale = 0.15f;
constexpr int kZstdLevel = 12;  // plant: 2% smaller than level 3 for 3x the encode time; decode speed unchanged


enum Attr { kPositions, kAlphas, kColors, kScales, kRotations, kSh, kAttrCount };
using Bytes = std::vector<uint8_t>;

// Round to nearest, clamped to [0, 255] (NaN gives 0: no float->int UB).
uint8_t to_u8(float v) {
  if (!(v > 0.0f)) return 0;
  if (!(v < 255.0f)) return 255;
  return static_cast<uint8_t>(std::lround(v));
}

void put_u32(Bytes& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(Bytes& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

Status bad_argument(const std::string& why) { return Status(StatusCode::invalid_argument, "SPZ writer: " + why); }

Status check_inputs(const GaussianScene& scene, const SpzWriteOptions& o) {
  if (o.version != 3 && o.version != 4)
    return bad_argument("version " + std::to_string(o.version) + " cannot be written (3 = gzip, 4 = zstd streams)");
  if (o.fractional_bits < 0 || o.fractional_bits > kMaxFractionalBits)
    return bad_argument("fractional_bits " + std::to_string(o.fractional_bits) + " outside 0..23");
  const std::string bad = scene.check_consistent();
  if (!bad.empty()) return bad_argument("inconsistent scene: " + bad);
  if (scene.size() > UINT32_MAX)
    return bad_argument(std::to_string(scene.size()) + " Gaussians do not fit a u32 count");
  return Status();
}

// --- attribute encoding -------------------------------------------------------

Status encode_positions(const GaussianScene& s, int fractional_bits, bool flip, Bytes& out) {
  const double sign[3] = {1.0, flip ? -1.0 : 1.0, flip ? -1.0 : 1.0};
  const double scale = std::ldexp(1.0, fractional_bits);
  out.resize(9 * s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t c = 0; c < 3; ++c) {
      const double fixed = std::round(sign[c] * static_cast<double>(s.positions[3 * i + c]) * scale);
      if (!(std::fabs(fixed) <= kMaxFixed))  // also catches NaN
        return bad_argument("Gaussian " + std::to_string(i) + " position component " + std::to_string(c) + " (" +
                            std::to_string(s.positions[3 * i + c]) + ") does not fit 24-bit fixed point with " +
                            std::to_string(fractional_bits) + " fractional bits (|value| < " +
                            std::to_string(std::ldexp(1.0, 23 - fractional_bits)) + "); use fewer fractional bits");
      const uint32_t u = static_cast<uint32_t>(static_cast<int32_t>(fixed));
      for (size_t b = 0; b < 3; ++b) out[9 * i + 3 * c + b] = static_cast<uint8_t>(u >> (8 * b));
    }
  }
  return Status();
}

void encode_alphas_colors_scales(const GaussianScene& s, Bytes a[kAttrCount]) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  a[kAlphas].resize(s.size());
  a[kColors].resize(3 * s.size());
  a[kScales].resize(3 * s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    a[kAlphas][i] = to_u8(sigmoid(s.opacity_logits[i]) * 255.0f);
    for (size_t c = 0; c < 3; ++c) {
      a[kColors][3 * i + c] = to_u8(s.sh[i * k * 3 + c] * (kColorScale * 255.0f) + 127.5f);
      a[kScales][3 * i + c] = to_u8((s.log_scales[3 * i + c] + 10.0f) * 16.0f);
    }
  }
}

// Smallest three as the spz library packs it: the largest |component| of the unit
// x,y,z,w quaternion is dropped (sign folded into the others), each other one
// becomes sign bit + 9-bit magnitude of |q| / sqrt(1/2).
uint32_t pack_smallest_three(const float xyzw[4]) {
  uint32_t largest = 0;
  for (uint32_t i = 1; i < 4; ++i)
    if (std::fabs(xyzw[i]) > std::fabs(xyzw[largest])) largest = i;
  const bool negate = xyzw[largest] < 0.0f;
  uint32_t word = largest;
  for (uint32_t i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const uint32_t sign = (xyzw[i] < 0.0f) != negate ? 1u : 0u;
    const uint32_t mag = std::min(511u, static_cast<uint32_t>(511.0f * std::fabs(xyzw[i]) / kSqrtHalf + 0.5f));
    word = (word << 10) | (sign << 9) | mag;
  }
  return word;
}

// Scene w,x,y,z -> unit x,y,z,w in the file's axes; a zero or non-finite quaternion
// (which no reader produces) is written as the identity.
void file_quaternion(const float* wxyz, bool flip, float xyzw[4]) {
  const float f = flip ? -1.0f : 1.0f;
  const float q[4] = {wxyz[1], f * wxyz[2], f * wxyz[3], wxyz[0]};
  const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const bool usable = norm > 0.0f && std::isfinite(norm);
  for (int c = 0; c < 4; ++c) xyzw[c] = usable ? q[c] / norm : (c == 3 ? 1.0f : 0.0f);
}

void encode_rotations(const GaussianScene& s, bool flip, Bytes& out) {
  out.resize(4 * s.size());
  for (size_t i = 0; i < s.size(); ++i) {
    float q[4];
    file_quaternion(&s.rotations[4 * i], flip, q);
    const uint32_t word = pack_smallest_three(q);
    for (size_t b = 0; b < 4; ++b) out[4 * i + b] = static_cast<uint8_t>(word >> (8 * b));
  }
}

void encode_sh(const GaussianScene& s, bool flip, Bytes& out) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  out.resize(s.size() * (k - 1) * 3);
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = 1; j < k; ++j) {
      const float sign = flip ? kFlipShSign[j - 1] : 1.0f;
      for (size_t c = 0; c < 3; ++c)
        out[(i * (k - 1) + (j - 1)) * 3 + c] = to_u8(sign * s.sh[(i * k + j) * 3 + c] * 128.0f + 128.0f);
    }
}

Status encode_arrays(const GaussianScene& s, const SpzWriteOptions& o, Bytes a[kAttrCount]) {
  const bool flip = s.axes != AxisConvention::rub;
  EXG_RETURN_IF_ERROR(encode_positions(s, o.fractional_bits, flip, a[kPositions]));
  encode_alphas_colors_scales(s, a);
  encode_rotations(s, flip, a[kRotations]);
  encode_sh(s, flip, a[kSh]);
  return Status();
}

// --- containers -------------------------------------------------------------

// The 15 header bytes both versions share, then v3's reserved byte or v4's stream count.
Bytes header_start(const GaussianScene& s, const SpzWriteOptions& o, uint8_t last) {
  Bytes h;
  put_u32(h, kSpzMagic);
  put_u32(h, static_cast<uint32_t>(o.version));
  put_u32(h, static_cast<uint32_t>(s.size()));
  h.push_back(static_cast<uint8_t>(s.sh_degree));
  h.push_back(static_cast<uint8_t>(o.fractional_bits));
  h.push_back(0);  // flags
  h.push_back(last);
  return h;
}

// One gzip member at zlib's default level, as the spz library writes (level 9 saves
// 0.01% on the plant for 25% more time). zlib counts input in 32-bit units, so big
// buffers go in slices.
Status gzip(const Bytes& raw, Bytes& out) {
  z_stream zs{};
  if (deflateInit2(&zs, Z_DEFAULT_COMPRESSION, Z_DEFLATED, 16 + MAX_WBITS, 9, Z_DEFAULT_STRATEGY) != Z_OK)
    return Status(StatusCode::out_of_memory, "SPZ writer: could not initialise zlib");
  out.resize(deflateBound(&zs, static_cast<uLong>(raw.size())) + 64);
  size_t in_pos = 0, out_pos = 0;
  int rc = Z_OK;
  while (rc == Z_OK) {
    if (out_pos == out.size()) out.resize(out.size() * 2);
    const size_t in_n = std::min<size_t>(raw.size() - in_pos, UINT_MAX);
    const size_t out_n = std::min<size_t>(out.size() - out_pos, UINT_MAX);
    zs.next_in = const_cast<Bytef*>(raw.data() + in_pos);
    zs.avail_in = static_cast<uInt>(in_n);
    zs.next_out = out.data() + out_pos;
    zs.avail_out = static_cast<uInt>(out_n);
    rc = deflate(&zs, in_pos + in_n == raw.size() ? Z_FINISH : Z_NO_FLUSH);
    in_pos += in_n - zs.avail_in;
    out_pos += out_n - zs.avail_out;
  }
  deflateEnd(&zs);
  if (rc != Z_STREAM_END)
    return Status(StatusCode::internal, "SPZ writer: zlib deflate failed (" + std::to_string(rc) + ")");
  out.resize(out_pos);
  return Status();
}

Status write_v3(const GaussianScene& s, const SpzWriteOptions& o, const Bytes a[kAttrCount], Bytes& out) {
  Bytes raw = header_start(s, o, 0);
  for (int k = 0; k < kAttrCount; ++k) raw.insert(raw.end(), a[k].begin(), a[k].end());
  return gzip(raw, out);
}

Status zstd(const Bytes& raw, Bytes& out) {
  out.resize(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), kZstdLevel);
  if (ZSTD_isError(n))
    return Status(StatusCode::internal, std::string("SPZ writer: zstd failed: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return Status();
}

Status write_v4(const GaussianScene& s, const SpzWriteOptions& o, const Bytes a[kAttrCount], Bytes& out) {
  std::vector<Bytes> streams;
  Bytes toc;
  for (int k = 0; k < kAttrCount; ++k) {
    if (a[k].empty()) continue;
    streams.emplace_back();
    EXG_RETURN_IF_ERROR(zstd(a[k], streams.back()));
    put_u64(toc, streams.back().size());
    put_u64(toc, a[k].size());
  }
  out = header_start(s, o, static_cast<uint8_t>(streams.size()));
  put_u32(out, 32);               // TOC right after the header: no extension records
  out.insert(out.end(), 12, 0);  // reserved
  out.insert(out.end(), toc.begin(), toc.end());
  for (const Bytes& st : streams) out.insert(out.end(), st.begin(), st.end());
  return Status();
}

}  // namespace

Status encode_spz(const GaussianScene& scene, const SpzWriteOptions& options, std::vector<uint8_t>& out) {
  out.clear();
  EXG_RETURN_IF_ERROR(check_inputs(scene, options));
  Bytes arrays[kAttrCount];
  EXG_RETURN_IF_ERROR(encode_arrays(scene, options, arrays));
  Status st = options.version == 3 ? write_v3(scene, options, arrays, out) : write_v4(scene, options, arrays, out);
  if (!st.ok()) out.clear();
  return st;
}

std::vector<uint8_t> encode_spz(const GaussianScene& scene, const SpzWriteOptions& options) {
  std::vector<uint8_t> out;
  (void)encode_spz(scene, options, out);  // out is empty on error
  return out;
}

Status write_spz_file(const GaussianScene& scene, const std::string& path, const SpzWriteOptions& options) {
  std::vector<uint8_t> bytes;
  Status st = encode_spz(scene, options, bytes);
  if (!st.ok()) return Status(st.code(), path + ": " + st.message());
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg::io
