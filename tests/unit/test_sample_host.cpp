// The sample host end to end: the sample level (plus three broken volumes)
// loads headless; every good volume produces splats; every broken one is
// reported by name and the rest still loads; and compositing is checked from
// pixels: generated splats behind an opaque wall are hidden by it, splats in
// front of a wall cover it.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>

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

// The value after "key " in the line that starts with `prefix`, or -1.
double field(const std::string& out, const std::string& prefix, const std::string& key) {
  const size_t at = out.find(prefix);
  if (at == std::string::npos) return -1;
  const size_t eol = out.find('\n', at);
  const std::string line = out.substr(at, eol - at);
  const size_t k = line.find(key + " ");
  return k == std::string::npos ? -1 : std::stod(line.substr(k + key.size() + 1));
}

struct Picture {
  int width = 0, height = 0;
  std::vector<uint8_t> rgb;
  const uint8_t* at(int x, int y) const { return &rgb[3 * (static_cast<size_t>(y) * width + x)]; }
};

Picture read_png(const std::string& path) {
  Picture p;
  int channels = 0;
  unsigned char* d = stbi_load(path.c_str(), &p.width, &p.height, &channels, 3);
  REQUIRE_MESSAGE(d != nullptr, path);
  p.rgb.assign(d, d + 3 * static_cast<size_t>(p.width) * p.height);
  stbi_image_free(d);
  return p;
}

// Pixels of columns [x0, x1) whose colour differs between two pictures of one size.
size_t differing(const Picture& a, const Picture& b, int x0, int x1) {
  size_t n = 0;
  for (int y = 0; y < a.height; ++y)
    for (int x = x0; x < x1; ++x) n += std::memcmp(a.at(x, y), b.at(x, y), 3) != 0;
  return n;
}

// One box volume at the origin (half size 0.4) between two opaque walls seen
// from +z: a wall in front of it over x < 0 (z = 0.8) and one behind it over
// x > 0 (z = -0.8), both wider and taller than the view.
std::string walls_level(const std::string& bundle, const std::string& buffer_name, const std::string& buffer_path) {
  const float v[8][3] = {{-3, -3, 0.8f}, {0, -3, 0.8f}, {0, 3, 0.8f}, {-3, 3, 0.8f},
                         {0, -3, -0.8f}, {3, -3, -0.8f}, {3, 3, -0.8f}, {0, 3, -0.8f}};
  const uint16_t idx[12] = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
  std::string bytes(reinterpret_cast<const char*>(v), sizeof v);
  bytes.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::ofstream(buffer_path, std::ios::binary) << bytes;
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"name": "walls", "mesh": 0},
              {"name": "boxed", "scale": [0.4, 0.4, 0.4],
               "extras": {"excellgen": {"bundle": ")" + bundle + R"(", "seed": 2, "volume": "box"}}}],
    "buffers": [{"uri": ")" + buffer_name + R"(", "byteLength": 120}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96}, {"buffer": 0, "byteOffset": 96, "byteLength": 24}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-3, -3, -0.8], "max": [3, 3, 0.8]},
                  {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.2, 1.0]}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}]})";
}

}  // namespace

TEST_CASE("sample host: generated splats behind an opaque wall are hidden, in front of one they cover it") {
  const std::string& bundle = exg::test::tiny_trained_bundle();
  REQUIRE(bundle.rfind("/tmp/", 0) == 0);
  const std::string level = "/tmp/exg_test_walls.gltf", buffer = "/tmp/exg_test_walls.bin";
  const std::string shot = "/tmp/exg_test_walls.png", plain = "/tmp/exg_test_walls_plain.png";
  std::ofstream(level) << walls_level(bundle.substr(5), "exg_test_walls.bin", buffer);
  const std::string common = "--level " + level + " --width 160 --height 120 --camera 0,0,3 --threads 2 --screenshot ";
  exg::test::RunResult r = run_program(EXG_SAMPLE_HOST_PATH, common + shot);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  REQUIRE(field(r.out, "volume boxed: splats", "splats") > 0);
  r = run_program(EXG_SAMPLE_HOST_PATH, common + plain + " --no-generate");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  const Picture a = read_png(shot), b = read_png(plain);
  REQUIRE(a.width == 160);
  REQUIRE(b.width == a.width);
  REQUIRE(b.height == a.height);
  // The camera looks down -z from x = 0: the front wall's edge is the middle
  // column. Left of it (a few columns of margin for the edge's rasterisation)
  // the wall hides every splat: the picture is the plain one. Right of it the
  // splats stand in front of the back wall: many pixels change.
  const int mid = a.width / 2, margin = 3;
  const size_t hidden = differing(a, b, 0, mid - margin), shown = differing(a, b, mid + margin, a.width);
  MESSAGE("pixels changed by the splats: " << hidden << " behind the front wall, " << shown << " in front of the back wall");
  CHECK(hidden == 0);
  CHECK(shown > static_cast<size_t>(a.height * (a.width / 2 - margin)) / 50);  // 2% of the half
  if (!std::getenv("EXG_KEEP_TEST_FILES"))
    for (const std::string& f : {level, buffer, shot, plain}) std::remove(f.c_str());
}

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
  }
  CHECK(r.out.find("volume bad_missing_bundle: skipped: bundle \"missing.exgb\": no such file") != std::string::npos);
  CHECK(r.out.find("volume bad_degenerate_mesh: failed: conditioning: invalid argument (exg_conditioning_from_mesh: all 1 triangles of the mesh are degenerate") != std::string::npos);
  CHECK(r.out.find("volume bad_too_large: failed: the volume is too large for the grid") != std::string::npos);
  CHECK(r.out.find("load_ms: ") != std::string::npos);
  CHECK(r.out.find("detail: lod_pixels 1, budget 0: sets drawn") != std::string::npos);
  CHECK(read_png(shot).width == 320);
  // The detail options: a budget and several frames work; bad values are refused by name.
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + shot +
                                            " --width 160 --height 90 --threads 2 --no-generate --frames 2 --splat-budget 1000 --lod-pixels 2");
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("median of 2 frames") != std::string::npos);
  for (const char* bad : {"--lod-pixels -1", "--lod-pixels nan", "--lod-pixels 1x", "--frames 0", "--frames 1001",
                          "--splat-budget -5", "--splat-budget 4294967296"}) {
    r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + shot + " " + bad);
    CHECK_MESSAGE(r.exit_code == 2, bad);
    const std::string option = std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK_MESSAGE(r.out.find("sample_host: " + option + " needs") != std::string::npos, r.out);
  }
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
