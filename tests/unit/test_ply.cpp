#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "io/opacity_limits.h"
#include "io/scene_io.h"
#include "support/scene_fixtures.h"

using namespace exg;

namespace {

void check_same(const GaussianScene& a, const GaussianScene& b) {
  CHECK(a.sh_degree == b.sh_degree);
  CHECK(a.size() == b.size());
  CHECK(test::bit_equal(a.positions, b.positions));
  CHECK(test::bit_equal(a.log_scales, b.log_scales));
  CHECK(test::bit_equal(a.rotations, b.rotations));
  CHECK(test::bit_equal(a.opacity_logits, b.opacity_logits));
  CHECK(test::bit_equal(a.sh, b.sh));
  CHECK(test::bit_equal(a.features, b.features));
  CHECK(a.feature_names == b.feature_names);
}

// A PLY whose vertex properties come in the given order, one Gaussian whose
// attribute values are derived from the property name (so the order is testable).
std::vector<uint8_t> ply_with_order(const std::vector<std::string>& props, bool ascii) {
  std::string h = std::string("ply\nformat ") + (ascii ? "ascii" : "binary_little_endian") + " 1.0\nelement vertex 2\n";
  for (const auto& p : props) h += "property float " + p + "\n";
  h += "end_header\n";
  std::vector<uint8_t> out = test::bytes_of(h);
  for (int row = 0; row < 2; ++row) {
    std::string line;
    for (const auto& p : props) {
      float v = static_cast<float>(std::hash<std::string>{}(p) % 1000) / 256.0f + static_cast<float>(row);
      if (ascii) line += std::to_string(v) + " ";
      else test::append_floats(out, {v});
    }
    if (ascii) {
      line += "\n";
      out.insert(out.end(), line.begin(), line.end());
    }
  }
  return out;
}

float expected_value(const std::string& p, int row) {
  return static_cast<float>(std::hash<std::string>{}(p) % 1000) / 256.0f + static_cast<float>(row);
}

}  // namespace

TEST_CASE("ply: write -> read round trip is bit-exact at every SH degree, with features") {
  for (int degree = 0; degree <= 3; ++degree) {
    const GaussianScene s = test::random_scene(57, degree, degree == 2 ? 3 : 0, 11u + static_cast<uint32_t>(degree));
    const std::vector<uint8_t> bytes = io::encode_ply(s);
    GaussianScene r;
    REQUIRE(io::read_ply(bytes.data(), bytes.size(), "mem.ply", r).ok());
    check_same(s, r);
    CHECK(r.axes == AxisConvention::rdf);
  }
}

TEST_CASE("ply: SH3 file has 45 f_rest properties in channel-major order") {
  GaussianScene s = test::random_scene(1, 3, 0, 5);
  for (int k = 0; k < 16; ++k)
    for (int c = 0; c < 3; ++c) s.sh[static_cast<size_t>(k * 3 + c)] = static_cast<float>(100 * c + k);
  const std::vector<uint8_t> bytes = io::encode_ply(s);
  const std::string text(bytes.begin(), bytes.end());
  CHECK(text.find("property float f_rest_44\n") != std::string::npos);
  CHECK(text.find("f_rest_45") == std::string::npos);
  // Row layout: x y z nx ny nz dc0 dc1 dc2 rest0..44 ...; rest 15 is G of coefficient 1.
  const size_t body = text.find("end_header\n") + 11;
  float rest15;
  std::memcpy(&rest15, bytes.data() + body + (9 + 15) * 4, 4);
  CHECK(rest15 == 101.0f);
  float rest0;
  std::memcpy(&rest0, bytes.data() + body + 9 * 4, 4);
  CHECK(rest0 == 1.0f);
}

