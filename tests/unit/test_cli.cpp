// The command-line tool's contract: `name: value` lines and exit code 1 on errors.
#include <doctest/doctest.h>

#include "io/scene_io.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "support/run_cli.h"
#include "support/trained_bundle.h"
#include "util/file.h"

namespace {

using exg::test::RunResult;
RunResult run(const std::string& args) { return exg::test::run_cli(args); }

const std::string kPlant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";

}  // namespace

TEST_CASE("cli: info prints splats and sh_degree") {
  const RunResult r = run("info " + kPlant);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("sh_degree: 0\n") != std::string::npos);
  CHECK(r.out.find("axes: rdf") != std::string::npos);
}

TEST_CASE("cli: info reads a PLY whose opacities are +-inf (as splat-transform writes alpha 0) and counts them") {
  exg::GaussianScene scene;
  REQUIRE(exg::io::read_scene_file(kPlant, scene).ok());
  for (float& o : scene.opacity_logits) o = 0.5f;  // none saturated (the capture has 199 at alpha 0 itself)
  for (size_t i = 0; i < 145; ++i) scene.opacity_logits[i * 7] = -INFINITY;
  scene.opacity_logits[3] = INFINITY;
  const std::string path = "/tmp/exg_test_inf_opacity.ply";
  REQUIRE(exg::io::write_ply_file(scene, path).ok());
  const RunResult r = run("info " + path);
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("splats: 113648\n") != std::string::npos);
  CHECK(r.out.find("opacity_saturated: 145 at alpha 0, 1 at alpha 1") != std::string::npos);
  std::remove(path.c_str());
}

TEST_CASE("cli: bad files and options exit with code 1 and a message") {
  const std::string tmp = "/tmp/exg_cli_test_trunc.ply";
  {
    std::ofstream f(tmp, std::ios::binary);
    f << "ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\n";
  }
  RunResult r = run("info " + tmp);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find(tmp) != std::string::npos);
  CHECK(r.out.find("end_header") != std::string::npos);
  r = run("info /nonexistent.splat");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent.splat") != std::string::npos);
  r = run("render " + kPlant + " --out /tmp/x.png --view 99");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--view") != std::string::npos);
  r = run("render " + kPlant + " --bogus 1");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("unknown option --bogus") != std::string::npos);
  r = run("frobnicate");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("unknown command 'frobnicate'") != std::string::npos);
  std::remove(tmp.c_str());
}

TEST_CASE("cli: an untrained bundle bakes, loads and is refused for generation with its own message") {
  const std::string bundle = "/tmp/exg_cli_test_untrained.exgb";
  RunResult r = run("bake " + kPlant + " --out " + bundle + " --iterations 0 --threads 2");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("trained: no") != std::string::npos);
  r = run("info " + bundle);
  CHECK(r.exit_code == 0);
  CHECK(r.out.find("trained: no") != std::string::npos);
  CHECK(r.out.find("voxels_64: ") != std::string::npos);
  r = run("eval " + bundle + " --volume exemplar");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("no trained GCA weights") != std::string::npos);
  r = run("eval " + bundle + " --volume sphere");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("no trained GCA weights") != std::string::npos);  // refused before the volume is read
  r = run("generate " + exg::test::tiny_trained_bundle() + " --volume sphere --out /tmp/exg_cli_never.ply");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--volume must be exemplar, box:") != std::string::npos);
  r = run("bake " + kPlant + " --out " + bundle + " --preset huge");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("unknown training preset 'huge'") != std::string::npos);
  r = run("bake " + kPlant + " --out " + bundle + " --drop-clusters 0,1,2,3,4,5,6,7,8,9 --iterations 0");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("the selection keeps no Gaussian") != std::string::npos);
  std::remove(bundle.c_str());
}

