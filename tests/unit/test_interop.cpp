// Interoperability with the tool users run: PlayCanvas's splat-transform (npm
// @playcanvas/splat-transform, installed by sdk/scripts/setup.sh) reads the SPZ,
// compressed PLY and PLY files excellgen writes, and excellgen reads the ones
// it writes (and its glTF KHR_gaussian_splatting GLB). Each crossing is judged by the reference render against the
// original (and the splat count), so an axis or encoding mismatch fails it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <unistd.h>

#include "io/axis_flip.h"
#include "io/scene_io.h"
#include "support/render_compare.h"
#include "support/run_cli.h"
#include "support/trained_bundle.h"

namespace {

using exg::GaussianScene;
using exg::test::psnr;
using exg::test::render_view0;
namespace io = exg::io;

const std::string kPlant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";

// The tool, or "" (then the test says so; the test command requires it).
std::string splat_transform() {
  const std::string tool = EXG_SPLAT_TRANSFORM;
  if (tool.empty() || access(tool.c_str(), X_OK) != 0) {
    if (std::getenv("EXG_REQUIRE_SPLAT_TRANSFORM"))
      FAIL("splat-transform is required (EXG_REQUIRE_SPLAT_TRANSFORM) but not installed: run sdk/scripts/setup.sh");
    MESSAGE("splat-transform not installed (sdk/scripts/setup.sh installs it): interop not checked");
    return "";
  }
  return tool;
}

std::string scratch(const std::string& name) {
  return "/tmp/exg_interop_" + std::to_string(static_cast<long>(getpid())) + "_" + name;
}

void convert_with_tool(const std::string& tool, const std::string& in, const std::string& out) {
  const exg::test::RunResult r = exg::test::run_command(tool + " -q -w " + in + " " + out);
  const std::string what = tool + " " + in + " " + out + ": " + r.out;
  REQUIRE_MESSAGE(r.exit_code == 0, what);
}

GaussianScene read(const std::string& path) {
  GaussianScene s;
  const exg::Status st = io::read_scene_file(path, s);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return s;
}

// Whole-frame and covered-pixel PSNR of `got` against `reference`, both framed on the reference.
// `gltf`: read_back came from a glTF file (its +y-up scene turns back as glTF tools turn captures).
void check_pictures(const GaussianScene& reference, const GaussianScene& read_back, const std::string& what, double min_db,
                    double min_foreground_db, bool gltf = false) {
  CHECK_MESSAGE(read_back.size() == reference.size(), what);
  // Readers give each format's own axes; compare in the reference's (io/axis_flip.h).
  const GaussianScene got = reference.axes == exg::AxisConvention::rub ? io::in_rub_axes(read_back)
                            : gltf                                     ? io::gltf_to_rdf(read_back)
                                                                       : io::in_rdf_axes(read_back);
  const exg::Image a = render_view0(reference, reference), b = render_view0(got, reference);
  const double db = psnr(a, b, false), fg = psnr(a, b, true);
  MESSAGE(what << ": " << got.size() << " splats, PSNR " << db << " dB (foreground " << fg << " dB)");
  CHECK_MESSAGE(db > min_db, what);
  CHECK_MESSAGE(fg > min_foreground_db, what);
}

}  // namespace

TEST_CASE("interop: splat-transform reads the SPZ, compressed PLY and PLY excellgen writes") {
  const std::string tool = splat_transform();
  if (tool.empty()) return;
  const GaussianScene plant = read(kPlant);
  struct Written {
    std::string name;
    exg::Status status;
  };
  const std::string spz3 = scratch("ours_v3.spz"), spz4 = scratch("ours_v4.spz");
  const std::string cply = scratch("ours.compressed.ply"), ply = scratch("ours.ply");
  io::SpzWriteOptions v4;
  v4.version = 4;
  for (const Written& w : {Written{spz3, io::write_spz_file(plant, spz3)}, Written{spz4, io::write_spz_file(plant, spz4, v4)},
                           Written{cply, io::write_compressed_ply_file(plant, cply)},
                           Written{ply, io::write_ply_file(plant, ply)}}) {
    REQUIRE_MESSAGE(w.status.ok(), w.status.message());
    const std::string back = scratch("back.ply");
    convert_with_tool(tool, w.name, back);
    // The plant's own quantisation bounds (test_writers: our readers give 63.8 dB for SPZ,
    // 70.4 dB for compressed PLY); the tool's PLY of our PLY is lossless.
    const bool lossy = w.name != ply;
    check_pictures(plant, read(back), "excellgen " + w.name.substr(w.name.rfind('_') + 1) + " -> splat-transform PLY",
                   lossy ? 55.0 : 90.0, lossy ? 47.0 : 90.0);
    std::remove(back.c_str());
    std::remove(w.name.c_str());
  }
}

