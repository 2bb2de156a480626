// PlayCanvas compressed PLY reader tests. Files are packed here from chosen
// Gaussians and chunk ranges with a small encoder that follows the layout in
// offline/io/compressed_ply_reader.cpp, then decoded and compared within half a
// quantisation step of each field.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "io/scene_io.h"

using exg::AxisConvention;
using exg::GaussianScene;
using exg::Status;
using exg::StatusCode;
using exg::io::read_compressed_ply;

namespace {

using Bytes = std::vector<uint8_t>;
constexpr float kC0 = 0.28209479177387814f;

// Tolerances: half a step of each encoding (plus float slack).
constexpr float kAlphaTol = 0.5f / 255.0f + 1e-6f;          // 8-bit sigmoid(opacity), compared as sigmoid
constexpr float kRotTol = 0.002f;                           // 10-bit smallest three, step sqrt2 / 1023
constexpr float kShTol = 0.5f * 8.0f / 256.0f + 1e-6f;      // uchar (v / 8 + 0.5) * 256
float unorm_tol(float lo, float hi, int bits) { return 0.5f * (hi - lo) / static_cast<float>((1 << bits) - 1) + 1e-5f; }

struct Gaussian {
  float pos[3];
  float log_scale[3];
  float quat_wxyz[4];  // rot_0..rot_3
  float dc[3];
  float opacity_logit;
  std::vector<float> rest;  // channel-major f_rest, as a PLY stores it
};

struct Range {
  float pmin[3], pmax[3], smin[3], smax[3], cmin[3], cmax[3];
};

struct Options {
  bool color_range = false;
  int sh_degree = 0;
};

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

uint32_t pack_unorm(float t, int bits) {
  const float max = static_cast<float>((1 << bits) - 1);
  return static_cast<uint32_t>(std::max(0.0f, std::min(max, std::floor(t * max + 0.5f))));
}

float normalize(float v, float lo, float hi) { return hi - lo < 1e-5f ? 0.0f : std::min(1.0f, std::max(0.0f, (v - lo) / (hi - lo))); }

uint32_t pack_111011(const float v[3], const float lo[3], const float hi[3]) {
  return (pack_unorm(normalize(v[0], lo[0], hi[0]), 11) << 21) | (pack_unorm(normalize(v[1], lo[1], hi[1]), 10) << 11) |
         pack_unorm(normalize(v[2], lo[2], hi[2]), 11);
}

// Largest |component| index in bits 30-31, the other three as 10-bit q * sqrt(1/2) + 0.5.
uint32_t pack_rotation(const float in[4]) {
  float q[4];
  const float n = std::sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2] + in[3] * in[3]);
  for (int i = 0; i < 4; ++i) q[i] = in[i] / n;
  uint32_t largest = 0;
  for (uint32_t i = 1; i < 4; ++i)
    if (std::fabs(q[i]) > std::fabs(q[largest])) largest = i;
  if (q[largest] < 0)
    for (float& v : q) v = -v;
  uint32_t word = largest;
  for (uint32_t i = 0; i < 4; ++i)
    if (i != largest) word = (word << 10) | pack_unorm(q[i] * 0.70710678f + 0.5f, 10);
  return word;
}

uint32_t pack_color(const Gaussian& g, const Range& r, bool color_range) {
  uint32_t word = 0;
  for (int c = 0; c < 3; ++c) {
    const float shown = 0.5f + kC0 * g.dc[c];
    const float t = color_range ? normalize(shown, r.cmin[c], r.cmax[c]) : shown;
    word = (word << 8) | pack_unorm(t, 8);
  }
  return (word << 8) | pack_unorm(sigmoid(g.opacity_logit), 8);
}

