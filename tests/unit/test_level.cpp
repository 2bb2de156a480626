// The sample host's level loader: regressions found by fuzz_level and the
// node-graph rules (a node reached twice is reported, not expanded again).
#include <doctest/doctest.h>

#include <string>

#include "level.h"

TEST_CASE("level: a node graph with a cycle loads in bounded time and reports the repeat (fuzz_level finding)") {
  // tests/fuzz/regressions/level/cyclic_children.gltf: node 1 lists itself and node 0 as children.
  const std::string bytes =
    "{\042asset\042: {\042version\042: \0422.0\042}, \042scene\042: 0, \042scenes\042: [{\042nodes\042: ["
    "0, 1]}],\012 \042nodes\042: [{\042name\042: \042shrub\042, \042translation\042: [1, 0, 2], \042sca`e"
    "\042: [0.5, 0.3, 0.5],\012            \042extras\042: {\042excellgen\042: {\042bundle\042: \042plant"
    ".exgb\042, \042seed\042: 3, \042volume\042: \042box\042}}},\012           {\042nam%\042: \042group\042"
    ", \042children\042: [20, 0, 1],\012            \042extras\042: {\042excellgen\042: {\042bundle\042: "
    "\042/abs/plant.exgb\042, \042volume\042: \042box\042}}}]} ";
  level::Level lvl;
  std::string error;
  REQUIRE(level::load_level_memory(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), "/nonexistent/", lvl, error));
  CHECK(lvl.volumes.size() == 2);
  bool reported = false;
  for (const std::string& w : lvl.warnings) reported = reported || w.find("reached twice") != std::string::npos;
  CHECK(reported);
}

TEST_CASE("level: volume extras are validated and named") {
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1, 2]}],
    "nodes": [{"name": "ok", "extras": {"excellgen": {"bundle": "b.exgb", "seed": 4}}},
              {"name": "no_bundle", "extras": {"excellgen": {"seed": 4}}},
              {"name": "bad_kind", "extras": {"excellgen": {"bundle": "b.exgb", "volume": "sphere"}}}]})";
  level::Level lvl;
  std::string error;
  REQUIRE(level::load_level_memory(reinterpret_cast<const uint8_t*>(json.data()), json.size(), "/levels/", lvl, error));
  REQUIRE(lvl.volumes.size() == 1);
  CHECK(lvl.volumes[0].bundle == "/levels/b.exgb");
  CHECK(lvl.volumes[0].seed == 4);
  CHECK(!lvl.volumes[0].is_mesh);
  REQUIRE(lvl.warnings.size() == 2);
  const std::string all = lvl.warnings[0] + "\n" + lvl.warnings[1];
  CHECK(all.find("volume no_bundle: skipped: extras.excellgen.bundle must be a file path") != std::string::npos);
  CHECK(all.find("volume bad_kind: skipped: extras.excellgen.volume must be \"mesh\" or \"box\"") != std::string::npos);
  CHECK(!level::load_level_memory(reinterpret_cast<const uint8_t*>("{"), 1, "", lvl, error));
  CHECK(error.find("not a readable glTF level") != std::string::npos);
}