TEST_CASE("interop: excellgen reads the SPZ, compressed PLY and PLY splat-transform writes") {
  const std::string tool = splat_transform();
  if (tool.empty()) return;
  const GaussianScene plant = read(kPlant);
  const std::string ours = scratch("source.ply");
  REQUIRE(io::write_ply_file(plant, ours).ok());
  for (const char* ext : {".spz", ".compressed.ply", ".ply", ".glb"}) {
    const std::string theirs = scratch(std::string("theirs") + ext);
    convert_with_tool(tool, ours, theirs);
    // GLB holds floats, but scales and opacities pass through exp/sigmoid and back.
    const bool lossy = std::string(ext) != ".ply" && std::string(ext) != ".glb";
    check_pictures(plant, read(theirs), std::string("splat-transform ") + ext + " -> excellgen", lossy ? 55.0 : 90.0,
                   lossy ? 47.0 : 90.0, std::string(ext) == ".glb");
    std::remove(theirs.c_str());
  }
  std::remove(ours.c_str());
}

TEST_CASE("interop: a generated plant written by excellgen generate crosses to splat-transform and back") {
  const std::string tool = splat_transform();
  if (tool.empty()) return;
  const std::string ply = scratch("gen.ply"), spz = scratch("gen.spz"), back = scratch("gen_back.ply");
  const std::string common = "generate " + exg::test::tiny_trained_bundle() +
                             " --volume box:-0.3,-0.5,-0.3,0.3,0.1,0.3 --seed 2 --fast --threads 2 --out ";
  for (const std::string& out : {ply, spz}) {
    const exg::test::RunResult r = exg::test::run_cli(common + out);
    REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  }
  convert_with_tool(tool, spz, back);
  check_pictures(read(ply), read(back), "generate .spz -> splat-transform PLY", 50.0, 45.0);  // measured 57.5 / 52.0
  for (const std::string& f : {ply, spz, back}) std::remove(f.c_str());
}

TEST_CASE("interop: excellgen's GLB of a capture holds the splats splat-transform's GLB of it holds") {
  const std::string tool = splat_transform();
  if (tool.empty()) return;
  const GaussianScene plant = read(kPlant);
  const std::string ply = scratch("glb_source.ply"), ours = scratch("ours.glb"), theirs = scratch("theirs.glb");
  REQUIRE(io::write_ply_file(plant, ply).ok());
  REQUIRE(io::write_gltf_splats_file(plant, ours).ok());
  convert_with_tool(tool, ply, theirs);
  const GaussianScene a = read(ours), b = read(theirs);
  REQUIRE(a.size() == b.size());
  double worst_position = 0, worst_color = 0;
  for (size_t i = 0; i < a.positions.size(); ++i)
    worst_position = std::max(worst_position, static_cast<double>(std::fabs(a.positions[i] - b.positions[i])));
  for (size_t i = 0; i < a.sh.size(); ++i) worst_color = std::max(worst_color, static_cast<double>(std::fabs(a.sh[i] - b.sh[i])));
  MESSAGE("our GLB vs splat-transform's: positions within " << worst_position << ", SH within " << worst_color);
  CHECK(worst_position < 1e-6);  // the same axes: both turn the capture the same way
  CHECK(worst_color < 1e-6);
  for (const std::string& f : {ply, ours, theirs}) std::remove(f.c_str());
}
