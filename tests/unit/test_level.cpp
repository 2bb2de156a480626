// The sample host's level loader: regressions found by fuzz_level, the
// node-graph rules (a node reached twice is reported, not expanded again), and
// levels from untrusted sources: paths held to the level root, sizes capped,
// every refusal naming its node and the reason while the rest loads.
#include <doctest/doctest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "level.h"

namespace {

bool load_json(const std::string& json, const std::string& folder, level::Level& lvl, std::string& error,
               const level::LoadLimits& limits = level::LoadLimits()) {
  return level::load_level_memory(reinterpret_cast<const uint8_t*>(json.data()), json.size(), folder, lvl, error, limits);
}

// A scratch tree: ROOT/levels/ holds the level's files, ROOT/ one more.
struct Tree {
  std::string root;
  Tree() {
    char tmpl[] = "/tmp/exg_level_XXXXXX";
    REQUIRE(::mkdtemp(tmpl) != nullptr);
    root = tmpl;
    REQUIRE(::mkdir((root + "/levels").c_str(), 0755) == 0);
    REQUIRE(::mkdir((root + "/levels/dir.exgb").c_str(), 0755) == 0);
    write(root + "/levels/ok.exgb", "bundle bytes");
    write(root + "/above.exgb", "bundle bytes");
    write(root + "/levels/buffer.bin", std::string(36, '\0'));
    write(root + "/above.bin", std::string(36, '\0'));
    REQUIRE(::symlink("/etc/hostname", (root + "/levels/escape.exgb").c_str()) == 0);
    REQUIRE(::symlink("/dev/null", (root + "/levels/device.exgb").c_str()) == 0);
    REQUIRE(::symlink("ok.exgb", (root + "/levels/alias.exgb").c_str()) == 0);
  }
  ~Tree() { std::system(("rm -rf '" + root + "'").c_str()); }
  static void write(const std::string& path, const std::string& bytes) {
    std::ofstream(path, std::ios::binary) << bytes;
  }
  std::string levels() const { return root + "/levels/"; }
};

std::string volume_node(const std::string& name, const std::string& bundle) {
  return R"({"name": ")" + name + R"(", "extras": {"excellgen": {"bundle": ")" + bundle + R"("}}})";
}

std::string level_of(const std::vector<std::string>& nodes) {
  std::string list, roots;
  for (size_t i = 0; i < nodes.size(); ++i) {
    list += (i ? ", " : "") + nodes[i];
    roots += (i ? ", " : "") + std::to_string(i);
  }
  return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [)" + roots + R"(]}], "nodes": [)" + list + "]}";
}

