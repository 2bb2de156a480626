// glTF KHR_gaussian_splatting: written splats read back as the same Gaussians
// (positions, rotations, SH exact after the axis flip; scales and opacities
// through exp/log and sigmoid/logit), the PLY path and the GLB path of the
// plant give the same picture, and damaged files are refused, never crash.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "core/random.h"
#include "io/axis_flip.h"
#include "io/scene_io.h"
#include "support/render_compare.h"
#include "support/run_cli.h"
#include "support/trained_bundle.h"

namespace {

using exg::AxisConvention;
using exg::GaussianScene;
namespace io = exg::io;

GaussianScene random_scene(size_t n, int degree, AxisConvention axes) {
  GaussianScene s;
  s.sh_degree = degree;
  s.axes = s.source_axes = axes;
  s.resize(n);
  uint64_t c = 0;
  auto u = [&c] { return static_cast<float>(exg::unit_double(exg::splitmix64(++c))); };
  for (float& v : s.positions) v = 2 * u() - 1;
  for (float& v : s.log_scales) v = -6 + 4 * u();
  for (float& v : s.rotations) v = 2 * u() - 1;
  for (float& v : s.opacity_logits) v = -4 + 8 * u();
  for (float& v : s.sh) v = u() - 0.5f;
  return s;
}

GaussianScene round_trip(const GaussianScene& s) {
  std::vector<uint8_t> bytes;
  REQUIRE(io::encode_gltf_splats(s, bytes).ok());
  GaussianScene back;
  const exg::Status st = io::read_gltf_splats(bytes.data(), bytes.size(), "memory.glb", back);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return back;
}

}  // namespace

TEST_CASE("gltf splats: a written scene reads back as the same Gaussians, in glTF's +y-up axes") {
  for (int degree = 0; degree <= 3; ++degree) {
    CAPTURE(degree);
    for (AxisConvention axes : {AxisConvention::rub, AxisConvention::rdf}) {
      const GaussianScene s = random_scene(257, degree, axes);
      const GaussianScene back = round_trip(s);
      REQUIRE(back.size() == s.size());
      CHECK(back.sh_degree == degree);
      CHECK(back.axes == AxisConvention::rub);
      const GaussianScene want = axes == AxisConvention::rdf ? io::rdf_to_gltf(s) : s;  // what glTF holds
      for (size_t i = 0; i < s.size(); ++i) {
        for (size_t a = 0; a < 3; ++a) {
          CHECK(back.positions[3 * i + a] == want.positions[3 * i + a]);
          CHECK(std::fabs(back.log_scales[3 * i + a] - want.log_scales[3 * i + a]) < 1e-5f);
        }
        // Rotations are written normalised, w last: the same unit quaternion.
        const float* q = &want.rotations[4 * i];
        const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        for (size_t a = 0; a < 4; ++a) CHECK(std::fabs(back.rotations[4 * i + a] - q[a] / n) < 1e-6f);
        CHECK(std::fabs(back.opacity_logits[i] - want.opacity_logits[i]) < 1e-3f);
      }
      CHECK(back.sh == want.sh);
    }
  }
  GaussianScene empty;
  std::vector<uint8_t> bytes;
  CHECK(io::encode_gltf_splats(empty, bytes).code() == exg::StatusCode::invalid_argument);
}

TEST_CASE("gltf splats: the plant as GLB renders as its PLY does (excellgen convert), and info reads it") {
  const std::string plant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
  GaussianScene original;
  REQUIRE(io::read_scene_file(plant, original).ok());
  const std::string glb = "/tmp/exg_gltf_test_plant.glb";
  exg::test::RunResult r = exg::test::run_cli("convert " + plant + " --out " + glb);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  GaussianScene back;
  io::SceneFormat format = io::SceneFormat::unknown;
  REQUIRE(io::read_scene_file(glb, back, &format).ok());
  CHECK(format == io::SceneFormat::gltf);
  REQUIRE(back.size() == original.size());
  CHECK(back.axes == AxisConvention::rub);  // glTF's axes; the capture's are RDF
  const exg::Image a = exg::test::render_view0(original, original),
                   b = exg::test::render_view0(io::gltf_to_rdf(back), original);
  const double db = exg::test::psnr(a, b, false);
  MESSAGE("plant via GLB: PSNR " << db << " dB against the capture");
  CHECK(db > 60.0);
  r = exg::test::run_cli("info " + glb);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("format: gltf (KHR_gaussian_splatting)") != std::string::npos);
  CHECK(r.out.find("splats: 113648") != std::string::npos);
  std::remove(glb.c_str());
}

TEST_CASE("gltf splats: truncated and bit-flipped files are refused with a message, never crash") {
  const GaussianScene s = random_scene(40, 1, AxisConvention::rub);
  std::vector<uint8_t> bytes;
  REQUIRE(io::encode_gltf_splats(s, bytes).ok());
  size_t refused = 0, cuts = 0;
  for (size_t n = 0; n < bytes.size(); n += 7, ++cuts) {
    GaussianScene out;
    const exg::Status st = io::read_gltf_splats(bytes.data(), n, "cut.glb", out);
    refused += !st.ok();
    if (!st.ok()) CHECK(st.message().find("cut.glb") != std::string::npos);
  }
  CHECK(refused == cuts);  // every proper prefix is refused
  size_t read_ok = 0;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    std::vector<uint8_t> flipped = bytes;
    flipped[i] ^= 0x10;
    GaussianScene out;
    const exg::Status st = io::read_gltf_splats(flipped.data(), flipped.size(), "flipped.glb", out);
    if (st.ok()) {
      ++read_ok;  // a flip inside the float data is a valid, different file
      CHECK(out.size() == s.size());
    }
  }
  MESSAGE(read_ok << " of " << (bytes.size() + 2) / 3 << " bit flips still read (float payload)");
  // Not a splat file: a glTF without the extension.
  const std::string mesh_only = R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{}}]}]})";
  GaussianScene out;
  const exg::Status st =
      io::read_gltf_splats(reinterpret_cast<const uint8_t*>(mesh_only.data()), mesh_only.size(), "mesh.gltf", out);
  CHECK(!st.ok());
  CHECK(st.message().find("KHR_gaussian_splatting") != std::string::npos);
}

TEST_CASE("gltf splats: a generated plant written by generate --out x.glb loads back as its PLY") {
  const std::string glb = "/tmp/exg_gltf_test_gen.glb", ply = "/tmp/exg_gltf_test_gen.ply";
  const std::string common = "generate " + exg::test::tiny_trained_bundle() +
                             " --volume box:-0.3,-0.5,-0.3,0.3,0.1,0.3 --seed 4 --fast --threads 2 --out ";
  for (const std::string& out : {glb, ply}) {
    const exg::test::RunResult r = exg::test::run_cli(common + out);
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  }
  GaussianScene from_glb, from_ply;
  REQUIRE(io::read_scene_file(glb, from_glb).ok());
  REQUIRE(io::read_scene_file(ply, from_ply).ok());
  // Generated scenes are +y up: glTF keeps them, PLY flips them to RDF; undone here.
  const GaussianScene want = io::in_rub_axes(from_ply);
  REQUIRE(from_glb.size() == want.size());
  REQUIRE(from_glb.size() > 0);
  CHECK(from_glb.positions == want.positions);
  CHECK(from_glb.sh == want.sh);
  double worst = 0;
  for (size_t i = 0; i < want.log_scales.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::fabs(from_glb.log_scales[i] - want.log_scales[i])));
  CHECK(worst < 1e-5);
  std::remove(glb.c_str());
  std::remove(ply.c_str());
}