void put_u32(Bytes& b, uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void put_f32(Bytes& b, float v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  put_u32(b, u);
}

const char* const kChunkProps[18] = {"min_x", "min_y", "min_z", "max_x", "max_y", "max_z",
                                     "min_scale_x", "min_scale_y", "min_scale_z", "max_scale_x", "max_scale_y", "max_scale_z",
                                     "min_r", "min_g", "min_b", "max_r", "max_g", "max_b"};

std::string header_text(size_t chunks, size_t n, const Options& o) {
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment test\nelement chunk " + std::to_string(chunks) + "\n";
  for (int k = 0; k < (o.color_range ? 18 : 12); ++k) h += std::string("property float ") + kChunkProps[k] + "\n";
  h += "element vertex " + std::to_string(n) + "\n";
  for (const char* p : {"packed_position", "packed_rotation", "packed_scale", "packed_color"})
    h += std::string("property uint ") + p + "\n";
  if (o.sh_degree > 0) {
    h += "element sh " + std::to_string(n) + "\n";
    const int rest = 3 * ((o.sh_degree + 1) * (o.sh_degree + 1) - 1);
    for (int k = 0; k < rest; ++k) h += "property uchar f_rest_" + std::to_string(k) + "\n";
  }
  return h + "end_header\n";
}

void put_range(Bytes& b, const Range& r, bool color_range) {
  for (const float* v : {r.pmin, r.pmax, r.smin, r.smax})
    for (int c = 0; c < 3; ++c) put_f32(b, v[c]);
  if (color_range)
    for (const float* v : {r.cmin, r.cmax})
      for (int c = 0; c < 3; ++c) put_f32(b, v[c]);
}

// Vertex i uses ranges[i / 256].
Bytes encode(const std::vector<Gaussian>& gs, const std::vector<Range>& ranges, const Options& o) {
  const std::string h = header_text(ranges.size(), gs.size(), o);
  Bytes b(h.begin(), h.end());
  for (const Range& r : ranges) put_range(b, r, o.color_range);
  for (size_t i = 0; i < gs.size(); ++i) {
    const Gaussian& g = gs[i];
    const Range& r = ranges[i / 256];
    put_u32(b, pack_111011(g.pos, r.pmin, r.pmax));
    put_u32(b, pack_rotation(g.quat_wxyz));
    put_u32(b, pack_111011(g.log_scale, r.smin, r.smax));
    put_u32(b, pack_color(g, r, o.color_range));
  }
  for (const Gaussian& g : gs)
    for (float v : g.rest) b.push_back(static_cast<uint8_t>(std::max(0.0f, std::min(255.0f, std::trunc((v / 8.0f + 0.5f) * 256.0f)))));
  return b;
}

Range test_range() {
  return {{-2.0f, -1.0f, 0.5f}, {3.0f, 4.0f, 8.0f}, {-8.0f, -7.0f, -6.0f}, {-1.0f, 0.0f, -2.0f},
          {0.1f, 0.2f, 0.0f}, {0.9f, 0.7f, 1.2f}};
}

std::vector<float> test_rest(int degree, int seed) {
  const int n = 3 * ((degree + 1) * (degree + 1) - 1);
  std::vector<float> r(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) r[static_cast<size_t>(i)] = 3.5f * std::sin(0.9f * static_cast<float>(i + 1) + static_cast<float>(seed));
  return r;
}

// Three Gaussians inside test_range() (colours inside its colour range too).
std::vector<Gaussian> test_gaussians(int degree) {
  std::vector<Gaussian> gs = {
      {{0.25f, 1.5f, 2.0f}, {-3.0f, -2.5f, -4.0f}, {0.9f, 0.1f, -0.3f, 0.2f}, {0.5f, -0.5f, 1.0f}, 1.5f, {}},
      {{-1.75f, -0.9f, 7.5f}, {-7.9f, -0.1f, -5.0f}, {-0.2f, 0.8f, 0.4f, -0.3f}, {-1.2f, 0.3f, 0.0f}, -3.0f, {}},
      {{2.9f, 3.9f, 0.6f}, {-1.1f, -6.5f, -2.1f}, {0.1f, -0.2f, 0.3f, -0.9f}, {1.2f, -0.8f, 1.5f}, 0.2f, {}},
  };
  for (size_t i = 0; i < gs.size(); ++i) gs[i].rest = test_rest(degree, static_cast<int>(i));
  return gs;
}

Status read(const Bytes& b, GaussianScene& s, size_t len = SIZE_MAX) {
  return read_compressed_ply(b.data(), std::min(len, b.size()), "test.ply", s);
}

void check_gaussian(const GaussianScene& s, size_t i, const Gaussian& g, const Range& r, bool color_range) {
  CAPTURE(i);
  const int bits[3] = {11, 10, 11};
  for (int c = 0; c < 3; ++c) {
    CHECK(std::fabs(s.positions[3 * i + c] - g.pos[c]) <= unorm_tol(r.pmin[c], r.pmax[c], bits[c]));
    CHECK(std::fabs(s.log_scales[3 * i + c] - g.log_scale[c]) <= unorm_tol(r.smin[c], r.smax[c], bits[c]));
    const float shown_tol = color_range ? unorm_tol(r.cmin[c], r.cmax[c], 8) : unorm_tol(0.0f, 1.0f, 8);
    CHECK(std::fabs(s.sh[i * static_cast<size_t>(s.sh_coeffs()) * 3 + c] - g.dc[c]) <= shown_tol / kC0);
  }
  CHECK(std::fabs(sigmoid(s.opacity_logits[i]) - sigmoid(g.opacity_logit)) <= kAlphaTol);
  float q[4];
  const float n = std::sqrt(g.quat_wxyz[0] * g.quat_wxyz[0] + g.quat_wxyz[1] * g.quat_wxyz[1] +
                            g.quat_wxyz[2] * g.quat_wxyz[2] + g.quat_wxyz[3] * g.quat_wxyz[3]);
  for (int c = 0; c < 4; ++c) q[c] = g.quat_wxyz[c] / n;
  const float* d = &s.rotations[4 * i];
  const float sign = q[0] * d[0] + q[1] * d[1] + q[2] * d[2] + q[3] * d[3] < 0 ? -1.0f : 1.0f;
  for (int c = 0; c < 4; ++c) CHECK(std::fabs(d[c] - sign * q[c]) <= kRotTol);
}

bool mentions(const Status& st, const std::string& text) { return st.message().find(text) != std::string::npos; }

// Replaces the first occurrence of `from` in the header part of a file.
Bytes edit_header(const Bytes& file, const std::string& from, const std::string& to) {
  std::string s(file.begin(), file.end());
  const size_t at = s.find(from);
  REQUIRE(at != std::string::npos);
  REQUIRE(at < s.find("end_header"));
  s.replace(at, from.size(), to);
  return Bytes(s.begin(), s.end());
}

}  // namespace