bool warned(const level::Level& lvl, const std::string& text) {
  for (const std::string& w : lvl.warnings)
    if (w.find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("level: a node graph with a cycle loads in bounded time and reports the repeat (fuzz_level finding)") {
  // tests/fuzz/regressions/level/cyclic_children.gltf: node 1 lists itself and node 0 as children.
  const std::string bytes =
    "{\042asset\042: {\042version\042: \0422.0\042}, \042scene\042: 0, \042scenes\042: [{\042nodes\042: ["
    "0, 1]}],\012 \042nodes\042: [{\042name\042: \042shrub\042, \042translation\042: [1, 0, 2], \042sca`e"
    "\042: [0.5, 0.3, 0.5],\012            \042extras\042: {\042excellgen\042: {\042bundle\042: \042ok"
    ".exgb\042, \042seed\042: 3, \042volume\042: \042box\042}}},\012           {\042nam%\042: \042group\042"
    ", \042children\042: [20, 0, 1],\012            \042extras\042: {\042excellgen\042: {\042bundle\042: "
    "\042/abs/plant.exgb\042, \042volume\042: \042box\042}}}]} ";
  Tree tree;
  level::Level lvl;
  std::string error;
  REQUIRE(load_json(bytes, tree.levels(), lvl, error));
  REQUIRE(lvl.volumes.size() == 1);
  CHECK(lvl.volumes[0].name == "shrub");
  CHECK(warned(lvl, "reached twice"));
  CHECK(warned(lvl, "volume node 1: skipped: bundle \"/abs/plant.exgb\": absolute paths are refused"));
}

TEST_CASE("level: a seed out of range or not whole is refused by name (fuzz_level finding: 1e26)") {
  // tests/fuzz/regressions/level/seed_out_of_range.gltf holds the fuzzer's input.
  Tree tree;
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3, 4]}],
    "nodes": [{"name": "huge", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": 99999999999999999999999993}}},
              {"name": "negative", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": -3}}},
              {"name": "fraction", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": 2.5}}},
              {"name": "largest", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": 2147483647}}},
              {"name": "ok", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": 7}}}]})";
  level::Level lvl;
  std::string error;
  REQUIRE(load_json(json, tree.levels(), lvl, error));
  REQUIRE(lvl.volumes.size() == 2);
  CHECK(lvl.volumes[0].name == "largest");
  CHECK(lvl.volumes[0].seed == 2147483647u);
  CHECK(lvl.volumes[1].seed == 7);
  for (const char* name : {"huge", "negative", "fraction"}) {
    CAPTURE(name);
    bool named = false;
    for (const std::string& w : lvl.warnings)
      named = named || (w.find(name) != std::string::npos && w.find("seed must be a whole number in 0..2147483647") != std::string::npos);
    CHECK(named);
  }
}

TEST_CASE("level: volume extras are validated and named") {
  Tree tree;
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
    "nodes": [{"name": "ok", "extras": {"excellgen": {"bundle": "ok.exgb", "seed": 4}}},
              {"name": "no_bundle", "extras": {"excellgen": {"seed": 4}}},
              {"name": "bad_kind", "extras": {"excellgen": {"bundle": "ok.exgb", "volume": "sphere"}}}]})";
  level::Level lvl;
  std::string error;
  REQUIRE(load_json(json, tree.levels(), lvl, error));
  REQUIRE(lvl.volumes.size() == 1);
  char canonical_root[4096];
  REQUIRE(::realpath(tree.root.c_str(), canonical_root) != nullptr);
  CHECK(lvl.volumes[0].bundle == std::string(canonical_root) + "/levels/ok.exgb");
  CHECK(lvl.volumes[0].seed == 4);
  CHECK(!lvl.volumes[0].is_mesh);
  REQUIRE(lvl.warnings.size() == 2);
  CHECK(warned(lvl, "volume no_bundle: skipped: extras.excellgen.bundle must be a file path"));
  CHECK(warned(lvl, "volume bad_kind: skipped: extras.excellgen.volume must be \"mesh\" or \"box\""));
  CHECK(!level::load_level_memory(reinterpret_cast<const uint8_t*>("{"), 1, "", lvl, error));
  CHECK(error.find("not a readable glTF level") != std::string::npos);
}

TEST_CASE("level: bundle paths stay inside the level root; each refusal names the node and the reason") {
  Tree tree;
  const std::string json = level_of({volume_node("good", "ok.exgb"), volume_node("dotted", "./sub/../ok.exgb"),
                                     volume_node("absolute", "/etc/passwd"), volume_node("climb", "../above.exgb"),
                                     volume_node("deep_climb", "../../../../../../etc/passwd"),
                                     volume_node("escape_link", "escape.exgb"), volume_node("device", "device.exgb"),
                                     volume_node("folder", "dir.exgb"), volume_node("missing", "none.exgb"),
                                     volume_node("alias", "alias.exgb"), volume_node("url", "http://host/b.exgb")});
  level::Level lvl;
  std::string error;
  REQUIRE(load_json(json, tree.levels(), lvl, error));
  std::vector<std::string> loaded;
  for (const level::Volume& v : lvl.volumes) loaded.push_back(v.name);
  // "./sub/../ok.exgb" normalises inside the folder; a symlink that stays inside the root is fine.
  CHECK(loaded == std::vector<std::string>{"good", "dotted", "alias"});
  for (const level::Volume& v : lvl.volumes) CHECK(v.bundle.find("/levels/ok.exgb") != std::string::npos);
  CHECK(warned(lvl, "volume absolute: skipped: bundle \"/etc/passwd\": absolute paths are refused"));
  CHECK(warned(lvl, "volume climb: skipped: bundle \"../above.exgb\": \"..\" leads outside the level root"));
  CHECK(warned(lvl, "volume deep_climb: skipped: bundle \"../../../../../../etc/passwd\": \"..\" leads outside"));
  CHECK(warned(lvl, "volume escape_link: skipped: bundle \"escape.exgb\":"));
  CHECK(warned(lvl, "is a symlink to /etc/hostname, outside the level root"));
  CHECK(warned(lvl, "volume device: skipped: bundle \"device.exgb\":"));
  CHECK(warned(lvl, "is not a regular file (a device, pipe or socket)"));
  CHECK(warned(lvl, "volume folder: skipped: bundle \"dir.exgb\":"));
  CHECK(warned(lvl, "dir.exgb is a directory, not a file"));
  CHECK(warned(lvl, "volume missing: skipped: bundle \"none.exgb\": no such file"));
  CHECK(warned(lvl, "volume url: skipped: bundle \"http://host/b.exgb\": URLs are refused"));
  CHECK(lvl.warnings.size() == 8);

  // A host that gives a wider root lets the level reach up to it, no further.
  level::LoadLimits wide;
  wide.root = tree.root;
  REQUIRE(load_json(json, tree.levels(), lvl, error, wide));
  loaded.clear();
  for (const level::Volume& v : lvl.volumes) loaded.push_back(v.name);
  CHECK(loaded == std::vector<std::string>{"good", "dotted", "climb", "alias"});
  CHECK(warned(lvl, "volume deep_climb: skipped"));
}

TEST_CASE("level: external glTF buffers obey the same root") {
  Tree tree;
  auto with_buffer = [](const std::string& uri) {
    return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
      "buffers": [{"uri": ")" + uri + R"(", "byteLength": 36}],
      "bufferViews": [{"buffer": 0, "byteLength": 36}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [0, 0, 0]}],
      "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}]})";
  };
  level::Level lvl;
  std::string error;
  CHECK(load_json(with_buffer("buffer.bin"), tree.levels(), lvl, error));
  for (const std::string uri : {"../above.bin", "/etc/passwd", "escape.exgb"}) {
    error.clear();
    CHECK_MESSAGE(!load_json(with_buffer(uri), tree.levels(), lvl, error), uri);
    CHECK_MESSAGE(error.find("refused") != std::string::npos, error);
  }
  // The same level file from disk: it may be read itself, its buffers follow the rule.
  Tree::write(tree.levels() + "bad.gltf", with_buffer("../above.bin"));
  CHECK(!level::load_level(tree.levels() + "bad.gltf", lvl, error));
  CHECK(error.find("bad.gltf") != std::string::npos);
  CHECK(error.find("refused") != std::string::npos);
}

TEST_CASE("level: hostile sizes load what the host's limits allow and refuse the rest by name") {
  Tree tree;
  {  // 10,000 volume nodes against the default limit of 1,024.
    std::vector<std::string> nodes;
    for (int i = 0; i < 10000; ++i) nodes.push_back(volume_node("v" + std::to_string(i), "ok.exgb"));
    level::Level lvl;
    std::string error;
    const auto t0 = std::chrono::steady_clock::now();
    REQUIRE(load_json(level_of(nodes), tree.levels(), lvl, error));
    MESSAGE("10,000 volume nodes: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
    CHECK(lvl.volumes.size() == level::LoadLimits().max_volumes);
    CHECK(lvl.warnings.size() == 10000 - level::LoadLimits().max_volumes);
    CHECK(warned(lvl, "volume v9999: refused: the level has more than 1024 volumes (the host's limit)"));
  }
  {  // A chain of 100,000 nested nodes ending in a volume scaled by 1e3 per axis (1e9 cells' worth of world).
    std::string nodes;
    const int depth = 100000;
    for (int i = 0; i + 1 < depth; ++i) nodes += R"({"children": [)" + std::to_string(i + 1) + "]}, ";
    nodes += R"({"name": "huge", "scale": [1000, 1000, 1000], "extras": {"excellgen": {"bundle": "ok.exgb"}}})";
    const std::string json =
      R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [)" + nodes + "]}";
    level::Level lvl;
    std::string error;
    const auto t0 = std::chrono::steady_clock::now();
    REQUIRE(load_json(json, tree.levels(), lvl, error));
    MESSAGE("100,000 nested nodes: " << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s");
    REQUIRE(lvl.volumes.size() == 1);
    CHECK(lvl.volumes[0].world.m[0] == 1000.0f);
    // A host's node limit stops the walk, and says so.
    level::LoadLimits few;
    few.max_nodes = 1000;
    REQUIRE(load_json(json, tree.levels(), lvl, error, few));
    CHECK(lvl.volumes.empty());
    CHECK(warned(lvl, "nodes past 1000 not visited"));
  }
}

TEST_CASE("level: exemplar-scale volumes take the node's world box, a band's ground by name and its height; bad ones are named") {
  // The ground: a quad rising from y 0 at z -2 to y 1 at z 2 (4 vertices, 6 uint16 indices).
  Tree tree;
  const std::string buffer = "data:application/octet-stream;base64,"
                             "AAAAwAAAAAAAAADAAAAAQAAAAAAAAADAAAAAQAAAgD8AAABAAAAAwAAAgD8AAABAAAABAAIAAAACAAMA";
  auto node = [](const std::string& name, const std::string& extras) {
    return R"({"name": ")" + name + R"(", "translation": [0.5, 0.5, 0], "scale": [1, 1, 0.5],
               "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar", )" + extras + "}}}";
  };
  const std::vector<std::string> nodes = {
      node("cover", R"("volume": "band", "ground": "floor", "band_height": 0.1, "seed": 3)"),
      node("field", R"("volume": "box")"),
      node("no_ground", R"("volume": "band", "band_height": 0.1)"),
      node("missing_ground", R"("volume": "band", "ground": "nowhere", "band_height": 0.1)"),
      node("bad_height", R"("volume": "band", "ground": "floor", "band_height": -1)"),
      node("mesh_kind", R"("volume": "mesh")"),
      node("sphere_kind", R"("volume": "sphere")"),
      R"({"name": "bad_scale", "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "huge"}}})",
      R"({"name": "flat", "scale": [1, 0, 1], "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar"}}})",
      R"({"name": "floor", "mesh": 0})"};
  std::string json = level_of(nodes);
  json.pop_back();
  json += R"(, "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-2, 0, -2], "max": [2, 1, 2]},
                  {"bufferView": 1, "componentType": 5123, "count": 6, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 12}],
    "buffers": [{"byteLength": 60, "uri": ")" + buffer + R"("}]})";
  level::Level lvl;
  std::string error;
  REQUIRE_MESSAGE(load_json(json, tree.levels(), lvl, error), error);
  REQUIRE(lvl.volumes.size() == 2);
  const level::Volume& cover = lvl.volumes[0];
  CHECK(cover.name == "cover");
  CHECK(cover.exemplar_scale);
  CHECK(cover.is_band);
  CHECK(cover.seed == 3);
  CHECK(cover.band_height == doctest::Approx(0.1));
  const float lo[3] = {-0.5f, -0.5f, -0.5f}, hi[3] = {1.5f, 1.5f, 0.5f};
  for (int a = 0; a < 3; ++a) {
    CHECK(cover.box_min[a] == doctest::Approx(lo[a]));
    CHECK(cover.box_max[a] == doctest::Approx(hi[a]));
  }
  CHECK(cover.ground == "floor");
  CHECK(cover.ground_positions.size() == 18);  // two triangles, flattened to world space
  CHECK(cover.ground_indices.size() == 6);
  // Heights on the quad's slope, and the box floor off it.
  CHECK(level::ground_height(cover, 0, 0) == doctest::Approx(0.5));
  CHECK(level::ground_height(cover, 1.9f, 2) == doctest::Approx(1.0));
  CHECK(level::ground_height(cover, 1.0f, -1.0f) == doctest::Approx(0.25));
  CHECK(level::ground_height(cover, 9, 9) == doctest::Approx(-0.5));
  CHECK(lvl.volumes[1].name == "field");
  CHECK(lvl.volumes[1].exemplar_scale);
  CHECK(!lvl.volumes[1].is_band);
  CHECK(warned(lvl, "volume no_ground: skipped: extras.excellgen.ground must name the mesh node a band stands on"));
  CHECK(warned(lvl, "volume missing_ground: skipped: its ground \"nowhere\" is not a mesh node of the level"));
  CHECK(warned(lvl, "volume bad_height: skipped: extras.excellgen.band_height must be a number of metres in (0, 100]"));
  CHECK(warned(lvl, "volume mesh_kind: skipped: volume \"mesh\" but the node has no mesh"));
  CHECK(warned(lvl, "volume sphere_kind: skipped: extras.excellgen.volume must be \"box\", \"band\" or \"mesh\" with \"scale\": \"exemplar\""));
  CHECK(warned(lvl, "volume bad_scale: skipped: extras.excellgen.scale must be \"node\" or \"exemplar\", not \"huge\""));
  CHECK(warned(lvl, "volume flat: skipped: the node's box is degenerate"));
}

