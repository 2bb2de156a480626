// The sample host's brush (sample_host/edit.h): strokes against their
// definition, and picking against a brute-force march along the ray.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <set>
#include <vector>

#include "edit.h"

namespace {

exg_placement identity_placement() {
  exg_placement p;
  std::memset(&p, 0, sizeof p);
  p.rotation[0] = p.rotation[4] = p.rotation[8] = 1;
  p.scale = 1;
  return p;
}

// The first occupied cell along the ray, by small steps (the grid spans [-1, 1]^3 in world).
bool march(const std::set<std::array<uint32_t, 3>>& occupied, uint32_t n, const float o[3], const float d[3], int32_t out[3]) {
  const float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (float t = 0; t < 20; t += 2e-4f) {
    int32_t c[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      const float g = (o[a] + t * d[a] / len + 1) * 0.5f * static_cast<float>(n);
      c[a] = static_cast<int32_t>(std::floor(g));
      inside = inside && c[a] >= 0 && c[a] < static_cast<int32_t>(n);
    }
    if (inside && occupied.count({uint32_t(c[0]), uint32_t(c[1]), uint32_t(c[2])})) return std::copy(c, c + 3, out), true;
  }
  return false;
}

}  // namespace

TEST_CASE("edit: strokes add and remove exactly the cells within their radius, clipped to the grid") {
  std::vector<uint32_t> cells;
  host::BrushStroke s;
  s.centre[0] = 0, s.centre[1] = 0, s.centre[2] = 0, s.radius = 1.5f;
  // Corner of a 4^3 grid: the cells with d^2 <= 2.25 and every coordinate >= 0: (0,0,0), 3 at d 1, 3 at d sqrt 2.
  CHECK(host::apply_stroke(cells, s, 4) == 7);
  CHECK(cells.size() == 21);
  CHECK(host::apply_stroke(cells, s, 4) == 0);  // already there
  s.mode = host::BrushMode::remove, s.radius = 1;
  CHECK(host::apply_stroke(cells, s, 4) == 4);
  CHECK(cells == std::vector<uint32_t>{1, 1, 0, 1, 0, 1, 0, 1, 1});  // z, then y, then x
  s.centre[0] = 9;  // outside the grid: nothing to change
  CHECK(host::apply_stroke(cells, s, 4) == 0);
}

TEST_CASE("edit: picking meets the first occupied cell along the ray, as a brute-force march does") {
  const exg_placement p = identity_placement();
  const uint32_t n = 16;
  std::vector<uint32_t> cells = {8, 8, 8};
  int32_t c[3];
  const float o[3] = {0.03f, 0.03f, 5}, d[3] = {0, 0, -1};
  REQUIRE(host::pick_cell(p, n, cells, o, d, host::BrushMode::remove, c));
  CHECK((c[0] == 8 && c[1] == 8 && c[2] == 8));
  REQUIRE(host::pick_cell(p, n, cells, o, d, host::BrushMode::add, c));
  CHECK((c[0] == 8 && c[1] == 8 && c[2] == 9));  // the empty cell before it, towards the eye
  const float beside[3] = {0.5f, 0.5f, 5};
  CHECK(!host::pick_cell(p, n, cells, beside, d, host::BrushMode::remove, c));
  REQUIRE(host::pick_cell(p, n, cells, beside, d, host::BrushMode::add, c));
  CHECK(c[2] == 0);  // nothing met: the last empty cell inside the grid
  const float away[3] = {5, 5, 5};
  CHECK(!host::pick_cell(p, n, cells, away, d, host::BrushMode::add, c));
  const float inside[3] = {0.03f, 0.03f, 0.03f};
  CHECK(!host::pick_cell(p, n, cells, inside, d, host::BrushMode::add, c));  // starts in the volume: nothing before it

  // Random rays into random occupancies against the march.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1, 1);
  int met = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::set<std::array<uint32_t, 3>> occupied;
    cells.clear();
    for (int k = 0; k < 60; ++k) {
      const std::array<uint32_t, 3> cell{uint32_t(rng() % n), uint32_t(rng() % n), uint32_t(rng() % n)};
      if (occupied.insert(cell).second) cells.insert(cells.end(), cell.begin(), cell.end());
    }
    float origin[3], target[3], dir[3];
    for (int a = 0; a < 3; ++a) origin[a] = 3 * u(rng), target[a] = 0.9f * u(rng), dir[a] = target[a] - origin[a];
    if (std::fabs(origin[0]) < 1 && std::fabs(origin[1]) < 1 && std::fabs(origin[2]) < 1) continue;
    int32_t want[3] = {-1, -1, -1}, got[3] = {-1, -1, -1};
    const bool expected = march(occupied, n, origin, dir, want);
    const bool found = host::pick_cell(p, n, cells, origin, dir, host::BrushMode::remove, got);
    CHECK(found == expected);
    if (found && expected) {
      ++met;
      CHECK((got[0] == want[0] && got[1] == want[1] && got[2] == want[2]));
    }
  }
  CHECK(met > 20);
}