TEST_CASE("compressed ply: decodes one chunk without chunk colour ranges") {
  const auto gs = test_gaussians(0);
  const Range r = test_range();
  GaussianScene s;
  const Status st = read(encode(gs, {r}, {}), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(s.check_consistent().empty());
  REQUIRE(s.size() == 3);
  CHECK(s.sh_degree == 0);
  CHECK(s.source_axes == AxisConvention::rdf);
  CHECK(s.axes == AxisConvention::rdf);
  for (size_t i = 0; i < gs.size(); ++i) check_gaussian(s, i, gs[i], r, false);
}

TEST_CASE("compressed ply: decodes colours inside chunk colour ranges") {
  const auto gs = test_gaussians(0);
  const Range r = test_range();
  Options o;
  o.color_range = true;
  GaussianScene s;
  const Status st = read(encode(gs, {r}, o), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  for (size_t i = 0; i < gs.size(); ++i) check_gaussian(s, i, gs[i], r, true);
  // The range is really used: the chunk maximum colour maps to 0xff exactly.
  Gaussian top = gs[0];
  for (int c = 0; c < 3; ++c) top.dc[c] = (r.cmax[c] - 0.5f) / kC0;
  GaussianScene t;
  REQUIRE(read(encode({top}, {r}, o), t).ok());
  for (int c = 0; c < 3; ++c) CHECK(t.sh[static_cast<size_t>(c)] == doctest::Approx(top.dc[c]).epsilon(1e-5));
}

TEST_CASE("compressed ply: sh element is reordered from channel-major to RGB-innermost") {
  for (int degree = 1; degree <= 3; ++degree) {
    CAPTURE(degree);
    const auto gs = test_gaussians(degree);
    Options o;
    o.sh_degree = degree;
    GaussianScene s;
    const Status st = read(encode(gs, {test_range()}, o), s);
    REQUIRE_MESSAGE(st.ok(), st.message());
    REQUIRE(s.sh_degree == degree);
    REQUIRE(s.check_consistent().empty());
    const size_t k = static_cast<size_t>(s.sh_coeffs());
    for (size_t i = 0; i < gs.size(); ++i)
      for (size_t c = 0; c < 3; ++c)
        for (size_t j = 1; j < k; ++j) {
          CAPTURE(i);
          CAPTURE(j);
          CHECK(std::fabs(s.sh[(i * k + j) * 3 + c] - gs[i].rest[c * (k - 1) + (j - 1)]) <= kShTol);
        }
  }
}

TEST_CASE("compressed ply: sh bytes 0 and 255 decode to the range ends") {
  auto gs = test_gaussians(1);
  gs.resize(1);
  gs[0].rest.assign(9, 0.0f);
  gs[0].rest[0] = -5.0f;  // clamps to byte 0 -> -4
  gs[0].rest[8] = 5.0f;   // clamps to byte 255 -> +4
  Options o;
  o.sh_degree = 1;
  GaussianScene s;
  REQUIRE(read(encode(gs, {test_range()}, o), s).ok());
  CHECK(s.sh[(0 * 4 + 1) * 3 + 0] == -4.0f);
  CHECK(s.sh[(0 * 4 + 3) * 3 + 2] == 4.0f);
}

TEST_CASE("compressed ply: vertices after the first 256 use the next chunk") {
  std::vector<Gaussian> gs;
  Range a = test_range(), b = test_range();
  for (int c = 0; c < 3; ++c) b.pmin[c] += 100.0f, b.pmax[c] += 100.0f;
  for (int i = 0; i < 300; ++i) {
    Gaussian g = test_gaussians(0)[static_cast<size_t>(i % 3)];
    if (i >= 256)
      for (float& p : g.pos) p += 100.0f;
    gs.push_back(g);
  }
  GaussianScene s;
  const Status st = read(encode(gs, {a, b}, {}), s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(s.size() == 300);
  for (size_t i : {size_t{0}, size_t{255}, size_t{256}, size_t{299}}) check_gaussian(s, i, gs[i], i < 256 ? a : b, false);
}

TEST_CASE("compressed ply: read_ply hands chunked files to the compressed reader") {
  const auto gs = test_gaussians(1);
  Options o;
  o.sh_degree = 1;
  const Bytes file = encode(gs, {test_range()}, o);
  GaussianScene direct, via_ply;
  REQUIRE(read(file, direct).ok());
  const Status st = exg::io::read_ply(file.data(), file.size(), "test.ply", via_ply);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(via_ply.positions == direct.positions);
  CHECK(via_ply.sh == direct.sh);
}

TEST_CASE("compressed ply: NaN or infinity in chunk ranges is an error naming chunk and property") {
  const auto gs = test_gaussians(0);
  std::vector<Gaussian> many(gs.begin(), gs.end());
  many.resize(260, gs[0]);
  Range bad = test_range();
  bad.smax[1] = std::numeric_limits<float>::quiet_NaN();
  GaussianScene s;
  Status st = read(encode(many, {test_range(), bad}, {}), s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "test.ply"));
  CHECK(mentions(st, "chunk 1"));
  CHECK(mentions(st, "max_scale_y"));
  CHECK(mentions(st, "NaN"));
  CHECK(s.size() == 0);

  Options o;
  o.color_range = true;
  bad = test_range();
  bad.cmin[2] = -std::numeric_limits<float>::infinity();
  st = read(encode(gs, {bad}, o), s);
  CHECK(mentions(st, "chunk 0"));
  CHECK(mentions(st, "min_b"));
  CHECK(mentions(st, "infinite"));
}

TEST_CASE("compressed ply: every truncation of a small valid file is an error") {
  Options o;
  o.sh_degree = 1;
  o.color_range = true;
  const Bytes file = encode(test_gaussians(1), {test_range()}, o);
  for (size_t len = 0; len < file.size(); ++len) {
    CAPTURE(len);
    GaussianScene s;
    s.resize(2);  // must come back empty
    const Status st = read(file, s, len);
    CHECK(!st.ok());
    CHECK(s.size() == 0);
  }
}

TEST_CASE("compressed ply: structural errors are reported") {
  const auto gs = test_gaussians(1);
  Options o;
  o.sh_degree = 1;
  const Bytes file = encode(gs, {test_range()}, o);
  GaussianScene s;

  // Chunk count disagrees with ceil(vertices / 256).
  Status st = read(edit_header(file, "element chunk 1", "element chunk 2"), s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(mentions(st, "chunk"));
  // A packed property missing, or of the wrong type.
  st = read(edit_header(file, "packed_color", "packed_colour"), s);
  CHECK(mentions(st, "packed_color"));
  st = read(edit_header(file, "property uint packed_position", "property float packed_position"), s);
  CHECK(mentions(st, "packed_position"));
  // Only some colour range columns.
  st = read(edit_header(file, "property float max_scale_z\n", "property float max_scale_z\nproperty float min_r\n"), s);
  CHECK(mentions(st, "colour range"));
  // sh with a property count of no SH degree, or the wrong row count.
  st = read(edit_header(file, "property uchar f_rest_8\n", "property uchar f_rest_8\nproperty uchar f_rest_9\n"), s);
  CHECK(mentions(st, "'sh'"));
  st = read(edit_header(file, "element sh 3", "element sh 2"), s);
  CHECK(mentions(st, "'sh'"));
  // No chunk element at all.
  st = read(edit_header(file, "element chunk", "element chonk"), s);
  CHECK(mentions(st, "'chunk'"));
  // An absurd vertex count in a tiny file.
  st = read(edit_header(file, "element vertex 3", "element vertex 4000000000"), s);
  CHECK(st.code() == StatusCode::malformed);
  CHECK(s.size() == 0);
  // Empty file and non-PLY bytes.
  CHECK(!read(Bytes{}, s).ok());
  CHECK(!read(Bytes{'N', 'G', 'S', 'P'}, s).ok());
}
