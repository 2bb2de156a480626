#include <doctest/doctest.h>

#include <cmath>

#include "io/scene_io.h"
#include "support/scene_fixtures.h"

using namespace exg;

namespace {

const std::string kPlantDir = std::string(EXG_SHARED_DATA) + "/exemplars/plant/";

void normalized_quat(const GaussianScene& s, size_t i, float q[4]) {
  const float* r = &s.rotations[4 * i];
  const float n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  for (int c = 0; c < 4; ++c) q[c] = r[c] / n;
}

}  // namespace

TEST_CASE("splat: decodes a record built in the test") {
  std::vector<uint8_t> b;
  test::append_floats(b, {1.5f, -2.0f, 0.25f, 0.01f, 0.02f, 0.5f});
  for (int v : {255, 128, 0, 51, 255, 128, 128, 128}) b.push_back(static_cast<uint8_t>(v));
  GaussianScene s;
  REQUIRE(io::read_splat(b.data(), b.size(), "one.splat", s).ok());
  REQUIRE(s.size() == 1);
  CHECK(s.positions[1] == -2.0f);
  CHECK(std::exp(s.log_scales[2]) == doctest::Approx(0.5f).epsilon(1e-6));
  CHECK(0.5f + kShC0 * s.sh[0] == doctest::Approx(1.0f).epsilon(1e-6));
  CHECK(0.5f + kShC0 * s.sh[2] == doctest::Approx(0.0f).epsilon(1e-6));
  CHECK(sigmoid(s.opacity_logits[0]) == doctest::Approx(0.2f).epsilon(1e-5));
  CHECK(s.rotations[0] == doctest::Approx(127.0f / 128.0f));
  CHECK(s.rotations[1] == 0.0f);
}

TEST_CASE("splat: the shared plant loads identically from .splat and .ply within the .splat quantisation") {
  // Tolerances: positions and scales are float32 in both files (exact up to
  // log/exp rounding, 1e-5 relative); colour and opacity are 8-bit in .splat
  // (half a step: 0.5/255 in displayed units); the quaternion is 8-bit per
  // component (the PLY holds the normalised quaternion: 1/128 per component).
  GaussianScene a, b;
  io::SceneFormat fa, fb;
  REQUIRE(io::read_scene_file(kPlantDir + "plant.splat", a, &fa).ok());
  REQUIRE(io::read_scene_file(kPlantDir + "plant.ply", b, &fb).ok());
  CHECK(fa == io::SceneFormat::splat);
  CHECK(fb == io::SceneFormat::ply);
  REQUIRE(a.size() == 113648);
  REQUIRE(b.size() == a.size());
  float worst_pos = 0, worst_scale = 0, worst_colour = 0, worst_opacity = 0, worst_quat = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    for (int c = 0; c < 3; ++c) {
      worst_pos = std::max(worst_pos, std::fabs(a.positions[3 * i + c] - b.positions[3 * i + c]));
      worst_scale = std::max(worst_scale, std::fabs(std::exp(a.log_scales[3 * i + c]) / std::exp(b.log_scales[3 * i + c]) - 1));
      worst_colour = std::max(worst_colour, std::fabs(kShC0 * (a.sh[3 * i + c] - b.sh[3 * i + c])));
    }
    worst_opacity = std::max(worst_opacity, std::fabs(sigmoid(a.opacity_logits[i]) - sigmoid(b.opacity_logits[i])));
    float qa[4], qb[4];
    normalized_quat(a, i, qa);
    normalized_quat(b, i, qb);
    for (int c = 0; c < 4; ++c) worst_quat = std::max(worst_quat, std::fabs(qa[c] - qb[c]));
  }
  CHECK(worst_pos == 0.0f);
  CHECK(worst_scale < 1e-5f);
  CHECK(worst_colour <= 0.5f / 255.0f);
  CHECK(worst_opacity <= 0.5f / 255.0f);
  CHECK(worst_quat <= 1.0f / 128.0f);
}

TEST_CASE("splat: bad input") {
  GaussianScene s;
  Status st = io::read_splat(nullptr, 0, "e.splat", s);
  CHECK(st.message() == "e.splat: empty file");
  std::vector<uint8_t> b(64, 0);
  for (size_t len = 1; len < b.size(); ++len) {
    if (len % 32 == 0) continue;
    st = io::read_splat(b.data(), len, "t.splat", s);
    REQUIRE(!st.ok());
    CHECK(st.message().find("not a multiple of the 32-byte") != std::string::npos);
  }
  test::append_floats(b, {0, std::nanf(""), 0, 1, 1, 1});
  b.resize(96);
  st = io::read_splat(b.data(), b.size(), "n.splat", s);
  CHECK(st.message().find("record 2, position component 1 is NaN") != std::string::npos);
  CHECK(s.size() == 0);
}

TEST_CASE("scene file: unknown formats and missing files give clear errors") {
  GaussianScene s;
  Status st = io::read_scene_file("/nonexistent/x.ply", s);
  CHECK(st.code() == StatusCode::io_error);
  CHECK(st.message().find("/nonexistent/x.ply") == 0);
  CHECK(io::detect_scene_format(nullptr, 0, "a.bin") == io::SceneFormat::unknown);
}
