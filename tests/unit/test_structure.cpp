// Structure metrics (offline/eval/structure.h) on constructed cases with known
// answers: identical sets, a shifted copy, a shuffled layout, an empty cell; the
// Chamfer distance against brute force.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <vector>

#include "core/random.h"
#include "eval/structure.h"

using exg::VoxelSet;

namespace {

VoxelSet from_cells(uint32_t r, const std::vector<std::array<uint32_t, 3>>& cells) {
  VoxelSet s;
  s.resolution = r;
  for (const auto& c : cells) s.keys.push_back(VoxelSet::key_of(c[0], c[1], c[2], r));
  std::sort(s.keys.begin(), s.keys.end());
  s.keys.erase(std::unique(s.keys.begin(), s.keys.end()), s.keys.end());
  return s;
}

VoxelSet random_set(uint32_t r, size_t n, uint64_t seed) {
  std::vector<std::array<uint32_t, 3>> cells;
  for (size_t i = 0; i < n; ++i) {
    const uint64_t h = exg::splitmix64(seed * 1000003 + i);
    cells.push_back({static_cast<uint32_t>(h % r), static_cast<uint32_t>((h >> 20) % r), static_cast<uint32_t>((h >> 40) % r)});
  }
  return from_cells(r, cells);
}

double brute_chamfer(const VoxelSet& a, const VoxelSet& b) {
  double sum = 0;
  for (uint32_t ka : a.keys) {
    uint32_t ca[3];
    VoxelSet::coords_of(ka, a.resolution, ca);
    double best = 1e30;
    for (uint32_t kb : b.keys) {
      uint32_t cb[3];
      VoxelSet::coords_of(kb, b.resolution, cb);
      double d2 = 0;
      for (int k = 0; k < 3; ++k) d2 += (static_cast<double>(ca[k]) - cb[k]) * (static_cast<double>(ca[k]) - cb[k]);
      best = std::min(best, d2);
    }
    sum += std::sqrt(best);
  }
  return sum / static_cast<double>(a.size());
}

// One feature row per voxel: `value` on channel 0 (and 1 - |value| on 4).
void set_features(VoxelSet& s, const std::vector<float>& value) {
  s.features.assign(8 * s.size(), 0.0f);
  for (size_t i = 0; i < s.size(); ++i) s.features[8 * i] = value[i], s.features[8 * i + 4] = 1;
}

}  // namespace

TEST_CASE("structure: chamfer is 0 for identical sets, 1 for a copy shifted by one voxel, brute force otherwise") {
  const VoxelSet a = from_cells(16, {{2, 3, 4}, {5, 5, 5}, {9, 1, 12}});
  CHECK(exg::chamfer(a, a) == 0.0);
  const VoxelSet shifted = from_cells(16, {{3, 3, 4}, {6, 5, 5}, {10, 1, 12}});
  CHECK(exg::chamfer(a, shifted) == doctest::Approx(1.0));
  for (uint64_t seed : {1, 2, 3}) {
    const VoxelSet x = random_set(24, 300, seed), y = random_set(24, 40, seed + 10);
    CHECK(exg::chamfer(x, y) == doctest::Approx(brute_chamfer(x, y)).epsilon(1e-9));
    CHECK(exg::chamfer(y, x) == doctest::Approx(brute_chamfer(y, x)).epsilon(1e-9));
  }
  const VoxelSet one = from_cells(16, {{0, 0, 0}}), far = from_cells(16, {{15, 15, 15}});
  CHECK(exg::chamfer(one, far) == doctest::Approx(std::sqrt(3.0) * 15));
  CHECK(exg::chamfer(VoxelSet{16, {}, {}}, a) == 0.0);
  CHECK(std::isnan(exg::chamfer(a, VoxelSet{16, {}, {}})));
  CHECK(std::isnan(exg::chamfer(a, from_cells(32, {{1, 1, 1}}))));
}