TEST_CASE("edit: picking on an exemplar-scale lattice meets the first held cell, as a brute-force march does") {
  // Lattice cells of 2 cm around the origin, negative coordinates included; rays from up to 0.6 m away.
  const float cell = 0.02f;
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1, 1);
  int met = 0, added = 0;
  for (int trial = 0; trial < 200; ++trial) {
    std::set<std::array<int32_t, 3>> held;
    for (int k = 0; k < 80; ++k) held.insert({int32_t(rng() % 16) - 8, int32_t(rng() % 16) - 8, int32_t(rng() % 16) - 8});
    auto occupied = [&](const int32_t* c) { return held.count({c[0], c[1], c[2]}) > 0; };
    float origin[3], dir[3];
    for (int a = 0; a < 3; ++a) origin[a] = 0.6f * u(rng), dir[a] = 0.1f * u(rng) - origin[a];
    // The march: small steps of a hundredth of a cell, up to 256 cells along the ray.
    const float len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    bool expected = false;
    int32_t want[3] = {0, 0, 0}, previous[3] = {0, 0, 0};
    bool have_previous = false;
    int32_t want_add[3] = {0, 0, 0};
    bool expected_add = false;
    for (float t = 0; t < 256 * cell && !expected; t += 0.01f * cell) {
      int32_t c[3];
      for (int a = 0; a < 3; ++a) c[a] = static_cast<int32_t>(std::floor((origin[a] + t * dir[a] / len) / cell));
      if (occupied(c)) {
        expected = true;
        std::copy(c, c + 3, want);
        if (have_previous) expected_add = true, std::copy(previous, previous + 3, want_add);
      } else {
        std::copy(c, c + 3, previous);
        have_previous = true;
      }
    }
    int32_t got[3] = {0, 0, 0};
    const bool found = host::pick_lattice_cell(cell, occupied, origin, dir, host::BrushMode::remove, 256, got);
    CHECK(found == expected);
    if (found && expected) {
      ++met;
      CHECK((got[0] == want[0] && got[1] == want[1] && got[2] == want[2]));
    }
    const bool found_add = host::pick_lattice_cell(cell, occupied, origin, dir, host::BrushMode::add, 256, got);
    CHECK(found_add == expected_add);
    if (found_add && expected_add) {
      ++added;
      CHECK((got[0] == want_add[0] && got[1] == want_add[1] && got[2] == want_add[2]));
    }
  }
  CHECK(met > 20);
  CHECK(added > 20);
  // A ray that meets nothing adds nothing far away; a bad cell size or a far origin is a miss.
  int32_t c[3];
  const float o[3] = {0, 1, 0}, up[3] = {0, 1, 0}, far[3] = {1e9f, 0, 0};
  auto none = [](const int32_t*) { return false; };
  CHECK(!host::pick_lattice_cell(cell, none, o, up, host::BrushMode::add, 256, c));
  CHECK(!host::pick_lattice_cell(0, none, o, up, host::BrushMode::remove, 256, c));
  CHECK(!host::pick_lattice_cell(cell, none, far, up, host::BrushMode::remove, 256, c));
}

TEST_CASE("edit: strokes are parsed with their volume, brush, cell and radius; bad ones are named") {
  std::string volume, error;
  host::BrushStroke s;
  REQUIRE(host::parse_edit("bush:remove:3,4,5:2.5", volume, s, error));
  CHECK(volume == "bush");
  CHECK(s.mode == host::BrushMode::remove);
  CHECK((s.centre[0] == 3 && s.centre[1] == 4 && s.centre[2] == 5));
  CHECK(s.radius == 2.5f);
  REQUIRE(host::parse_edit("a:b:add:1,2,3", volume, s, error) == false);  // names hold no ':'
  CHECK(error.find("\"add\" or \"remove\"") != std::string::npos);
  CHECK(!host::parse_edit("bush:add:1,2,x", volume, s, error));
  CHECK(error.find("x,y,z") != std::string::npos);
  CHECK(!host::parse_edit("bush:add:1,2,3:-1", volume, s, error));
  CHECK(error.find("radius") != std::string::npos);
}