TEST_CASE("cli: eval names a bad volume; a trained bundle generates inside the conditioning") {
  const std::string bundle = "/tmp/exg_cli_test_tiny.exgb";
  RunResult r = run("bake " + kPlant + " --out " + bundle + " --preset tiny --threads 2");
  REQUIRE(r.exit_code == 0);
  CHECK(r.out.find("iteration 60/60") != std::string::npos);
  r = run("eval " + bundle + " --volume box:-0.5,-0.5,-0.5,0.5,0.5 --seeds 1");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("needs 6 numbers") != std::string::npos);
  r = run("eval " + bundle + " --volume mesh:/nonexistent.glb --seeds 1");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent.glb") != std::string::npos);
  r = run("eval " + bundle + " --volume box:-0.3,-0.3,-0.3,0.3,0.3,0.3 --seeds 1,2 --threads 2 --fast");
  REQUIRE(r.exit_code == 0);
  for (const char* line : {"coverage: ", "spill: ", "iou_seeds: ", "feature_mean_distance: ", "ms: ", "coherence: ", "completeness: "})
    CHECK(r.out.find(line) != std::string::npos);
  const size_t at = r.out.find("spill: ");
  REQUIRE(at != std::string::npos);
  CHECK(std::stod(r.out.substr(at + 7)) <= 0.05);
  // The exemplar volume adds structure against chance, for the result and for GCA alone.
  r = run("eval " + bundle + " --volume exemplar --seeds 1 --threads 2 --fast");
  REQUIRE(r.exit_code == 0);
  auto value = [&](const std::string& name) {
    const size_t k = r.out.find("\n" + name + ": ");
    REQUIRE_MESSAGE(k != std::string::npos, name);
    return std::stod(r.out.substr(k + name.size() + 3));
  };
  CHECK(value("feature_cov_distance") > 0.0);  // a result's feature covariance is never the exemplar's to the bit
  for (const std::string prefix : {"", "gca_"}) {
    for (const char* name : {"chamfer_result_to_exemplar", "chamfer_result_to_exemplar_random_fill",
                             "chamfer_exemplar_to_result", "chamfer_exemplar_to_result_random_fill"}) {
      CHECK(value(prefix + name) >= 0.0);
      CHECK(value(prefix + name) < 64.0);
    }
    CHECK(value(prefix + "layout_error") > 0.0);
    CHECK(value(prefix + "height_profile_tv") >= 0.0);
    CHECK(value(prefix + "height_profile_tv") <= 1.0);
    CHECK(value(prefix + "coarse_psnr") > 5.0);
    CHECK(value(prefix + "coarse_psnr_random_fill") > 5.0);
  }
  // generate: the whole pipeline to a PLY that reads back, with per-stage stats.
  const std::string ply = "/tmp/exg_cli_test_generated.ply";
  r = run("generate " + bundle + " --volume box:-0.5,-0.5,-0.5,0.5,0.5,0.5 --seed 3 --out " + ply + " --stats --fast --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  for (const char* line : {"gca_ms: ", "patch_ms: ", "assemble_ms: ", "total_ms: ", "voxels: ", "splats: "})
    CHECK(r.out.find(line) != std::string::npos);
  exg::GaussianScene scene;
  REQUIRE(exg::io::read_scene_file(ply, scene).ok());
  const size_t sp = r.out.find("\nsplats: ");
  REQUIRE(sp != std::string::npos);
  CHECK(scene.size() == std::stoul(r.out.substr(sp + 9)));
  r = run("generate " + bundle + " --volume box:-0.5,-0.5,-0.5,0.5,0.5,0.5 --out " + ply + " --budget-mb 1");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("memory budget") != std::string::npos);
  r = run("generate " + bundle + " --out " + ply + " --exact --fast");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--exact and --fast exclude each other") != std::string::npos);
  std::remove(ply.c_str());
  for (const char* suffix : {"", ".ckpt", ".loss.csv", ".loss.png"}) std::remove((bundle + suffix).c_str());
}

// The value of a `name: value` line of the CLI's output ("" when missing).
std::string line_value(const std::string& out, const std::string& name) {
  const size_t at = out.find(name + ": ");
  if (at == std::string::npos) return "";
  const size_t from = at + name.size() + 2;
  return out.substr(from, out.find('\n', from) - from);
}