TEST_CASE("structure: a random fill stays inside the conditioning, draws each cell once, is seeded") {
  const VoxelSet cond = from_cells(4, {{0, 0, 0}, {2, 3, 1}});  // fine 16: ratio 4, 128 fine cells
  const VoxelSet a = exg::random_fill(cond, 16, 50, 7), b = exg::random_fill(cond, 16, 50, 7);
  CHECK(a.keys == b.keys);
  CHECK(a.size() == 50);
  CHECK(std::is_sorted(a.keys.begin(), a.keys.end()));
  CHECK(std::set<uint32_t>(a.keys.begin(), a.keys.end()).size() == 50);
  for (uint32_t k : a.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, 16, c);
    CHECK(cond.contains(VoxelSet::key_of(c[0] / 4, c[1] / 4, c[2] / 4, 4)));
  }
  CHECK(exg::random_fill(cond, 16, 50, 8).keys != a.keys);
  CHECK(exg::random_fill(cond, 16, 1000, 7).size() == 128);  // capped at every cell
  CHECK(exg::random_fill(cond, 15, 10, 7).size() == 0);      // grids that do not nest
}

TEST_CASE("structure: layout error is 0 for the exemplar itself, about 1 for a shuffled layout") {
  // 64 conditioning cells (4^3 at fine 16), one exemplar voxel each, features
  // varying smoothly with position.
  std::vector<std::array<uint32_t, 3>> cells, coarse;
  for (uint32_t z = 0; z < 4; ++z)
    for (uint32_t y = 0; y < 4; ++y)
      for (uint32_t x = 0; x < 4; ++x) cells.push_back({4 * x + 1, 4 * y + 2, 4 * z + 3}), coarse.push_back({x, y, z});
  VoxelSet ex = from_cells(16, cells);
  const VoxelSet cond = from_cells(4, coarse);
  std::vector<float> value(ex.size());
  for (size_t i = 0; i < ex.size(); ++i) {
    uint32_t c[3];
    VoxelSet::coords_of(ex.keys[i], 16, c);
    value[i] = static_cast<float>(c[0] + 4 * c[1] + 16 * c[2]) / 300.0f;
  }
  set_features(ex, value);
  const exg::LayoutError same = exg::layout_error(ex, ex, cond);
  CHECK(same.result == 0.0);
  CHECK(same.shuffled > 0.1);
  CHECK(same.ratio() == 0.0);
  // The result: the exemplar's features shuffled among its voxels (same cells).
  VoxelSet shuffled = ex;
  std::vector<float> permuted = value;
  for (size_t i = permuted.size() - 1; i > 0; --i) std::swap(permuted[i], permuted[exg::splitmix64(i + 99) % (i + 1)]);
  set_features(shuffled, permuted);
  const double r = exg::layout_error(shuffled, ex, cond).ratio();
  CHECK(r > 0.7);
  CHECK(r < 1.3);
  // An empty cell: the result misses one cell: it contributes the exemplar mean's norm.
  VoxelSet missing = ex;
  missing.keys.erase(missing.keys.begin());
  missing.features.erase(missing.features.begin(), missing.features.begin() + 8);
  const double norm0 = std::sqrt(value[0] * value[0] + 1.0);
  CHECK(exg::layout_error(missing, ex, cond).result == doctest::Approx(norm0 / 64.0));
}

TEST_CASE("structure: height profile TV compares the sources' heights with the exemplar's") {
  // 8 bands on a 16 grid: two rows per band, one voxel per row.
  std::vector<std::array<uint32_t, 3>> cells;
  for (uint32_t y = 0; y < 16; ++y) cells.push_back({0, y, 0});
  const VoxelSet ex = from_cells(16, cells);
  std::vector<uint32_t> every(16);
  for (uint32_t i = 0; i < 16; ++i) every[i] = i;
  CHECK(exg::height_profile_tv(ex, every) == doctest::Approx(0.0));
  CHECK(exg::height_profile_tv(ex, {0, 0, 1, 1}) == doctest::Approx(1.0 - 1.0 / 8));  // all from band 0
  CHECK(exg::height_profile_tv(ex, {0, 15}) == doctest::Approx(1.0 - 2.0 / 8));      // bands 0 and 7 only
  CHECK(std::isnan(exg::height_profile_tv(ex, {16})));                               // not an exemplar voxel
  CHECK(std::isnan(exg::height_profile_tv(ex, {})));
}
