// SPZ reader tests. Files are built here byte by byte from Gaussians chosen in
// SPZ's own RUB frame (small encoders below follow the format description in
// offline/io/spz_reader.cpp), then decoded and compared with the expected RDF
// values within the quantisation step of each field.
#include <doctest/doctest.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "io/scene_io.h"

using exg::AxisConvention;
using exg::GaussianScene;
using exg::Status;
using exg::StatusCode;
using exg::io::read_spz;

namespace {

using Bytes = std::vector<uint8_t>;

// Tolerances: half a quantisation step of each encoding (plus float slack).
constexpr float kPosTol12 = 0.5f / 4096.0f + 1e-6f;     // 24-bit fixed point, 12 fractional bits
constexpr float kLogScaleTol = 0.5f / 16.0f + 1e-6f;    // u8 (log s + 10) * 16
constexpr float kAlphaTol = 0.5f / 255.0f + 1e-6f;      // u8 sigmoid * 255, compared as sigmoid
constexpr float kColorTol = 0.5f / (0.15f * 255.0f) + 1e-6f;  // u8 f_dc * 0.15 * 255 + 127.5
constexpr float kShTol = 0.5f / 128.0f + 1e-6f;         // u8 v * 128 + 128
constexpr float kRot8Tol = 0.01f;                       // 3 x u8 xyz (w recovered from them)
constexpr float kRot10Tol = 0.002f;                     // smallest three, 9-bit magnitudes

// A Gaussian as SPZ stores it: RUB axes, quaternion x,y,z,w, SH coefficient-major (K-1) x 3.
struct RubGaussian {
  float pos[3];
  float log_scale[3];
  float quat_xyzw[4];
  float opacity_logit;
  float dc[3];
  std::vector<float> sh;
};

struct SpzParams {
  uint32_t version = 3;
  int sh_degree = 0;
  uint8_t fractional_bits = 12;
  uint8_t flags = 0;
};

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

uint8_t q8(float v) { return static_cast<uint8_t>(std::min(255.0f, std::max(0.0f, std::round(v)))); }

void put_u32(Bytes& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_u64(Bytes& b, uint64_t v) {
  for (int i = 0; i < 8; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}

void normalize4(const float in[4], float out[4]) {
  const float n = std::sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3]);
  for (int i = 0; i < 4; ++i) out[i] = in[i] / n;
}

Bytes gzip(const Bytes& raw) {
  z_stream zs{};
  REQUIRE(deflateInit2(&zs, Z_BEST_COMPRESSION, Z_DEFLATED, 31, 8, Z_DEFAULT_STRATEGY) == Z_OK);  // 31: gzip wrapper
  Bytes out(deflateBound(&zs, static_cast<uLong>(raw.size())) + 64);
  zs.next_in = const_cast<Bytef*>(raw.data());
  zs.avail_in = static_cast<uInt>(raw.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  REQUIRE(deflate(&zs, Z_FINISH) == Z_STREAM_END);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

Bytes zstd(const Bytes& raw) {
  Bytes out(ZSTD_compressBound(raw.size()));
  const size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 3);
  REQUIRE(!ZSTD_isError(n));
  out.resize(n);
  return out;
}

// Float16 bits of values the v1 test uses (exactly representable).
uint16_t half_bits(float v) {
  if (v == 1.5f) return 0x3E00;
  if (v == -2.25f) return 0xC080;
  if (v == 0.125f) return 0x3000;
  if (v == 0.0f) return 0x0000;
  FAIL("no float16 encoding for test value " << v);
  return 0;
}

void pack_position(const RubGaussian& g, const SpzParams& p, Bytes& out) {
  for (int c = 0; c < 3; ++c) {
    if (p.version == 1) {
      const uint16_t h = half_bits(g.pos[c]);
      out.push_back(static_cast<uint8_t>(h & 0xff));
      out.push_back(static_cast<uint8_t>(h >> 8));
      continue;
    }
    const int32_t fixed = static_cast<int32_t>(std::lround(g.pos[c] * std::ldexp(1.0f, p.fractional_bits)));
    for (int b = 0; b < 3; ++b) out.push_back(static_cast<uint8_t>((static_cast<uint32_t>(fixed) >> (8 * b)) & 0xff));
  }
}

// v1-v2: x,y,z bytes of the normalised quaternion with w made non-negative.
void pack_rotation_first_three(const RubGaussian& g, Bytes& out) {
  float q[4];
  normalize4(g.quat_xyzw, q);
  const float s = q[3] < 0 ? -1.0f : 1.0f;
  for (int c = 0; c < 3; ++c) out.push_back(q8(s * q[c] * 127.5f + 127.5f));
}

// v3+: index of the largest |component| in bits 30-31, then the other three in
// increasing index order, each sign bit + 9-bit magnitude of |q| * sqrt 2.
void pack_rotation_smallest_three(const RubGaussian& g, Bytes& out) {
  float q[4];
  normalize4(g.quat_xyzw, q);
  uint32_t largest = 0;
  for (uint32_t i = 1; i < 4; ++i)
    if (std::fabs(q[i]) > std::fabs(q[largest])) largest = i;
  const bool negate = q[largest] < 0;
  uint32_t word = largest;
  for (uint32_t i = 0; i < 4; ++i) {
    if (i == largest) continue;
    const uint32_t sign = ((q[i] < 0) != negate) ? 1u : 0u;
    const uint32_t mag = static_cast<uint32_t>(511.0f * std::fabs(q[i]) / 0.70710678f + 0.5f);
    word = (word << 10) | (sign << 9) | mag;
  }
  put_u32(out, word);
}

// The six attribute arrays in file order.
std::vector<Bytes> pack_arrays(const std::vector<RubGaussian>& gs, const SpzParams& p) {
  std::vector<Bytes> a(6);
  for (const RubGaussian& g : gs) {
    pack_position(g, p, a[0]);
    a[1].push_back(q8(sigmoid(g.opacity_logit) * 255.0f));
    for (int c = 0; c < 3; ++c) a[2].push_back(q8(g.dc[c] * (0.15f * 255.0f) + 127.5f));
    for (int c = 0; c < 3; ++c) a[3].push_back(q8((g.log_scale[c] + 10.0f) * 16.0f));
    if (p.version >= 3) pack_rotation_smallest_three(g, a[4]);
    else pack_rotation_first_three(g, a[4]);
    for (float v : g.sh) a[5].push_back(q8(v * 128.0f + 128.0f));
  }
  return a;
}

Bytes legacy_raw(const std::vector<RubGaussian>& gs, const SpzParams& p, uint32_t num_points) {
  Bytes raw;
  put_u32(raw, 0x5053474e);
  put_u32(raw, p.version);
  put_u32(raw, num_points);
  raw.push_back(static_cast<uint8_t>(p.sh_degree));
  raw.push_back(p.fractional_bits);
  raw.push_back(p.flags);
  raw.push_back(0);
  for (const Bytes& a : pack_arrays(gs, p)) raw.insert(raw.end(), a.begin(), a.end());
  return raw;
}

Bytes legacy_file(const std::vector<RubGaussian>& gs, const SpzParams& p) {
  return gzip(legacy_raw(gs, p, static_cast<uint32_t>(gs.size())));
}

Bytes v4_header(uint32_t num_points, int sh_degree, uint8_t fractional_bits, uint8_t flags, uint8_t num_streams,
                uint32_t toc) {
  Bytes b;
  put_u32(b, 0x5053474e);
  put_u32(b, 4);
  put_u32(b, num_points);
  b.push_back(static_cast<uint8_t>(sh_degree));
  b.push_back(fractional_bits);
  b.push_back(flags);
  b.push_back(num_streams);
  put_u32(b, toc);
  b.insert(b.end(), 12, 0);
  return b;
}

// v4: header, optional extension records, TOC, one zstd stream per non-empty array.
Bytes v4_file(const std::vector<RubGaussian>& gs, SpzParams p, const Bytes& extensions = {}) {
  p.version = 4;
  std::vector<Bytes> streams;
  Bytes toc;
  for (const Bytes& a : pack_arrays(gs, p)) {
    if (a.empty()) continue;
    streams.push_back(zstd(a));
    put_u64(toc, streams.back().size());
    put_u64(toc, a.size());
  }
  const uint8_t flags = static_cast<uint8_t>(p.flags | (extensions.empty() ? 0 : 0x2));
  Bytes out = v4_header(static_cast<uint32_t>(gs.size()), p.sh_degree, p.fractional_bits, flags,
                        static_cast<uint8_t>(streams.size()), static_cast<uint32_t>(32 + extensions.size()));
  out.insert(out.end(), extensions.begin(), extensions.end());
  out.insert(out.end(), toc.begin(), toc.end());
  for (const Bytes& s : streams) out.insert(out.end(), s.begin(), s.end());
  return out;
}

Bytes extension_record(uint32_t type, const Bytes& payload) {
  Bytes b;
  put_u32(b, type);
  put_u32(b, static_cast<uint32_t>(payload.size()));
  b.insert(b.end(), payload.begin(), payload.end());
  return b;
}

// Distinct SH values in [-0.9, 0.9], coefficient-major with colour innermost.
std::vector<float> test_sh(int degree, int seed) {
  const int n = 3 * ((degree + 1) * (degree + 1) - 1);
  std::vector<float> sh(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) sh[static_cast<size_t>(i)] = 0.9f * std::sin(1.7f * static_cast<float>(i + 1) + static_cast<float>(seed));
  return sh;
}

std::vector<RubGaussian> test_gaussians(int degree) {
  std::vector<RubGaussian> gs = {
      {{1.5f, -2.25f, 0.125f}, {-3.0f, -4.5f, -1.25f}, {0.1f, -0.2f, 0.3f, 0.9f}, 1.2f, {0.5f, -0.25f, 1.0f}, {}},
      {{-0.75f, 3.5f, -7.0f}, {-6.0f, -2.0f, -5.5f}, {-0.7f, 0.4f, 0.2f, -0.3f}, -2.0f, {-1.5f, 0.0f, 2.0f}, {}},
      {{0.0f, 0.0f, 0.0f}, {-9.0f, 5.0f, 0.0f}, {0.05f, 0.6f, -0.75f, 0.2f}, 0.0f, {0.1f, 0.2f, -0.3f}, {}},
  };
  for (size_t i = 0; i < gs.size(); ++i) gs[i].sh = test_sh(degree, static_cast<int>(i));
  return gs;
}

// What the reader must produce from a RUB Gaussian: F = diag(1,-1,-1) applied.
void expected_rdf_position(const RubGaussian& g, float out[3]) {
  out[0] = g.pos[0];
  out[1] = -g.pos[1];
  out[2] = -g.pos[2];
}

void expected_rdf_quat_wxyz(const RubGaussian& g, float out[4]) {
  float q[4];
  normalize4(g.quat_xyzw, q);
  out[0] = q[3];
  out[1] = q[0];
  out[2] = -q[1];
  out[3] = -q[2];
}

// Rotates v by the unit quaternion (w,x,y,z).
void rotate(const float q[4], const float v[3], float out[3]) {
  const float w = q[0], x = q[1], y = q[2], z = q[3];
  const float t[3] = {2 * (y * v[2] - z * v[1]), 2 * (z * v[0] - x * v[2]), 2 * (x * v[1] - y * v[0])};
  out[0] = v[0] + w * t[0] + (y * t[2] - z * t[1]);
  out[1] = v[1] + w * t[1] + (z * t[0] - x * t[2]);
  out[2] = v[2] + w * t[2] + (x * t[1] - y * t[0]);
}

// Real SH basis k = 1..15 in the 3DGS order and sign convention.
float sh_basis(int k, const float d[3]) {
  const float x = d[0], y = d[1], z = d[2];
  const float xx = x * x, yy = y * y, zz = z * z;
  switch (k) {
    case 1: return -0.4886025f * y;
    case 2: return 0.4886025f * z;
    case 3: return -0.4886025f * x;
    case 4: return 1.0925484f * x * y;
    case 5: return -1.0925484f * y * z;
    case 6: return 0.3153916f * (2 * zz - xx - yy);
    case 7: return -1.0925484f * x * z;
    case 8: return 0.5462742f * (xx - yy);
    case 9: return -0.5900436f * y * (3 * xx - yy);
    case 10: return 2.8906114f * x * y * z;
    case 11: return -0.4570458f * y * (4 * zz - xx - yy);
    case 12: return 0.3731763f * z * (2 * zz - 3 * xx - 3 * yy);
    case 13: return -0.4570458f * x * (4 * zz - xx - yy);
    case 14: return 1.4453057f * z * (xx - yy);
    case 15: return -0.5900436f * x * (xx - 3 * yy);
  }
  return 0.0f;
}

// The quantised value SPZ stores for an SH coefficient.
float stored_sh(float v) { return (static_cast<float>(q8(v * 128.0f + 128.0f)) - 128.0f) / 128.0f; }

Status read(const Bytes& b, GaussianScene& s, size_t len = SIZE_MAX) {
  return read_spz(b.data(), std::min(len, b.size()), "test.spz", s);
}

// Checks every decoded field of Gaussian i against its RUB source.
void check_gaussian(const GaussianScene& s, size_t i, const RubGaussian& g, float pos_tol, float rot_tol) {
  CAPTURE(i);
  float p[3];
  expected_rdf_position(g, p);
  for (int c = 0; c < 3; ++c) CHECK(std::fabs(s.positions[3 * i + c] - p[c]) <= pos_tol);
  for (int c = 0; c < 3; ++c) CHECK(std::fabs(s.log_scales[3 * i + c] - g.log_scale[c]) <= kLogScaleTol);
  CHECK(std::fabs(sigmoid(s.opacity_logits[i]) - sigmoid(g.opacity_logit)) <= kAlphaTol);
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t c = 0; c < 3; ++c) CHECK(std::fabs(s.sh[i * k * 3 + c] - g.dc[c]) <= kColorTol);
  float q[4];
  expected_rdf_quat_wxyz(g, q);
  const float* r = &s.rotations[4 * i];
  const float dot = q[0] * r[0] + q[1] * r[1] + q[2] * r[2] + q[3] * r[3];
  const float sign = dot < 0 ? -1.0f : 1.0f;  // q and -q are the same rotation
  for (int c = 0; c < 4; ++c) CHECK(std::fabs(r[c] - sign * q[c]) <= rot_tol);
}

// SH: the decoded RDF coefficients must give, along every direction d, the colour
// the stored RUB coefficients give along F d (checks the sign table by physics).
void check_sh_physics(const GaussianScene& s, size_t i, const RubGaussian& g) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  const float dirs[4][3] = {{0.267f, 0.535f, 0.802f}, {-0.6f, 0.0f, 0.8f}, {0.48f, -0.6f, -0.64f}, {0.0f, -1.0f, 0.0f}};
  for (const auto& d : dirs) {
    const float f[3] = {d[0], -d[1], -d[2]};
    for (size_t c = 0; c < 3; ++c) {
      float rdf = 0, rub = 0;
      for (size_t j = 1; j < k; ++j) {
        rdf += s.sh[(i * k + j) * 3 + c] * sh_basis(static_cast<int>(j), d);
        rub += stored_sh(g.sh[(j - 1) * 3 + c]) * sh_basis(static_cast<int>(j), f);
      }
      CHECK(rdf == doctest::Approx(rub).epsilon(1e-5));
    }
  }
}

