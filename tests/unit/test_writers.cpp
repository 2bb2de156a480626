// SPZ and PlayCanvas compressed PLY writers: encode -> decode round trips through
// the library readers, with every attribute within its quantisation step, the RUB
// conversion checked exactly and on the raw bytes, range and error handling, the
// shared plant's render after an SPZ round trip, and `excellgen convert`.
#include <doctest/doctest.h>

#include "support/run_cli.h"
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "io/scene_io.h"
#include "support/render_compare.h"
#include "util/file.h"
#include "util/thread_pool.h"

using exg::AxisConvention;
using exg::GaussianScene;
using exg::Status;
using exg::StatusCode;
namespace io = exg::io;

namespace {

using Bytes = std::vector<uint8_t>;
constexpr float kC0 = 0.28209479177387814f;

// SPZ tolerances: half a step of each byte / fixed-point code, plus float slack.
constexpr float kSpzPosTol = 0.5f / 4096.0f + 1e-6f;          // 12 fractional bits
constexpr float kSpzLogScaleTol = 0.5f / 16.0f + 1e-5f;       // u8 (log s + 10) * 16
constexpr float kSpzColorTol = 0.5f / (0.15f * 255.0f) + 1e-5f;  // u8 f_dc * 0.15 * 255 + 127.5
constexpr float kSpzShTol = 0.5f / 128.0f + 1e-6f;            // u8 v * 128 + 128
// Smallest three: the stored components are within half a 9-bit step (sqrt(1/2) / 511 / 2
// = 0.00069); the recovered largest one (>= 1/2) can be off by up to 3x that.
constexpr float kSpzRotTol = 0.0025f;
constexpr float kAlphaTol = 0.5f / 255.0f + 1e-6f;  // u8 sigmoid(opacity) in both formats, compared as sigmoid
// Compressed PLY: 10-bit unorm components (half step sqrt 2 / 1023 / 2 = 0.00069), same 3x.
constexpr float kCplyRotTol = 0.0025f;
constexpr float kCplyShTol = 0.5f * 8.0f / 256.0f + 1e-6f;       // inside (-3.95, 3.95)
constexpr float kCplyShEdgeTol = 0.75f * 8.0f / 256.0f + 1e-6f;  // next to the codes 0 and 255

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// Deterministic values in [lo, hi).
struct Lcg {
  uint32_t state;
  float next(float lo, float hi) {
    state = state * 1664525u + 1013904223u;
    return lo + (hi - lo) * static_cast<float>(state >> 8) / 16777216.0f;
  }
};

struct Ranges {
  float pos = 50.0f;      // |position| below
  float dc = 3.0f;        // |f_dc| below
  float sh_rest = 0.95f;  // |f_rest| below
};

// n Gaussians in RDF, every value inside what both formats can represent.
GaussianScene make_scene(size_t n, int degree, uint32_t seed, const Ranges& r = {}) {
  GaussianScene s;
  s.sh_degree = degree;
  s.axes = s.source_axes = AxisConvention::rdf;
  s.resize(n);
  Lcg g{seed};
  for (float& v : s.positions) v = g.next(-r.pos, r.pos);
  for (float& v : s.log_scales) v = g.next(-9.0f, 3.0f);
  for (float& v : s.rotations) v = g.next(-1.0f, 1.0f);
  for (float& v : s.opacity_logits) v = g.next(-5.0f, 5.0f);
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < s.sh.size(); ++i)
    s.sh[i] = (i / 3) % k == 0 ? g.next(-r.dc, r.dc) : g.next(-r.sh_rest, r.sh_rest);
  return s;
}

// Unit quaternion of Gaussian i, sign-aligned with `ref` (q and -q are one rotation).
void unit_quat(const GaussianScene& s, size_t i, const float* ref, float out[4]) {
  const float* q = &s.rotations[4 * i];
  const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  float dot = 0;
  for (int c = 0; c < 4; ++c) dot += q[c] * ref[c];
  for (int c = 0; c < 4; ++c) out[c] = (dot < 0 ? -q[c] : q[c]) / n;
}