TEST_CASE("level: hand-edited cells replace a volume's box or mesh; bad cell lists are refused by name") {
  Tree tree;
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]}],
    "nodes": [{"name": "edited", "extras": {"excellgen": {"bundle": "ok.exgb", "volume": "box", "cells": [1, 2, 3, 4, 5, 6]}}},
              {"name": "not_array", "extras": {"excellgen": {"bundle": "ok.exgb", "cells": 5}}},
              {"name": "ragged", "extras": {"excellgen": {"bundle": "ok.exgb", "cells": [1, 2]}}},
              {"name": "negative", "extras": {"excellgen": {"bundle": "ok.exgb", "cells": [1, -2, 3]}}},
              {"name": "fraction", "extras": {"excellgen": {"bundle": "ok.exgb", "cells": [1, 2.5, 3]}}},
              {"name": "tiled", "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar", "cells": [1, 2, 3]}}},
              {"name": "tiled_edits", "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar", "cells_added": [-1, 2, -3],
                                                               "cells_removed": [4194304, 0, -4194304, 7, 8, 9]}}},
              {"name": "node_edits", "extras": {"excellgen": {"bundle": "ok.exgb", "cells_added": [1, 2, 3]}}},
              {"name": "far_edits", "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar", "cells_removed": [4194305, 0, 0]}}},
              {"name": "ragged_edits", "extras": {"excellgen": {"bundle": "ok.exgb", "scale": "exemplar", "cells_added": [1, 2]}}}]})";
  level::Level lvl;
  std::string error;
  REQUIRE(load_json(json, tree.levels(), lvl, error));
  REQUIRE(lvl.volumes.size() == 2);
  CHECK(lvl.volumes[0].has_cells);
  CHECK(lvl.volumes[0].cells == std::vector<uint32_t>{1, 2, 3, 4, 5, 6});
  CHECK(lvl.volumes[0].node == 0);
  // An exemplar-scale volume's brush edits: signed lattice cells within +-2^22.
  CHECK(lvl.volumes[1].name == "tiled_edits");
  CHECK(lvl.volumes[1].lattice_added == std::vector<int32_t>{-1, 2, -3});
  CHECK(lvl.volumes[1].lattice_removed == std::vector<int32_t>{4194304, 0, -4194304, 7, 8, 9});
  CHECK(warned(lvl, "volume node_edits: skipped: extras.excellgen.cells_added is for volumes at the exemplar's scale"));
  CHECK(warned(lvl, "volume far_edits: skipped: extras.excellgen.cells_removed[0] must be a whole number in -4194304..4194304"));
  CHECK(warned(lvl, "volume ragged_edits: skipped: extras.excellgen.cells_added must hold at most 2097152 cells of 3 coordinates each, not 2"));
  CHECK(warned(lvl, "volume not_array: skipped: extras.excellgen.cells must be an array"));
  CHECK(warned(lvl, "volume ragged: skipped: extras.excellgen.cells must hold 1..2097152 cells of 3 coordinates each, not 2"));
  CHECK(warned(lvl, "volume negative: skipped: extras.excellgen.cells[1] must be a whole number in 0..65535"));
  CHECK(warned(lvl, "volume fraction: skipped: extras.excellgen.cells[1] must be a whole number"));
  CHECK(warned(lvl, "volume tiled: skipped: extras.excellgen.cells is for volumes at the node's scale"));
}