void check_sh_values(const GaussianScene& s, size_t i, const RubGaussian& g, const std::vector<float>& signs) {
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  REQUIRE(signs.size() == k - 1);
  for (size_t j = 1; j < k; ++j)
    for (size_t c = 0; c < 3; ++c) {
      CAPTURE(j);
      CHECK(std::fabs(s.sh[(i * k + j) * 3 + c] - signs[j - 1] * g.sh[(j - 1) * 3 + c]) <= kShTol);
    }
}

bool mentions(const Status& st, const std::string& text) { return st.message().find(text) != std::string::npos; }

}  // namespace

TEST_CASE("spz: v2 gzip file decodes 24-bit positions and 3-byte rotations into RDF") {
  const auto gs = test_gaussians(1);
  SpzParams p;
  p.version = 2;
  p.sh_degree = 1;
  GaussianScene s;
  const Status st = read(legacy_file(gs, p), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(s.check_consistent().empty());
  REQUIRE(s.size() == gs.size());
  CHECK(s.sh_degree == 1);
  CHECK(s.source_axes == AxisConvention::rub);
  CHECK(s.axes == AxisConvention::rdf);
  // Exact fixed-point values: 1.5 * 4096 etc. are integers, so no rounding at all.
  CHECK(s.positions[0] == 1.5f);
  CHECK(s.positions[1] == 2.25f);
  CHECK(s.positions[2] == -0.125f);
  for (size_t i = 0; i < gs.size(); ++i) {
    check_gaussian(s, i, gs[i], kPosTol12, kRot8Tol);
    check_sh_values(s, i, gs[i], {-1, -1, 1});  // degree 1 (y, z, x): - - +
    check_sh_physics(s, i, gs[i]);
  }
}

TEST_CASE("spz: v1 gzip file decodes float16 positions") {
  auto gs = test_gaussians(0);
  gs[1].pos[0] = 0.125f, gs[1].pos[1] = 1.5f, gs[1].pos[2] = -2.25f;
  gs[2].pos[0] = -2.25f, gs[2].pos[1] = 0.0f, gs[2].pos[2] = 1.5f;
  SpzParams p;
  p.version = 1;
  GaussianScene s;
  const Status st = read(legacy_file(gs, p), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  for (size_t i = 0; i < gs.size(); ++i) check_gaussian(s, i, gs[i], 0.0f, kRot8Tol);
}

TEST_CASE("spz: v3 gzip file decodes smallest-three rotations and degree-3 SH signs") {
  auto gs = test_gaussians(3);
  // One quaternion per possible largest component, negative ones included.
  const float quats[4][4] = {{0.9f, 0.1f, -0.3f, 0.2f}, {0.1f, -0.95f, 0.2f, 0.05f}, {-0.2f, 0.3f, -0.8f, 0.4f},
                             {0.3f, -0.4f, 0.1f, -0.85f}};
  gs.push_back(gs[0]);
  for (size_t i = 0; i < 4; ++i) std::copy(quats[i], quats[i] + 4, gs[i].quat_xyzw);
  SpzParams p;
  p.version = 3;
  p.sh_degree = 3;
  GaussianScene s;
  const Status st = read(legacy_file(gs, p), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(s.size() == 4);
  CHECK(s.sh_degree == 3);
  const std::vector<float> signs = {-1, -1, 1, -1, 1, 1, -1, 1, -1, 1, -1, -1, 1, -1, 1};
  for (size_t i = 0; i < gs.size(); ++i) {
    check_gaussian(s, i, gs[i], kPosTol12, kRot10Tol);
    check_sh_values(s, i, gs[i], signs);
    check_sh_physics(s, i, gs[i]);
  }
}

TEST_CASE("spz: decoded rotations rotate like the RUB originals seen through the axis flip") {
  const auto gs = test_gaussians(0);
  SpzParams p;
  GaussianScene s;
  REQUIRE(read(legacy_file(gs, p), s).ok());
  const float v[3] = {0.3f, -1.2f, 0.7f};
  for (size_t i = 0; i < gs.size(); ++i) {
    float q_rub[4], n[4];
    normalize4(gs[i].quat_xyzw, n);
    q_rub[0] = n[3], q_rub[1] = n[0], q_rub[2] = n[1], q_rub[3] = n[2];
    float rub[3], rdf[3];
    rotate(q_rub, v, rub);
    const float fv[3] = {v[0], -v[1], -v[2]};
    rotate(&s.rotations[4 * i], fv, rdf);
    CHECK(std::fabs(rdf[0] - rub[0]) < 0.01f);
    CHECK(std::fabs(rdf[1] + rub[1]) < 0.01f);
    CHECK(std::fabs(rdf[2] + rub[2]) < 0.01f);
  }
}

TEST_CASE("spz: v4 zstd streams with SH degree 2 decode into RDF") {
  const auto gs = test_gaussians(2);
  SpzParams p;
  p.sh_degree = 2;
  p.fractional_bits = 10;
  GaussianScene s;
  const Bytes file = v4_file(gs, p);
  CHECK(file[15] == 6);  // six non-empty streams
  const Status st = read(file, s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(s.check_consistent().empty());
  REQUIRE(s.size() == gs.size());
  CHECK(s.sh_degree == 2);
  CHECK(s.source_axes == AxisConvention::rub);
  const float pos_tol10 = 0.5f / 1024.0f + 1e-6f;
  for (size_t i = 0; i < gs.size(); ++i) {
    check_gaussian(s, i, gs[i], pos_tol10, kRot10Tol);
    check_sh_values(s, i, gs[i], {-1, -1, 1, -1, 1, 1, -1, 1});  // degree 2: - + + - +
    check_sh_physics(s, i, gs[i]);
  }
}

TEST_CASE("spz: v4 with SH degree 0 has five streams; a full table of six is accepted too") {
  const auto gs = test_gaussians(0);
  SpzParams p;
  GaussianScene s;
  Bytes file = v4_file(gs, p);
  CHECK(file[15] == 5);
  REQUIRE(read(file, s).ok());
  for (size_t i = 0; i < gs.size(); ++i) check_gaussian(s, i, gs[i], kPosTol12, kRot10Tol);

  // Same data with an explicit empty SH stream (an empty zstd frame).
  const Bytes empty = zstd({});
  Bytes six = v4_header(3, 0, 12, 0, 6, 32);
  Bytes toc(file.begin() + 32, file.begin() + 32 + 5 * 16);
  put_u64(toc, empty.size());
  put_u64(toc, 0);
  six.insert(six.end(), toc.begin(), toc.end());
  six.insert(six.end(), file.begin() + 32 + 5 * 16, file.end());
  six.insert(six.end(), empty.begin(), empty.end());
  GaussianScene s6;
  const Status st = read(six, s6);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(s6.positions == s.positions);
  CHECK(s6.rotations == s.rotations);
}

TEST_CASE("spz: v4 skips unknown extension records and honours the coordinate-system record") {
  const auto gs = test_gaussians(1);
  SpzParams p;
  p.sh_degree = 1;
  Bytes records = extension_record(0x12340001u, {1, 2, 3, 4, 5});
  const Bytes orbit = extension_record(0xADBE0002u, Bytes(12, 0));  // safe orbit camera
  records.insert(records.end(), orbit.begin(), orbit.end());
  GaussianScene s;
  Status st = read(v4_file(gs, p, records), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(s.source_axes == AxisConvention::rub);
  for (size_t i = 0; i < gs.size(); ++i) check_gaussian(s, i, gs[i], kPosTol12, kRot10Tol);

  // Stored as RDF (spz CoordinateSystem 6): nothing is flipped.
  GaussianScene r;
  st = read(v4_file(gs, p, extension_record(0xADBE0003u, {6, 0, 0, 0})), r);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(r.source_axes == AxisConvention::rdf);
  CHECK(r.positions[1] == doctest::Approx(gs[0].pos[1]));
  CHECK(r.positions[2] == doctest::Approx(gs[0].pos[2]));
  CHECK(r.sh[3] == doctest::Approx(stored_sh(gs[0].sh[0])));

  // Other storage axes are refused rather than misread.
  st = read(v4_file(gs, p, extension_record(0xADBE0003u, {7, 0, 0, 0})), r);
  CHECK(st.code() == StatusCode::unsupported);
  CHECK(r.size() == 0);
  // A record that runs past the TOC offset is malformed.
  Bytes bad = extension_record(0x12340001u, {1, 2});
  bad[4] = 50;
  st = read(v4_file(gs, p, bad), r);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "extension"));
}

TEST_CASE("spz: gzip file with extension records after the arrays") {
  const auto gs = test_gaussians(0);
  SpzParams p;
  p.flags = 0x2;
  Bytes raw = legacy_raw(gs, p, 3);
  const Bytes rec = extension_record(0xADBE0002u, Bytes(12, 7));
  raw.insert(raw.end(), rec.begin(), rec.end());
  GaussianScene s;
  const Status st = read(gzip(raw), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(s.size() == 3);
  // Without the flag the same extra bytes are an inconsistent size.
  raw[14] = 0;
  CHECK(read(gzip(raw), s).code() == StatusCode::malformed);
}

TEST_CASE("spz: zero Gaussians give an empty scene") {
  SpzParams p;
  GaussianScene s;
  Status st = read(legacy_file({}, p), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(s.size() == 0);
  st = read(v4_file({}, p), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(s.size() == 0);
}

TEST_CASE("spz: every truncation of a valid file is an error") {
  const auto gs = test_gaussians(1);
  SpzParams p;
  p.sh_degree = 1;
  for (uint32_t version : {2u, 3u, 4u}) {
    p.version = version;
    const Bytes file = version == 4 ? v4_file(gs, p) : legacy_file(gs, p);
    for (size_t len = 0; len < file.size(); ++len) {
      CAPTURE(version);
      CAPTURE(len);
      GaussianScene s;
      s.resize(2);  // must come back empty
      const Status st = read(file, s, len);
      CHECK(!st.ok());
      CHECK(s.size() == 0);
      CHECK(mentions(st, "test.spz"));
    }
  }
}

TEST_CASE("spz: unknown versions are unsupported and named") {
  SpzParams p;
  GaussianScene s;
  for (uint32_t v : {0u, 4u, 7u}) {
    p.version = v;
    Bytes raw = legacy_raw({}, p, 0);
    const Status st = read(gzip(raw), s);
    CAPTURE(st.message());
    CHECK(st.code() == StatusCode::unsupported);
    CHECK(mentions(st, "version " + std::to_string(v)));
  }
  Bytes v4 = v4_header(0, 0, 12, 0, 0, 32);
  v4[4] = 5;
  const Status st = read(v4, s);
  CHECK(st.code() == StatusCode::unsupported);
  CHECK(mentions(st, "version 5"));
}

TEST_CASE("spz: absurd point counts in tiny files fail fast") {
  const auto start = std::chrono::steady_clock::now();
  GaussianScene s;
  // Over the 50M cap.
  SpzParams p;
  CHECK(read(gzip(legacy_raw({}, p, 4000000000u)), s).code() == StatusCode::malformed);
  CHECK(read(v4_header(4000000000u, 0, 12, 0, 5, 32), s).code() == StatusCode::malformed);
  // Under the cap but far more than the bytes can hold.
  CHECK(read(gzip(legacy_raw({}, p, 40000000u)), s).code() == StatusCode::malformed);
  // v4 whose TOC agrees with the header yet whose streams are tiny.
  Bytes v4 = v4_header(40000000u, 0, 12, 0, 5, 32);
  const uint64_t sizes[5] = {360000000u, 40000000u, 120000000u, 120000000u, 160000000u};
  const Bytes junk = zstd(Bytes(64, 0));
  for (uint64_t u : sizes) {
    put_u64(v4, junk.size());
    put_u64(v4, u);
  }
  for (int i = 0; i < 5; ++i) v4.insert(v4.end(), junk.begin(), junk.end());
  const Status st = read(v4, s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "positions"));
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CHECK(seconds < 2.0);
}

TEST_CASE("spz: corrupted compressed streams are errors") {
  const auto gs = test_gaussians(1);
  SpzParams p;
  p.sh_degree = 1;
  GaussianScene s;
  Bytes gz = legacy_file(gs, p);
  gz[gz.size() / 2] ^= 0x5a;  // deflate data or its CRC no longer match
  Status st = read(gz, s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(s.size() == 0);

  Bytes v4 = v4_file(gs, p);
  const size_t first_stream = 32 + 6 * 16;
  v4[first_stream] ^= 0xff;  // the zstd frame magic
  st = read(v4, s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "stream 'positions'"));
}

TEST_CASE("spz: malformed headers and tables are rejected") {
  const auto gs = test_gaussians(1);
  SpzParams p;
  p.sh_degree = 1;
  GaussianScene s;
  CHECK(read(Bytes{}, s).code() == StatusCode::malformed);
  CHECK(read(Bytes{'h', 'e', 'l', 'l', 'o'}, s).code() == StatusCode::malformed);
  CHECK(read(gzip(Bytes(40, 'x')), s).code() == StatusCode::malformed);  // gzip, not SPZ

  p.sh_degree = 4;
  CHECK(read(gzip(legacy_raw({}, p, 0)), s).code() == StatusCode::unsupported);
  p.sh_degree = 5;
  const Status deg = read(gzip(legacy_raw({}, p, 0)), s);
  CHECK(deg.code() == StatusCode::malformed);
  CHECK(mentions(deg, "shDegree"));
  p.sh_degree = 1;

  // TOC entry with the wrong uncompressed size.
  Bytes v4 = v4_file(gs, p);
  Bytes bad = v4;
  bad[32 + 8] ^= 1;
  Status st = read(bad, s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "TOC entry 0"));
  // Bytes after the last stream.
  bad = v4;
  bad.push_back(0);
  CHECK(read(bad, s).code() == StatusCode::malformed);
  // TOC offset inside the header, or a stream count that fits no layout.
  bad = v4;
  bad[16] = 8;
  CHECK(mentions(read(bad, s), "tocByteOffset"));
  bad = v4;
  bad[15] = 4;
  CHECK(mentions(read(bad, s), "numStreams"));
  // Fractional bits a 24-bit value cannot carry.
  bad = v4;
  bad[13] = 30;
  CHECK(mentions(read(bad, s), "fractionalBits"));
  // Bytes after the gzip member.
  Bytes gz = legacy_file(gs, p);
  gz.push_back(0);
  CHECK(read(gz, s).code() == StatusCode::malformed);
  CHECK(s.size() == 0);
}