void check_rotation(const GaussianScene& in, const GaussianScene& out, size_t i, float tol) {
  float a[4], b[4];
  unit_quat(out, i, &in.rotations[4 * i], b);
  unit_quat(in, i, b, a);
  for (int c = 0; c < 4; ++c) CHECK(std::fabs(a[c] - b[c]) <= tol);
}

void check_spz_gaussian(const GaussianScene& in, const GaussianScene& out, size_t i) {
  CAPTURE(i);
  const size_t k = static_cast<size_t>(in.sh_coeffs());
  for (size_t c = 0; c < 3; ++c) {
    CHECK(std::fabs(out.positions[3 * i + c] - in.positions[3 * i + c]) <= kSpzPosTol);
    CHECK(std::fabs(out.log_scales[3 * i + c] - in.log_scales[3 * i + c]) <= kSpzLogScaleTol);
    CHECK(std::fabs(out.sh[i * k * 3 + c] - in.sh[i * k * 3 + c]) <= kSpzColorTol);
  }
  for (size_t j = 3; j < 3 * k; ++j) CHECK(std::fabs(out.sh[i * k * 3 + j] - in.sh[i * k * 3 + j]) <= kSpzShTol);
  CHECK(std::fabs(sigmoid(out.opacity_logits[i]) - sigmoid(in.opacity_logits[i])) <= kAlphaTol);
  check_rotation(in, out, i, kSpzRotTol);
}

