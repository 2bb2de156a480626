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
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#define STB_IMAGE_IMPLEMENTATION
#define STBI_ONLY_PNG
#include <stb/stb_image.h>

#include "support/run_cli.h"
#include "level.h"
#include "support/trained_bundle.h"

namespace {

exg::test::RunResult run_program(const std::string& program, const std::string& args) {
  // Leak checking is off for the child: Mesa's lavapipe keeps allocations reachable
  // only from its own globals, reported as leaks from an unloaded "<unknown module>"
  // (the in-process Vulkan tests pin the driver instead; see vulkan_fixture.h).
  return exg::test::run_command("VK_DRIVER_FILES=${VK_DRIVER_FILES:-/usr/share/vulkan/icd.d/lvp_icd.x86_64.json} "
                                 "ASAN_OPTIONS=${ASAN_OPTIONS:-}:detect_leaks=0 " + program + " " + args);
}

// A fresh folder for one test's level, its buffers and pictures, removed at the
// end (kept with EXG_KEEP_TEST_FILES). Levels name their files relative to their
// own folder and refuse paths outside it, so the bundles a level uses are copied
// in: the suite's bundles may live anywhere (CI hands some in by absolute path).
struct LevelFolder {
  std::string dir;
  explicit LevelFolder(const std::string& tag) {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/exg_" + tag + "_XXXXXX";
    REQUIRE_MESSAGE(::mkdtemp(pattern.data()) != nullptr, pattern);
    dir = pattern;
  }
  ~LevelFolder() {
    std::error_code ignored;
    if (!std::getenv("EXG_KEEP_TEST_FILES")) std::filesystem::remove_all(dir, ignored);
  }
  std::string path(const std::string& name) const { return dir + "/" + name; }
  // Copies `bundle` into the folder; returns the name a level gives it.
  std::string add_bundle(const std::string& bundle) const {
    const std::string name = std::filesystem::path(bundle).filename().string();
    std::error_code error;
    std::filesystem::copy_file(bundle, path(name), std::filesystem::copy_options::overwrite_existing, error);
    REQUIRE_MESSAGE(!error, bundle << ": " << error.message());
    return name;
  }
};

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
std::string walls_level(const std::string& bundle, const std::string& buffer_name, const std::string& buffer_path,
                        const std::string& scale = "0.4, 0.4, 0.4") {
  const float v[8][3] = {{-3, -3, 0.8f}, {0, -3, 0.8f}, {0, 3, 0.8f}, {-3, 3, 0.8f},
                         {0, -3, -0.8f}, {3, -3, -0.8f}, {3, 3, -0.8f}, {0, 3, -0.8f}};
  const uint16_t idx[12] = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
  std::string bytes(reinterpret_cast<const char*>(v), sizeof v);
  bytes.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::ofstream(buffer_path, std::ios::binary) << bytes;
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"name": "walls", "mesh": 0},
              {"name": "boxed", "scale": [)" + scale + R"(],
               "extras": {"excellgen": {"bundle": ")" + bundle + R"(", "seed": 2, "volume": "box"}}}],
    "buffers": [{"uri": ")" + buffer_name + R"(", "byteLength": 120}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 96}, {"buffer": 0, "byteOffset": 96, "byteLength": 24}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3", "min": [-3, -3, -0.8], "max": [3, 3, 0.8]},
                  {"bufferView": 1, "componentType": 5123, "count": 12, "type": "SCALAR"}],
    "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.2, 1.0]}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}]})";
}


// A ground quad (y 0 over [-1, 1]^2 in plan) and a ground-cover band at the
// bundle's own scale over [0, 0.5]^2 of it, 4 cm deep.
std::string ground_cover_level(const std::string& bundle, const std::string& buffer_name, const std::string& buffer_path) {
  const float v[4][3] = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}};
  const uint16_t idx[6] = {0, 2, 1, 0, 3, 2};
  std::string bytes(reinterpret_cast<const char*>(v), sizeof v);
  bytes.append(reinterpret_cast<const char*>(idx), sizeof idx);
  std::ofstream(buffer_path, std::ios::binary) << bytes;
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"name": "ground", "mesh": 0},
              {"name": "cover", "translation": [0.25, 0.5, 0.25], "scale": [0.25, 1, 0.25],
               "extras": {"excellgen": {"bundle": ")" + bundle + R"(", "seed": 3, "scale": "exemplar", "volume": "band",
                                        "ground": "ground", "band_height": 0.04}}}],
    "buffers": [{"uri": ")" + buffer_name + R"(", "byteLength": 60}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1, 0, -1], "max": [1, 0, 1]},
                  {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}]})";
}
}  // namespace

