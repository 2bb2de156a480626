// The sample host end to end: the sample level (plus three broken volumes)
// loads headless; every good volume produces splats inside its placed volume;
// every broken one is reported by name and the rest still loads; the screenshot
// differs from the --no-generate one.
#include <doctest/doctest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "support/run_cli.h"
#include "support/trained_bundle.h"

namespace {

exg::test::RunResult run_program(const std::string& program, const std::string& args) {
  // Leak checking is off for the child: Mesa's lavapipe keeps allocations reachable
  // only from its own globals, reported as leaks from an unloaded "<unknown module>"
  // (the in-process Vulkan tests pin the driver instead; see vulkan_fixture.h).
  return exg::test::run_command("VK_DRIVER_FILES=${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json} "
                                 "ASAN_OPTIONS=${ASAN_OPTIONS:-}:detect_leaks=0 " + program + " " + args);
}

std::vector<char> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<char>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

// The value after "key " in the line that starts with `prefix`, or -1.
double field(const std::string& out, const std::string& prefix, const std::string& key) {
  const size_t at = out.find(prefix);
  if (at == std::string::npos) return -1;
  const size_t eol = out.find('\n', at);
  const std::string line = out.substr(at, eol - at);
  const size_t k = line.find(key + " ");
  return k == std::string::npos ? -1 : std::stod(line.substr(k + key.size() + 1));
}

}  // namespace

TEST_CASE("sample host: the sample level generates at load, composites, and survives broken volumes") {
  // The level names its bundle relative to its own folder (/tmp), as level paths must.
  const std::string& bundle = exg::test::tiny_trained_bundle();
  REQUIRE(bundle.rfind("/tmp/", 0) == 0);
  const std::string bundle_name = bundle.substr(5);
  const std::string level = "/tmp/exg_test_level.gltf", shot = "/tmp/exg_test_level.png", plain = "/tmp/exg_test_level_plain.png";
  exg::test::RunResult r = run_program(EXG_MAKE_LEVEL_PATH, "--terrain " + std::string(EXG_SHARED_DATA) +
                                                                "/meshes/terrain.glb --bundle " +
                                                                bundle_name + " --out " + level + " --bad-volumes");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + shot + " --width 320 --height 180 --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  MESSAGE(r.out);
  for (const char* name : {"shrub_box", "hedge_long", "bush_sphere", "tall_cone", "small_box"}) {
    const std::string prefix = std::string("volume ") + name + ": splats";
    CHECK_MESSAGE(field(r.out, prefix, "splats") > 0, name);
    CHECK_MESSAGE(field(r.out, prefix, "inside") >= 0.95, name);
  }
  CHECK(r.out.find("volume bad_missing_bundle: skipped: bundle \"missing.exgb\": no such file") != std::string::npos);
  CHECK(r.out.find("volume bad_degenerate_mesh: failed: conditioning: invalid argument (exg_conditioning_from_mesh: all 1 triangles of the mesh are degenerate") != std::string::npos);
  CHECK(r.out.find("volume bad_too_large: failed: the volume is too large for the grid") != std::string::npos);
  CHECK(r.out.find("load_ms: ") != std::string::npos);
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + plain + " --width 320 --height 180 --no-generate");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  const std::vector<char> a = file_bytes(shot), b = file_bytes(plain);
  REQUIRE(a.size() > 1000);
  REQUIRE(b.size() > 1000);
  CHECK(a != b);
  // Interactive mode, two frames in a virtual X display (where xvfb-run exists).
  if (std::system("command -v xvfb-run > /dev/null 2>&1") == 0) {
    r = run_program("EXG_HOST_FRAMES=2 xvfb-run -a -s '-screen 0 1280x720x24'",
                    std::string(EXG_SAMPLE_HOST_PATH) + " --level " + level + " --no-generate");
    CHECK_MESSAGE(r.exit_code == 0, r.out);
    CHECK(r.out.find("window: 2 frames") != std::string::npos);
  } else {
    MESSAGE("xvfb-run not installed: the window smoke test is skipped");
  }
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level /nonexistent/level.gltf --screenshot " + plain);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent/level.gltf") != std::string::npos);
  for (const std::string& f : {level, shot, plain}) std::remove(f.c_str());
}