TEST_CASE("ply: properties are matched by name in any order, ASCII and binary, extras ignored") {
  std::vector<std::string> props = {"x",     "y",     "z",       "rot_0",   "rot_1",   "rot_2",  "rot_3",
                                    "scale_0", "scale_1", "scale_2", "opacity", "f_dc_0", "f_dc_1", "f_dc_2",
                                    "nx",    "custom_thing"};
  for (int perm = 0; perm < 4; ++perm) {
    std::mt19937 rng(static_cast<uint32_t>(perm));
    std::shuffle(props.begin(), props.end(), rng);
    for (bool ascii : {false, true}) {
      const auto bytes = ply_with_order(props, ascii);
      GaussianScene s;
      const Status st = io::read_ply(bytes.data(), bytes.size(), "perm.ply", s);
      REQUIRE_MESSAGE(st.ok(), st.message());
      REQUIRE(s.size() == 2);
      for (int row = 0; row < 2; ++row) {
        const float tol = ascii ? 1e-5f : 0.0f;
        CHECK(std::fabs(s.positions[3 * row + 1] - expected_value("y", row)) <= tol);
        CHECK(std::fabs(s.rotations[4 * row + 3] - expected_value("rot_3", row)) <= tol);
        CHECK(std::fabs(s.log_scales[3 * row + 2] - expected_value("scale_2", row)) <= tol);
        CHECK(std::fabs(s.opacity_logits[row] - expected_value("opacity", row)) <= tol);
        CHECK(std::fabs(s.sh[3 * row + 1] - expected_value("f_dc_1", row)) <= tol);
      }
    }
  }
}

TEST_CASE("ply: feature channels f_feat_* and feature_* are kept") {
  for (const std::string prefix : {"f_feat_", "feature_"}) {
    std::vector<std::string> props = {"x", "y", "z", "rot_0", "rot_1", "rot_2", "rot_3", "scale_0", "scale_1",
                                      "scale_2", "opacity", "f_dc_0", "f_dc_1", "f_dc_2", prefix + "1", prefix + "0"};
    const auto bytes = ply_with_order(props, false);
    GaussianScene s;
    REQUIRE(io::read_ply(bytes.data(), bytes.size(), "feat.ply", s).ok());
    REQUIRE(s.feature_count() == 2);
    CHECK(s.feature_names[0] == prefix + "0");
    CHECK(s.features[1] == expected_value(prefix + "1", 0));
    CHECK(s.features[2] == expected_value(prefix + "0", 1));
  }
}

