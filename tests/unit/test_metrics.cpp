// Generation metrics (offline/eval) on small hand-built sets with known answers,
// including the empty-set conventions.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <vector>

#include "eval/metrics.h"

namespace {

using exg::VoxelSet;

VoxelSet make_set(uint32_t r, std::vector<std::array<uint32_t, 3>> cells, std::vector<float> features = {}) {
  VoxelSet s;
  s.resolution = r;
  for (const auto& c : cells) s.keys.push_back(VoxelSet::key_of(c[0], c[1], c[2], r));
  s.features = std::move(features);
  return s;
}

std::vector<float> feature_row(std::initializer_list<float> head) {
  std::vector<float> f(8, 0.0f);
  size_t i = 0;
  for (float v : head) f[i++] = v;
  return f;
}

std::vector<float> rows(std::initializer_list<std::vector<float>> list) {
  std::vector<float> out;
  for (const auto& r : list) out.insert(out.end(), r.begin(), r.end());
  return out;
}

}  // namespace

TEST_CASE("metrics: coverage counts conditioning cells holding a generated voxel") {
  const VoxelSet cond = make_set(2, {{0, 0, 0}, {1, 0, 0}});
  // Fine 8^3, ratio 4: (3, 3, 3) is in coarse (0, 0, 0); (1, 7, 2) is in (0, 1, 0), not conditioned.
  const VoxelSet gen = make_set(8, {{3, 3, 3}, {0, 1, 2}, {1, 7, 2}});
  CHECK(exg::coverage(gen, cond) == doctest::Approx(0.5));
  const VoxelSet all = make_set(8, {{3, 3, 3}, {4, 0, 0}});
  CHECK(exg::coverage(all, cond) == doctest::Approx(1.0));
  CHECK(exg::coverage(gen, VoxelSet{}) == 0.0);
  CHECK(exg::coverage(VoxelSet{}, cond) == 0.0);
}

TEST_CASE("metrics: spill counts generated voxels outside the conditioning dilated by one coarse cell") {
  const VoxelSet cond = make_set(4, {{0, 0, 0}});
  // Fine 16^3, ratio 4: coarse (0,0,0) inside, (1,1,1) a diagonal neighbour (inside
  // the dilation), (2,0,0) two cells away (spill).
  const VoxelSet gen = make_set(16, {{1, 2, 3}, {4, 5, 6}, {8, 0, 0}});
  CHECK(exg::spill(gen, cond) == doctest::Approx(1.0 / 3.0));
  CHECK(exg::spill(make_set(16, {{7, 7, 7}}), cond) == 0.0);
  CHECK(exg::spill(VoxelSet{}, cond) == 0.0);
  CHECK(exg::spill(gen, VoxelSet{}) == 1.0);
  // The dilation is clipped at the grid edge without wrapping: (3, 0, 0) is not next to (0, 1, 0) in key order.
  const VoxelSet edge = make_set(4, {{3, 0, 0}});
  CHECK(exg::spill(make_set(16, {{0, 4, 0}}), edge) == 1.0);
}

TEST_CASE("metrics: iou over keys, with the empty-set conventions") {
  const VoxelSet a = make_set(8, {{1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
  const VoxelSet b = make_set(8, {{2, 0, 0}, {3, 0, 0}, {4, 0, 0}});
  CHECK(exg::iou(a, b) == doctest::Approx(0.5));
  CHECK(exg::iou(a, a) == 1.0);
  CHECK(exg::iou(VoxelSet{}, VoxelSet{}) == 1.0);
  CHECK(exg::iou(a, VoxelSet{}) == 0.0);
  CHECK(std::isnan(exg::iou(a, make_set(16, {{1, 0, 0}}))));
}

TEST_CASE("metrics: feature means and covariances and their distances") {
  // Features +e0 and -e0: mean 0, covariance 1 at (0, 0) only.
  const VoxelSet pm = make_set(8, {{0, 0, 0}, {1, 0, 0}}, rows({feature_row({1}), feature_row({-1})}));
  const exg::FeatureStats s = exg::feature_stats(pm);
  CHECK(s.count == 2);
  REQUIRE(s.mean.size() == 8);
  REQUIRE(s.cov.size() == 64);
  for (double m : s.mean) CHECK(m == 0.0);
  for (size_t i = 0; i < 64; ++i) CHECK(s.cov[i] == (i == 0 ? 1.0 : 0.0));

  // Constant e1 features: mean e1, covariance 0.
  const VoxelSet e1 = make_set(8, {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}},
                               rows({feature_row({0, 1}), feature_row({0, 1}), feature_row({0, 1})}));
  CHECK(exg::mean_distance(pm, e1) == doctest::Approx(1.0));
  CHECK(exg::cov_distance(pm, e1) == doctest::Approx(1.0));
  CHECK(exg::mean_distance(pm, pm) == 0.0);

  // (1, 1, ...) and (-1, -1, ...): covariance 1 in the 2x2 top-left block, Frobenius 2.
  const VoxelSet diag = make_set(8, {{0, 0, 0}, {1, 0, 0}}, rows({feature_row({1, 1}), feature_row({-1, -1})}));
  CHECK(exg::cov_distance(diag, e1) == doctest::Approx(2.0));

  // Empty sets and sets without features: count 0, zeros, distance 0 between them.
  const exg::FeatureStats none = exg::feature_stats(VoxelSet{});
  CHECK(none.count == 0);
  CHECK(none.mean == std::vector<double>(8, 0.0));
  CHECK(exg::feature_stats(make_set(8, {{0, 0, 0}})).count == 0);
  CHECK(exg::mean_distance(VoxelSet{}, VoxelSet{}) == 0.0);
  CHECK(exg::cov_distance(VoxelSet{}, VoxelSet{}) == 0.0);
}