GaussianScene decode_spz(const Bytes& b) {
  GaussianScene s;
  const Status st = io::read_spz(b.data(), b.size(), "test.spz", s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return s;
}

Bytes encode_spz_ok(const GaussianScene& s, int version, int fractional_bits = 12) {
  Bytes b;
  const Status st = io::encode_spz(s, io::SpzWriteOptions{version, fractional_bits}, b);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(!b.empty());
  return b;
}

uint32_t get_u32(const Bytes& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

uint64_t get_u64(const Bytes& b, size_t at) {
  uint64_t v;
  std::memcpy(&v, b.data() + at, 8);
  return v;
}

int32_t fixed24(const uint8_t* p) {
  const uint32_t u = p[0] | (static_cast<uint32_t>(p[1]) << 8) | (static_cast<uint32_t>(p[2]) << 16);
  return static_cast<int32_t>(u ^ 0x800000u) - 0x800000;
}

// The v4 file's first `count` streams decompressed (TOC at 32, streams after it).
std::vector<Bytes> v4_streams(const Bytes& file) {
  const size_t count = file[15];
  std::vector<Bytes> out;
  size_t offset = 32 + 16 * count;
  for (size_t e = 0; e < count; ++e) {
    const uint64_t comp = get_u64(file, 32 + 16 * e), raw = get_u64(file, 32 + 16 * e + 8);
    Bytes b(static_cast<size_t>(raw));
    const size_t n = ZSTD_decompress(b.data(), b.size(), file.data() + offset, static_cast<size_t>(comp));
    REQUIRE(!ZSTD_isError(n));
    REQUIRE(n == raw);
    out.push_back(b);
    offset += static_cast<size_t>(comp);
  }
  CHECK(offset == file.size());
  return out;
}

// --- compressed PLY helpers ----------------------------------------------------

GaussianScene decode_cply(const Bytes& b) {
  GaussianScene s;
  const Status st = io::read_ply(b.data(), b.size(), "test.compressed.ply", s);  // dispatches on 'element chunk'
  REQUIRE_MESSAGE(st.ok(), st.message());
  return s;
}

// Half a step of a `bits` unorm over [lo, hi], plus float slack of the lerp.
float unorm_tol(float lo, float hi, int bits) {
  const float mag = std::max(1.0f, std::max(std::fabs(lo), std::fabs(hi)));
  return 0.5f * (hi - lo) / static_cast<float>((1 << bits) - 1) + 4e-7f * mag;
}

// min/max over Gaussians [first, first + count) of values v(i, c).
template <class F>
void chunk_range(size_t first, size_t count, int c, F v, float& lo, float& hi) {
  lo = INFINITY;
  hi = -INFINITY;
  for (size_t i = first; i < first + count; ++i) {
    lo = std::min(lo, v(i, c));
    hi = std::max(hi, v(i, c));
  }
}

void check_cply_chunk(const GaussianScene& in, const GaussianScene& out, size_t first, size_t count) {
  const size_t k = static_cast<size_t>(in.sh_coeffs());
  const int bits[3] = {11, 10, 11};
  auto pos = [&](size_t i, int c) { return in.positions[3 * i + c]; };
  auto scale = [&](size_t i, int c) { return in.log_scales[3 * i + c]; };
  auto shown = [&](size_t i, int c) { return 0.5f + kC0 * in.sh[i * k * 3 + c]; };
  for (int c = 0; c < 3; ++c) {
    float plo, phi, slo, shi, clo, chi;
    chunk_range(first, count, c, pos, plo, phi);
    chunk_range(first, count, c, scale, slo, shi);
    chunk_range(first, count, c, shown, clo, chi);
    for (size_t i = first; i < first + count; ++i) {
      CAPTURE(i);
      CAPTURE(c);
      CHECK(std::fabs(out.positions[3 * i + c] - pos(i, c)) <= unorm_tol(plo, phi, bits[c]));
      CHECK(std::fabs(out.log_scales[3 * i + c] - scale(i, c)) <= unorm_tol(slo, shi, bits[c]));
      CHECK(std::fabs(out.sh[i * k * 3 + c] - in.sh[i * k * 3 + c]) <= unorm_tol(clo, chi, 8) / kC0);
    }
  }
  for (size_t i = first; i < first + count; ++i) {
    CAPTURE(i);
    CHECK(std::fabs(sigmoid(out.opacity_logits[i]) - sigmoid(in.opacity_logits[i])) <= kAlphaTol);
    check_rotation(in, out, i, kCplyRotTol);
    for (size_t j = 3; j < 3 * k; ++j) {
      const float v = in.sh[i * k * 3 + j];
      const float tol = std::fabs(v) < 3.95f ? kCplyShTol : kCplyShEdgeTol;
      CHECK(std::fabs(out.sh[i * k * 3 + j] - std::min(4.0f, std::max(-4.0f, v))) <= tol);
    }
  }
}

// --- plant rendering -------------------------------------------------------------

const std::string kPlant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";

using exg::test::psnr;
using exg::test::render_view0;

// --- CLI -------------------------------------------------------------------------

using exg::test::run_cli;
using exg::test::RunResult;

std::string tmp_path(const std::string& suffix) {
  return "/tmp/exg_writers_" + std::to_string(static_cast<long>(getpid())) + suffix;
}

}  // namespace

// --- SPZ ---------------------------------------------------------------------------

TEST_CASE("writers: SPZ v3 and v4 round trip at SH degrees 0-3 within each quantisation step") {
  for (int version : {3, 4})
    for (int degree = 0; degree <= 3; ++degree) {
      CAPTURE(version);
      CAPTURE(degree);
      const GaussianScene in = make_scene(300, degree, 17u + static_cast<uint32_t>(degree));
      const Bytes file = encode_spz_ok(in, version);
      if (version == 3) CHECK((file[0] == 0x1f && file[1] == 0x8b));
      else CHECK(get_u32(file, 0) == 0x5053474eu);
      CHECK(io::encode_spz(in, io::SpzWriteOptions{version, 12}) == file);
      const GaussianScene out = decode_spz(file);
      REQUIRE(out.size() == in.size());
      CHECK(out.sh_degree == degree);
      CHECK(out.axes == AxisConvention::rdf);
      CHECK(out.source_axes == AxisConvention::rub);
      for (size_t i = 0; i < in.size(); ++i) check_spz_gaussian(in, out, i);
    }
}

TEST_CASE("writers: SPZ v4 container is 5 or 6 zstd streams after a TOC at byte 32") {
  for (int degree : {0, 2}) {
    CAPTURE(degree);
    const GaussianScene in = make_scene(40, degree, 5);
    const Bytes file = encode_spz_ok(in, 4);
    CHECK(get_u32(file, 4) == 4);
    CHECK(get_u32(file, 8) == 40);
    CHECK(file[12] == degree);
    CHECK(file[13] == 12);
    CHECK(file[14] == 0);
    CHECK(file[15] == (degree == 0 ? 5 : 6));
    CHECK(get_u32(file, 16) == 32);
    const std::vector<Bytes> streams = v4_streams(file);
    const size_t sizes[6] = {9 * 40, 40, 3 * 40, 3 * 40, 4 * 40, 40 * 3 * 8};
    for (size_t e = 0; e < streams.size(); ++e) CHECK(streams[e].size() == sizes[e]);
  }
}

TEST_CASE("writers: SPZ stores RUB in the file and converts back to the input axes exactly") {
  // Values on each code's grid come back bit-exact; a wrong sign would be off by 2|v|.
  GaussianScene in;
  in.sh_degree = 3;
  in.axes = AxisConvention::rdf;
  in.resize(2);
  const float pos[6] = {1.5f, -2.25f, 0.125f, -100.0f + 1.0f / 4096.0f, 7.0f, -3.0f / 4096.0f};
  std::copy(pos, pos + 6, in.positions.begin());
  for (size_t i = 0; i < in.log_scales.size(); ++i) in.log_scales[i] = -4.0f + static_cast<float>(i) / 16.0f;
  for (size_t i = 0; i < in.sh.size(); ++i)
    in.sh[i] = (i / 3) % 16 == 0 ? 0.0f : static_cast<float>(static_cast<int>(i % 200) - 100) / 128.0f;
  const float rot[8] = {0.9f, 0.1f, 0.3f, -0.2f, 0.1f, -0.2f, 0.6f, 0.7f};
  std::copy(rot, rot + 8, in.rotations.begin());

  for (AxisConvention axes : {AxisConvention::rdf, AxisConvention::unknown}) {
    in.axes = axes;
    const Bytes file = encode_spz_ok(in, 4);
    const GaussianScene out = decode_spz(file);
    CHECK(out.axes == AxisConvention::rdf);
    CHECK(out.positions == in.positions);
    CHECK(out.log_scales == in.log_scales);
    for (size_t i = 0; i < 2; ++i)
      for (size_t j = 3; j < 48; ++j) CHECK(out.sh[i * 48 + j] == in.sh[i * 48 + j]);
    for (size_t i = 0; i < 2; ++i) check_rotation(in, out, i, kSpzRotTol);

    // The file itself holds (x, -y, -z), SH coefficient 1 (basis y) negated, coefficient 3 (x) kept.
    const std::vector<Bytes> s = v4_streams(file);
    for (size_t c = 0; c < 3; ++c) {
      const float sign = c == 0 ? 1.0f : -1.0f;
      CHECK(fixed24(&s[0][3 * c]) == static_cast<int32_t>(std::lround(sign * pos[c] * 4096.0f)));
    }
    CHECK(s[5][0] == static_cast<uint8_t>(std::lround(-in.sh[3] * 128.0f + 128.0f)));
    CHECK(s[5][6] == static_cast<uint8_t>(std::lround(in.sh[9] * 128.0f + 128.0f)));
  }

  // A scene already in RUB is stored as is; the reader then hands back RDF.
  GaussianScene rub = in;
  rub.axes = AxisConvention::rub;
  const GaussianScene out = decode_spz(encode_spz_ok(rub, 3));
  for (size_t i = 0; i < 2; ++i) {
    CHECK(out.positions[3 * i] == in.positions[3 * i]);
    CHECK(out.positions[3 * i + 1] == -in.positions[3 * i + 1]);
    CHECK(out.positions[3 * i + 2] == -in.positions[3 * i + 2]);
    CHECK(out.sh[i * 48 + 3] == -in.sh[i * 48 + 3]);  // degree 1, basis y: odd in y
    CHECK(out.sh[i * 48 + 9] == in.sh[i * 48 + 9]);   // degree 1, basis x: even
  }
}

TEST_CASE("writers: SPZ clamps values outside each byte's range") {
  GaussianScene in = make_scene(1, 1, 3);
  in.sh[0] = 10.0f;    // colour code 255: (255 / 255 - 0.5) / 0.15
  in.sh[1] = -10.0f;   // code 0
  in.sh[9] = 5.0f;     // SH coefficient 3 (basis x, not flipped) code 255: 127 / 128
  in.sh[10] = -5.0f;   // code 0: -1
  in.log_scales[0] = 30.0f;   // code 255: 255 / 16 - 10
  in.log_scales[1] = -30.0f;  // code 0: -10
  in.opacity_logits[0] = 40.0f;  // alpha byte 255, which the reader clamps to 254 / 255
  const GaussianScene out = decode_spz(encode_spz_ok(in, 3));
  CHECK(out.sh[0] == doctest::Approx(0.5f / 0.15f).epsilon(1e-5));
  CHECK(out.sh[1] == doctest::Approx(-0.5f / 0.15f).epsilon(1e-5));
  CHECK(out.sh[9] == 127.0f / 128.0f);
  CHECK(out.sh[10] == -1.0f);
  CHECK(out.log_scales[0] == 255.0f / 16.0f - 10.0f);
  CHECK(out.log_scales[1] == -10.0f);
  CHECK(sigmoid(out.opacity_logits[0]) == doctest::Approx(254.0f / 255.0f).epsilon(1e-5));
}

TEST_CASE("writers: SPZ position too large for 24 bits is an error naming the Gaussian") {
  GaussianScene in = make_scene(3, 0, 9);
  in.positions[3 * 2 + 1] = 2048.0f;  // 2048 * 4096 = 2^23 > 2^23 - 1
  Bytes b = {1, 2, 3};
  Status st = io::encode_spz(in, io::SpzWriteOptions{}, b);
  CHECK(st.code() == StatusCode::invalid_argument);
  CHECK(st.message().find("Gaussian 2") != std::string::npos);
  CHECK(st.message().find("24-bit") != std::string::npos);
  CHECK(b.empty());
  CHECK(io::encode_spz(in, io::SpzWriteOptions{4, 12}).empty());
  in.positions[3 * 2 + 1] = std::nanf("");
  CHECK(io::encode_spz(in, io::SpzWriteOptions{}, b).message().find("Gaussian 2") != std::string::npos);

  // Fewer fractional bits make room (2048 * 2^11 < 2^23) at half the precision.
  in.positions[3 * 2 + 1] = 2048.0f;
  const GaussianScene out = decode_spz(encode_spz_ok(in, 3, 11));
  CHECK(out.positions[3 * 2 + 1] == 2048.0f);
  CHECK(std::fabs(out.positions[0] - in.positions[0]) <= 0.5f / 2048.0f + 1e-6f);

  const std::string path = tmp_path("_overflow.spz");
  std::remove(path.c_str());
  st = io::write_spz_file(make_scene(1, 0, 1), path, io::SpzWriteOptions{3, 23});  // |x| < 1 only
  CHECK(!st.ok());
  CHECK(st.message().find(path) == 0);
  CHECK(std::fopen(path.c_str(), "rb") == nullptr);
}

TEST_CASE("writers: SPZ rejects bad options and inconsistent scenes; empty scenes round trip") {
  const GaussianScene s = make_scene(2, 0, 1);
  Bytes b;
  for (const io::SpzWriteOptions& o : {io::SpzWriteOptions{2, 12}, io::SpzWriteOptions{5, 12},
                                       io::SpzWriteOptions{3, 24}, io::SpzWriteOptions{4, -1}}) {
    CAPTURE(o.version);
    CAPTURE(o.fractional_bits);
    CHECK(io::encode_spz(s, o, b).code() == StatusCode::invalid_argument);
  }
  GaussianScene bad = s;
  bad.sh.pop_back();
  CHECK(io::encode_spz(bad, io::SpzWriteOptions{}, b).code() == StatusCode::invalid_argument);
  CHECK(io::encode_compressed_ply(bad).empty());
  CHECK(io::write_compressed_ply_file(bad, tmp_path("_bad.compressed.ply")).code() == StatusCode::invalid_argument);

  GaussianScene empty;
  empty.axes = AxisConvention::rdf;
  for (int version : {3, 4}) CHECK(decode_spz(encode_spz_ok(empty, version)).size() == 0);
  CHECK(decode_cply(io::encode_compressed_ply(empty)).size() == 0);
}

TEST_CASE("writers: SPZ file written atomically reads back through read_scene_file") {
  const GaussianScene in = make_scene(10, 1, 2);
  const std::string path = tmp_path("_file.spz");
  REQUIRE(io::write_spz_file(in, path, io::SpzWriteOptions{4, 12}).ok());
  GaussianScene out;
  io::SceneFormat f = io::SceneFormat::unknown;
  REQUIRE(io::read_scene_file(path, out, &f).ok());
  CHECK(f == io::SceneFormat::spz);
  for (size_t i = 0; i < in.size(); ++i) check_spz_gaussian(in, out, i);
  std::remove(path.c_str());
}

// --- compressed PLY ----------------------------------------------------------------

TEST_CASE("writers: compressed PLY round trips at SH degrees 0-3 within each chunk's quantisation step") {
  for (int degree = 0; degree <= 3; ++degree) {
    CAPTURE(degree);
    Ranges r;
    r.sh_rest = 4.5f;  // beyond [-4, 4]: clamped
    GaussianScene in = make_scene(600, degree, 31u + static_cast<uint32_t>(degree), r);  // chunks of 256, 256, 88
    in.positions[3 * 300] = 1e4f;  // one wide chunk next to tight ones
    const Bytes file = io::encode_compressed_ply(in);
    const size_t rest = 3 * static_cast<size_t>(in.sh_coeffs() - 1);
    const std::string text(file.begin(), file.end());
    const size_t header = text.find("end_header\n") + 11;
    CHECK(file.size() == header + 3 * 18 * 4 + 600 * 16 + 600 * rest);
    CHECK(text.find("element chunk 3\n") != std::string::npos);
    CHECK((text.find("element sh 600\n") != std::string::npos) == (degree > 0));
    const GaussianScene out = decode_cply(file);
    REQUIRE(out.size() == in.size());
    CHECK(out.sh_degree == degree);
    CHECK(out.axes == AxisConvention::rdf);
    for (size_t first = 0; first < 600; first += 256)
      check_cply_chunk(in, out, first, std::min<size_t>(256, 600 - first));
  }
}

TEST_CASE("writers: compressed PLY SH bytes decode to the nearest representable value") {
  GaussianScene in = make_scene(1, 1, 4);
  const float v[9] = {0.0f, 3.99f, -3.99f, 3.975f, -3.975f, 0.01f, -0.02f, 4.0f, -100.0f};
  for (size_t j = 0; j < 9; ++j) in.sh[3 + j] = v[j];
  const GaussianScene out = decode_cply(io::encode_compressed_ply(in));
  for (size_t j = 0; j < 9; ++j) {
    CAPTURE(j);
    // Candidates: -4, 4 and (u + 0.5) / 256 * 8 - 4 for u = 1..254.
    float best = INFINITY;
    const float t = std::min(4.0f, std::max(-4.0f, v[j]));
    for (int u = 0; u <= 255; ++u) {
      const float d = u == 0 ? -4.0f : u == 255 ? 4.0f : (static_cast<float>(u) + 0.5f) / 32.0f - 4.0f;
      best = std::min(best, std::fabs(d - t));
    }
    CHECK(std::fabs(out.sh[3 + j] - t) <= best + 1e-6f);
  }
}

TEST_CASE("writers: compressed PLY converts a RUB scene to the PLY's RDF axes") {
  GaussianScene in = make_scene(20, 1, 8);
  in.axes = AxisConvention::rub;
  const GaussianScene out = decode_cply(io::encode_compressed_ply(in));
  GaussianScene expected = in;  // F = diag(1,-1,-1) applied by hand
  for (size_t i = 0; i < in.size(); ++i) {
    for (size_t c = 1; c < 3; ++c) {
      expected.positions[3 * i + c] = -in.positions[3 * i + c];
      expected.rotations[4 * i + 1 + c] = -in.rotations[4 * i + 1 + c];
    }
    for (size_t c = 0; c < 3; ++c) expected.sh[(i * 4 + 1) * 3 + c] = -in.sh[(i * 4 + 1) * 3 + c];  // basis y
    for (size_t c = 0; c < 3; ++c) expected.sh[(i * 4 + 2) * 3 + c] = -in.sh[(i * 4 + 2) * 3 + c];  // basis z
  }
  check_cply_chunk(expected, out, 0, 20);
}

// --- the shared plant ----------------------------------------------------------------

TEST_CASE("writers: the plant survives SPZ and compressed PLY with a high render PSNR") {
  GaussianScene plant;
  const Status st = io::read_scene_file(kPlant, plant);
  REQUIRE_MESSAGE(st.ok(), st.message());
  const exg::Image ref = render_view0(plant, plant);
  // Framed by the original's bounds so both renders use one camera. Measured here:
  // SPZ v3/v4 63.8 dB (foreground 55.1), compressed PLY 70.4 dB (61.7); the bounds
  // below leave ~5 dB for renderer changes. SPZ loses more: log scales in 1/16 steps.
  for (int version : {3, 4}) {
    CAPTURE(version);
    const GaussianScene spz = decode_spz(encode_spz_ok(plant, version));
    REQUIRE(spz.size() == plant.size());
    const exg::Image img = render_view0(spz, plant);
    const double db = psnr(ref, img, false), fg = psnr(ref, img, true);
    MESSAGE("plant SPZ v" << version << " PSNR " << db << " dB (foreground " << fg << " dB)");
    CHECK(db > 58.0);
    CHECK(fg > 50.0);
  }
  const GaussianScene cply = decode_cply(io::encode_compressed_ply(plant));
  const exg::Image img = render_view0(cply, plant);
  const double db = psnr(ref, img, false), fg = psnr(ref, img, true);
  MESSAGE("plant compressed PLY PSNR " << db << " dB (foreground " << fg << " dB)");
  CHECK(db > 64.0);
  CHECK(fg > 56.0);
}

TEST_CASE("writers: excellgen convert writes SPZ, compressed PLY and PLY by extension") {
  const std::string spz = tmp_path("_cli.spz"), cply = tmp_path("_cli.compressed.ply"), ply = tmp_path("_cli.ply");
  RunResult r = run_cli("convert " + kPlant + " --out " + spz);
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("wrote: " + spz) != std::string::npos);
  r = run_cli("info " + spz);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("format: spz") != std::string::npos);

  r = run_cli("convert " + spz + " --out " + ply);  // and back
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  r = run_cli("info " + ply);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("format: ply\n") != std::string::npos);

  r = run_cli("convert " + ply + " --out " + spz + " --spz-version 4");
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  Bytes head;
  REQUIRE(exg::read_file_bytes(spz, head).ok());
  CHECK(std::memcmp(head.data(), "NGSP", 4) == 0);

  r = run_cli("convert " + kPlant + " --out " + cply);
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  r = run_cli("info " + cply);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("format: compressed-ply") != std::string::npos);

  const std::string bad_runs[] = {"convert " + kPlant + " --out " + tmp_path(".xyz"),
                                  "convert " + kPlant + " --out " + spz + " --spz-version 5",
                                  "convert " + kPlant + " --out " + ply + " --spz-version 4",
                                  "convert " + kPlant,
                                  "convert --out " + spz,
                                  "convert /nonexistent.splat --out " + spz};
  for (const std::string& bad : bad_runs) {
    CAPTURE(bad);
    r = run_cli(bad);
    CHECK(r.exit_code == 1);
    CHECK(r.out.find("excellgen convert: error:") != std::string::npos);
  }
  for (const std::string& p : {spz, cply, ply}) std::remove(p.c_str());
}