TEST_CASE("cli: scene and exemplar-box volumes: a capture's own occupancy is its bundle's exemplar volume") {
  const std::string& bundle = exg::test::tiny_trained_bundle();  // baked from the whole plant, no selection
  RunResult own = run("generate " + bundle + " --volume exemplar --seed 2 --fast --threads 2 --stats --out /tmp/exg_cli_scene_a.ply");
  REQUIRE(own.exit_code == 0);
  RunResult scene = run("generate " + bundle + " --volume scene:" + kPlant +
                        " --seed 2 --fast --threads 2 --stats --out /tmp/exg_cli_scene_b.ply");
  REQUIRE_MESSAGE(scene.exit_code == 0, scene.out);
  CHECK(line_value(scene.out, "conditioning_cells") == line_value(own.out, "conditioning_cells"));
  CHECK(!line_value(own.out, "voxel_digest").empty());
  CHECK(line_value(scene.out, "voxel_digest") == line_value(own.out, "voxel_digest"));
  // Another shape: the low-poly tree's mesh is not a splat scene; a missing file is named.
  RunResult bad = run("generate " + bundle + " --volume scene:/nonexistent.ply --seed 1 --out /tmp/exg_cli_scene_c.ply");
  CHECK(bad.exit_code == 1);
  CHECK(bad.out.find("/nonexistent.ply") != std::string::npos);
  // A part of the exemplar: its lower half holds fewer cells; a box missing it is refused by name.
  RunResult half = run("generate " + bundle + " --volume exemplar-box:-1,-1,-1,1,0,1 --seed 2 --fast --threads 2 --stats "
                       "--out /tmp/exg_cli_scene_d.ply");
  REQUIRE_MESSAGE(half.exit_code == 0, half.out);
  const long all = std::stol(line_value(own.out, "conditioning_cells")), part = std::stol(line_value(half.out, "conditioning_cells"));
  CHECK(part > 0);
  CHECK(part < all);
  bad = run("generate " + bundle + " --volume exemplar-box:0.88,0.88,0.88,1,1,1 --seed 1 --out /tmp/exg_cli_scene_e.ply");
  CHECK(bad.exit_code == 1);
  CHECK(bad.out.find("holds none of the exemplar's") != std::string::npos);
  bad = run("generate " + bundle + " --volume exemplar-box:0,0,0 --seed 1 --out /tmp/exg_cli_scene_e.ply");
  CHECK(bad.exit_code == 1);
  CHECK(bad.out.find("exemplar-box:x0,y0,z0,x1,y1,z1 needs 6 numbers") != std::string::npos);
  for (const char* f : {"a", "b", "d"}) std::remove((std::string("/tmp/exg_cli_scene_") + f + ".ply").c_str());
}

TEST_CASE("cli: source balance and several-file renders name bad options; several files render side by side") {
  const std::string bundle = exg::test::tiny_trained_bundle();
  RunResult r = run("generate " + bundle + " --volume exemplar --out /tmp/exg_cli_sb.ply --source-balance -1");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--source-balance must be in [0, 1000]") != std::string::npos);
  r = run("eval " + bundle + " --volume exemplar --source-balance abc");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--source-balance") != std::string::npos);
  // Plain nearest-neighbour sources (0) and the default balancing copy different exemplar voxels.
  r = run("generate " + bundle + " --volume box:-0.3,-0.3,-0.3,0.3,0.3,0.3 --fast --out /tmp/exg_cli_sb_default.ply");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  r = run("generate " + bundle + " --volume box:-0.3,-0.3,-0.3,0.3,0.3,0.3 --fast --out /tmp/exg_cli_sb.ply --source-balance 0");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  std::vector<uint8_t> plain_bytes, balanced_bytes;
  REQUIRE(exg::read_file_bytes("/tmp/exg_cli_sb.ply", plain_bytes).ok());
  REQUIRE(exg::read_file_bytes("/tmp/exg_cli_sb_default.ply", balanced_bytes).ok());
  CHECK(plain_bytes.size() > 1000);
  CHECK(plain_bytes != balanced_bytes);
  std::remove("/tmp/exg_cli_sb_default.ply");
  r = run("render " + kPlant + " /tmp/exg_cli_sb.ply --out /tmp/exg_cli_sb.png --width 40 --height 30 --backend vulkan");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("several FILEs render with --backend cpu") != std::string::npos);
  r = run("render " + kPlant + " /nonexistent.ply --out /tmp/exg_cli_sb.png --width 40 --height 30");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent.ply") != std::string::npos);
  r = run("render " + kPlant + " /tmp/exg_cli_sb.ply " + kPlant + " --out /tmp/exg_cli_sb.png --width 40 --height 30");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("3 scenes side by side") != std::string::npos);
  std::vector<uint8_t> png;
  REQUIRE(exg::read_file_bytes("/tmp/exg_cli_sb.png", png).ok());
  REQUIRE(png.size() > 24);
  const uint32_t width = (uint32_t{png[16]} << 24) | (uint32_t{png[17]} << 16) | (uint32_t{png[18]} << 8) | png[19];
  CHECK(width == 120);  // the IHDR width: three 40-pixel tiles
  std::remove("/tmp/exg_cli_sb.ply");
  std::remove("/tmp/exg_cli_sb.png");
}