TEST_CASE("sample host: generated splats behind an opaque wall are hidden, in front of one they cover it") {
  const LevelFolder folder("walls");
  const std::string bundle = folder.add_bundle(exg::test::tiny_trained_bundle());
  const std::string level = folder.path("walls.gltf"), buffer = folder.path("walls.bin");
  const std::string shot = folder.path("walls.png"), plain = folder.path("walls_plain.png");
  std::ofstream(level) << walls_level(bundle, "walls.bin", buffer);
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
}

TEST_CASE("sample host: the sample level generates at load, composites, and survives broken volumes") {
  // The level names its bundle relative to its own folder, as level paths must.
  const LevelFolder folder("level");
  const std::string bundle_name = folder.add_bundle(exg::test::tiny_trained_bundle());
  const std::string level = folder.path("level.gltf"), shot = folder.path("level.png"), plain = folder.path("level_plain.png");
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
}

TEST_CASE("sample host: an exemplar-scale ground cover streams its tiles within the budget as the camera walks") {
  const LevelFolder folder("cover");
  const std::string scaled = folder.add_bundle(exg::test::tiny_scaled_bundle());
  const std::string unscaled = folder.add_bundle(exg::test::tiny_trained_bundle());
  REQUIRE(scaled != unscaled);
  const std::string level = folder.path("cover.gltf"), shot = folder.path("cover.png");
  std::ofstream(level) << ground_cover_level(scaled, "cover.bin", folder.path("cover.bin"));
  const std::string common = "--level " + level + " --screenshot " + shot + " --width 160 --height 90 --threads 2 ";
  const uint64_t budget = 700000;  // the tiny bundle's tiles here hold about 330k splats
  exg::test::RunResult r =
      run_program(EXG_SAMPLE_HOST_PATH, common + "--stream-splats " + std::to_string(budget) +
                                                  " --stream-radius 0.25 --walk 3 --walk-metres 0.4");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  MESSAGE(r.out);
  const double splats = field(r.out, "volume cover: splats", "splats"), tiles = field(r.out, "volume cover: splats", "tiles");
  CHECK(splats > 0);
  CHECK(splats <= double(budget));
  CHECK(tiles >= 1);
  CHECK(field(r.out, "stream cover:", "generated") >= tiles);
  CHECK(r.out.find("not drawn") == std::string::npos);
  // Every step within the budget; the walk's summary line.
  for (size_t at = r.out.find("walk 1/3"); at != std::string::npos; at = r.out.find("\nwalk ", at + 1)) {
    const std::string line = r.out.substr(at, r.out.find('\n', at + 1) - at);
    const size_t held = line.find(" tiles, ");
    if (held == std::string::npos) continue;
    CHECK_MESSAGE(std::stod(line.substr(held + 8)) <= double(budget), line);
  }
  CHECK(field(r.out, "walk: 3 steps,", "most resident") <= double(budget));
  // The walk leaves the first tiles behind (released) and streams new ones in.
  CHECK(field(r.out, "walk: 3 steps,", "steps,") >= 1);
  CHECK(r.out.find("evicted 0, held") != std::string::npos);
  CHECK(r.out.find("evicted 1, held") != std::string::npos);
  CHECK(read_png(shot).width == 160);
  // The same tiles, one thread or two: the same picture.
  const std::vector<uint8_t> two = read_png(shot).rgb;
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + shot + " --width 160 --height 90 --threads 1 " +
                                            "--stream-radius 0.25 --stream-splats " + std::to_string(budget));
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(read_png(shot).rgb == two);

  // A brush edit of the streamed volume: a sphere of radius 3 cells removed at lattice cell (5, 0, 5), a
  // cell added above the band; the changed tiles regenerate, the saved level loads back to the same picture.
  // Independently: the band's lattice cells there are y 0 and 1 (4 cm over the ground at y 0, 2.5 cm cells).
  size_t in_sphere = 0;
  for (int dz = -3; dz <= 3; ++dz)
    for (int dy = -3; dy <= 3; ++dy)
      for (int dx = -3; dx <= 3; ++dx) in_sphere += dx * dx + dy * dy + dz * dz <= 9 && dy >= 0 && dy <= 1;
  const std::string edited = folder.path("cover_edited.gltf"), edited_shot = folder.path("cover_edited.png");
  const std::string stream = " --width 160 --height 90 --threads 2 --stream-radius 0.25 --stream-splats " + std::to_string(budget);
  // Through a cache: the reload below then reads the tiles the edit regenerated (a tile the edit left
  // stale would be keyed by its new dependencies, miss, and come out fresh: another picture).
  const std::string cache = " --cache " + folder.path("cache");
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --screenshot " + shot + stream + cache +
                                            " --edit cover:remove:5,0,5:3 --edit cover:add:5,6,5:0 --save-level " + edited);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK_MESSAGE(r.out.find("edit cover: +0 -" + std::to_string(in_sphere) + " cells") != std::string::npos, r.out);
  CHECK_MESSAGE(r.out.find("edit cover: +1 -0 cells") != std::string::npos, r.out);
  CHECK(field(r.out, "edit cover: +0", "now),") >= 1);  // tiles changed
  const std::vector<uint8_t> with_edit = read_png(shot).rgb;
  CHECK(with_edit != two);
  level::Level saved;
  std::string error;
  REQUIRE_MESSAGE(level::load_level(edited, saved, error), error);
  REQUIRE(saved.volumes.size() == 1);
  CHECK(saved.volumes[0].lattice_removed.size() == 3 * in_sphere);
  CHECK(saved.volumes[0].lattice_added == std::vector<int32_t>{5, 6, 5});
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + edited + " --screenshot " + edited_shot + stream + cache);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(read_png(edited_shot).rgb == with_edit);
  // The window's brush on the streamed volume (scripted input under Xvfb): a right click at the view's
  // centre removes the cells around the one under it; Ctrl+S saves them as the level's net edits.
  if (std::system("command -v xvfb-run > /dev/null 2>&1") == 0) {
    const std::string window_saved = folder.path("cover_window.gltf");
    r = run_program("EXG_HOST_FRAMES=8 EXG_HOST_INPUT='1:brush 3:right@640,360 6:save' xvfb-run -a -s '-screen 0 1280x720x24'",
                    std::string(EXG_SAMPLE_HOST_PATH) + " --level " + level + " --threads 2 --stream-radius 0.25 --save-level " +
                        window_saved);
    CHECK_MESSAGE(r.exit_code == 0, r.out);
    const double removed = field(r.out, "brush:", "brush:");
    CHECK_MESSAGE(removed > 0, r.out);
    level::Level from_window;
    REQUIRE_MESSAGE(level::load_level(window_saved, from_window, error), error);
    REQUIRE(from_window.volumes.size() == 1);
    CHECK(double(from_window.volumes[0].lattice_removed.size()) == 3 * removed);
    CHECK(from_window.volumes[0].lattice_added.empty());
    r = run_program("EXG_HOST_FRAMES=2 EXG_HOST_INPUT='1:paint' xvfb-run -a -s '-screen 0 1280x720x24'",
                    std::string(EXG_SAMPLE_HOST_PATH) + " --level " + level + " --no-generate");
    CHECK(r.exit_code != 0);
    CHECK_MESSAGE(r.out.find("EXG_HOST_INPUT: \"1:paint\"") != std::string::npos, r.out);
  }
  // Edits of a streamed volume need its tiles: without a picture they are refused by name.
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --edit cover:add:1,1,1");
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("is at the exemplar's scale: its edits need --screenshot") != std::string::npos);

  // A bundle without a physical scale: the volume fails by name, the level still loads.
  std::ofstream(level) << ground_cover_level(unscaled, "cover.bin", folder.path("cover.bin"));
  r = run_program(EXG_SAMPLE_HOST_PATH, common);
  CHECK_MESSAGE(r.exit_code == 0, r.out);
  CHECK_MESSAGE(r.out.find("volume cover: failed: \"scale\": \"exemplar\" needs a bundle that records its physical scale") !=
                    std::string::npos,
                r.out);
  // Bad streaming options are refused by name.
  for (const char* bad : {"--stream-splats 0", "--stream-radius -1", "--stream-radius nan", "--walk 0", "--walk-metres 0",
                          "--tiles-per-step 100001"}) {
    r = run_program(EXG_SAMPLE_HOST_PATH, common + bad);
    CHECK_MESSAGE(r.exit_code == 2, bad);
    const std::string option = std::string(bad).substr(0, std::string(bad).find(' '));
    CHECK_MESSAGE(r.out.find("sample_host: " + option + " needs") != std::string::npos, r.out);
  }
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + level + " --walk 2");
  CHECK(r.exit_code == 2);
  CHECK(r.out.find("--walk needs --screenshot") != std::string::npos);
}