TEST_CASE("ply: bad input names the file, the place and the reason") {
  const GaussianScene good = test::random_scene(3, 1, 0, 3);
  const std::vector<uint8_t> bytes = io::encode_ply(good);
  GaussianScene s;

  SUBCASE("every truncation length fails cleanly") {
    for (size_t len = 0; len < bytes.size(); ++len) {
      const Status st = io::read_ply(bytes.data(), len, "cut.ply", s);
      REQUIRE_MESSAGE(!st.ok(), "truncated to " << len << " bytes was accepted");
      CHECK(st.message().find("cut.ply") == 0);
      CHECK(s.size() == 0);
    }
  }
  SUBCASE("absurd element count") {
    std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000000\n";
    for (const char* p : {"x", "y", "z", "rot_0", "rot_1", "rot_2", "rot_3", "scale_0", "scale_1", "scale_2",
                          "opacity", "f_dc_0", "f_dc_1", "f_dc_2"})
      h += std::string("property float ") + p + "\n";
    const auto b = test::bytes_of(h + "end_header\n");
    const Status st = io::read_ply(b.data(), b.size(), "huge.ply", s);
    CHECK(!st.ok());
    CHECK(st.message().find("4000000000000") != std::string::npos);
  }
  SUBCASE("non-float property type") {
    std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex 1\n";
    for (const char* p : {"y", "z", "rot_0", "rot_1", "rot_2", "rot_3", "scale_0", "scale_1", "scale_2", "opacity",
                          "f_dc_0", "f_dc_1", "f_dc_2"})
      h += std::string("property float ") + p + "\n";
    h += "property uchar x\nend_header\n";
    auto b = test::bytes_of(h);
    b.resize(b.size() + 13 * 4 + 1);
    const Status st = io::read_ply(b.data(), b.size(), "types.ply", s);
    CHECK(!st.ok());
    CHECK(st.message().find("'x' has type uchar") != std::string::npos);
  }
  SUBCASE("NaN anywhere and Inf outside opacity name the vertex and property") {
    const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
    struct Case { float* (*field)(GaussianScene&); float value; const char* property; };
    const Case cases[] = {
        {[](GaussianScene& g) { return &g.opacity_logits[2]; }, nan, "vertex 2, property 'opacity'"},
        {[](GaussianScene& g) { return &g.positions[3 * 2 + 1]; }, inf, "vertex 2, property 'y'"},
        {[](GaussianScene& g) { return &g.log_scales[3 * 2]; }, -inf, "vertex 2, property 'scale_0'"},
        {[](GaussianScene& g) { return &g.rotations[4 * 2 + 3]; }, inf, "vertex 2, property 'rot_3'"},
    };
    for (const Case& c : cases) {
      GaussianScene g = good;
      *c.field(g) = c.value;
      const auto b = io::encode_ply(g);
      const Status st = io::read_ply(b.data(), b.size(), "nan.ply", s);
      CHECK(!st.ok());
      CHECK_MESSAGE(st.message().find(c.property) != std::string::npos, st.message());
    }
  }
  SUBCASE("+-inf opacity reads as alpha 1 / 0 (splat-transform writes -inf for alpha 0)") {
    GaussianScene g = good;
    g.opacity_logits[0] = -std::numeric_limits<float>::infinity();
    g.opacity_logits[1] = std::numeric_limits<float>::infinity();
    const auto b = io::encode_ply(g);
    REQUIRE(io::read_ply(b.data(), b.size(), "inf.ply", s).ok());
    CHECK(s.opacity_logits[0] == io::saturated_opacity_logit(false));
    CHECK(s.opacity_logits[1] == io::saturated_opacity_logit(true));
    CHECK(s.opacity_logits[0] == doctest::Approx(-13.8155).epsilon(1e-4));
    CHECK(s.opacity_logits[2] == g.opacity_logits[2]);
  }
  SUBCASE("missing property, wrong SH count, big endian, empty") {
    auto b = test::bytes_of("ply\nformat binary_little_endian 1.0\nelement vertex 0\nproperty float x\nend_header\n");
    Status st = io::read_ply(b.data(), b.size(), "m.ply", s);
    CHECK(st.message().find("no property 'y'") != std::string::npos);
    b = test::bytes_of("ply\nformat binary_big_endian 1.0\nend_header\n");
    st = io::read_ply(b.data(), b.size(), "be.ply", s);
    CHECK(st.code() == StatusCode::unsupported);
    st = io::read_ply(nullptr, 0, "empty.ply", s);
    CHECK(st.message() == "empty.ply: empty file");
    GaussianScene g = good;
    std::vector<uint8_t> e = io::encode_ply(g);
    std::string t(e.begin(), e.end());
    const size_t at = t.find("property float f_rest_8\n");
    REQUIRE(at != std::string::npos);
    t.erase(at, std::string("property float f_rest_8\n").size());
    e.assign(t.begin(), t.end());
    st = io::read_ply(e.data(), e.size(), "sh.ply", s);
    CHECK(!st.ok());
    CHECK(st.message().find("8 f_rest") != std::string::npos);
  }
}

TEST_CASE("ply: ASCII absurd counts and garbage values fail") {
  auto b = test::bytes_of("ply\nformat ascii 1.0\nelement vertex 99999999999\nproperty float x\nend_header\n1\n");
  GaussianScene s;
  CHECK(!io::read_ply(b.data(), b.size(), "a.ply", s).ok());
  b = test::bytes_of("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\nabc\n");
  CHECK(!io::read_ply(b.data(), b.size(), "a.ply", s).ok());
}