TEST_CASE("sample host: a brush edit removes exactly its cells, regenerates the volume, and the saved level loads back to the same picture") {
  const LevelFolder folder("edit");
  const std::string bundle = folder.add_bundle(exg::test::tiny_trained_bundle());
  const std::string path = folder.path("edit.gltf"), edited = folder.path("edit_saved.gltf");
  const std::string shot = folder.path("edit.png"), reloaded = folder.path("edit_reloaded.png"), plain = folder.path("edit_plain.png");
  // A bar along x through the grid's middle: its cells have centres in [-1, 1] x [-0.25, 0.25]^2 of the
  // canonical cube, i.e. x 0..15, y and z 6..9 (256 cells).
  std::ofstream(path) << walls_level(bundle, "edit.bin", folder.path("edit.bin"), "0.4, 0.1, 0.1");
  auto in_bar = [](int x, int y, int z) { return x >= 0 && x < 16 && y >= 6 && y <= 9 && z >= 6 && z <= 9; };
  auto in_sphere = [](int x, int y, int z) { return (x - 8) * (x - 8) + (y - 8) * (y - 8) + (z - 8) * (z - 8) <= 4; };
  size_t removed = 0;
  for (int z = 0; z < 16; ++z)
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) removed += in_bar(x, y, z) && in_sphere(x, y, z);
  const size_t kept = 256 - removed + 1;  // the second stroke adds the centre back
  const std::string common = " --width 160 --height 120 --camera 0,0,3 --threads 2 --screenshot ";
  exg::test::RunResult r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + path + common + shot +
                                                                 " --edit boxed:remove:8,8,8:2 --edit boxed:add:8,8,8:0 --save-level " + edited);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  MESSAGE(r.out);
  CHECK(r.out.find("volume boxed: splats") != std::string::npos);
  CHECK(r.out.find("cells 256,") != std::string::npos);
  CHECK(r.out.find("edit boxed: +1 -" + std::to_string(removed) + " cells (" + std::to_string(kept) + " now), regenerated in ") !=
        std::string::npos);
  CHECK(r.out.find("saved: " + edited) != std::string::npos);
  // The saved level holds the edited cells: the bar less the sphere, with the sphere's centre.
  level::Level saved;
  std::string error;
  REQUIRE_MESSAGE(level::load_level(edited, saved, error), error);
  REQUIRE(saved.volumes.size() == 1);
  const level::Volume& v = saved.volumes[0];
  REQUIRE(v.has_cells);
  REQUIRE(v.cells.size() == 3 * kept);
  size_t wrong = 0;
  for (size_t i = 0; i < v.cells.size(); i += 3) {
    const int x = int(v.cells[i]), y = int(v.cells[i + 1]), z = int(v.cells[i + 2]);
    wrong += !in_bar(x, y, z) || (in_sphere(x, y, z) && !(x == 8 && y == 8 && z == 8));
  }
  CHECK(wrong == 0);
  // Loaded back, it generates the same splats: the same picture; without the edit it differs.
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + edited + common + reloaded);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(read_png(reloaded).rgb == read_png(shot).rgb);
  r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + path + common + plain);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(read_png(plain).rgb != read_png(shot).rgb);
  // Bad strokes are refused by name.
  const std::pair<const char*, const char*> bad[] = {
      {"nobody:add:1,1,1", "no volume named \"nobody\""}, {"boxed:paint:1,1,1", "\"add\" or \"remove\""},
      {"boxed:add:1,1", "x,y,z"}, {"boxed:add:1,1,1:99", "radius"}, {"boxed", "NAME:add|remove"},
      {"boxed:remove:8,8,8:40", "last cell"}};
  for (const auto& [edit, says] : bad) {
    r = run_program(EXG_SAMPLE_HOST_PATH, "--level " + path + " --no-generate --edit " + edit);
    CHECK_MESSAGE(r.exit_code == 2, edit);
    CHECK_MESSAGE(r.out.find(says) != std::string::npos, r.out);
  }
}
