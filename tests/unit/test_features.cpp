#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "generate/assemble/sh_rotation.h"
#include "reference/raster/sh.h"
#include "support/scene_fixtures.h"
#include "voxelize/features.h"

using namespace exg;

namespace {

constexpr uint32_t R = 32;
uint32_t key(int x, int y, int z) { return static_cast<uint32_t>(x + R * (y + R * z)); }

float dot4(const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]; }

}  // namespace

TEST_CASE("features: the local-geometry substitute separates stems, leaves, walls and clumps") {
  // A vertical line (stem), a horizontal plane (leaf lying flat / soil surface),
  // a vertical plane (pot wall) and a solid blob (foliage clump), far apart.
  std::vector<uint32_t> keys;
  for (int y = 2; y < 30; ++y) keys.push_back(key(4, y, 4));
  for (int x = 10; x < 20; ++x)
    for (int z = 10; z < 20; ++z) keys.push_back(key(x, 5, z));
  for (int x = 10; x < 20; ++x)
    for (int y = 15; y < 25; ++y) keys.push_back(key(x, y, 26));
  for (int x = 24; x < 30; ++x)
    for (int y = 20; y < 26; ++y)
      for (int z = 2; z < 8; ++z) keys.push_back(key(x, y, z));
  std::sort(keys.begin(), keys.end());
  const float up[3] = {0, 1, 0};
  std::vector<float> d = local_geometry_descriptors(keys, R, up, Parallel{});
  auto desc = [&](int x, int y, int z) {
    const size_t i = static_cast<size_t>(std::lower_bound(keys.begin(), keys.end(), key(x, y, z)) - keys.begin());
    return &d[4 * i];
  };
  const float* stem = desc(4, 15, 4);
  const float* flat = desc(15, 5, 15);
  const float* wall = desc(15, 20, 26);
  const float* clump = desc(27, 23, 5);
  CHECK(stem[0] > 0.9f);   // linear
  CHECK(flat[1] > 0.9f);   // planar
  CHECK(flat[3] > 0.99f);  // normal along up
  CHECK(wall[1] > 0.9f);
  CHECK(wall[3] < 0.01f);  // normal horizontal
  CHECK(clump[2] > 0.9f);  // scattered (isotropic)

  // After standardisation and unit length, parts of one kind agree and kinds differ.
  LinearBasis model;
  standardize_descriptors(d, model, true);
  std::vector<float> f(keys.size() * 8, 0.0f);
  for (size_t i = 0; i < keys.size(); ++i) {
    std::copy_n(&d[4 * i], 4, &f[8 * i + 4]);
    normalize_halves(&f[8 * i]);
  }
  auto sem = [&](int x, int y, int z) {
    const size_t i = static_cast<size_t>(std::lower_bound(keys.begin(), keys.end(), key(x, y, z)) - keys.begin());
    return &f[8 * i + 4];
  };
  CHECK(dot4(sem(4, 10, 4), sem(4, 20, 4)) > 0.99f);
  CHECK(dot4(sem(12, 5, 12), sem(17, 5, 16)) > 0.99f);
  CHECK(dot4(sem(4, 15, 4), sem(15, 5, 15)) < 0.5f);
  CHECK(dot4(sem(15, 5, 15), sem(15, 20, 26)) < 0.8f);  // both planar: told apart only by the tilt
  CHECK(dot4(sem(27, 23, 5), sem(4, 15, 4)) < 0.5f);
}

TEST_CASE("features: PCA recovers a known principal axis with a deterministic sign, and pads to 4") {
  std::vector<float> data;
  for (int i = 0; i < 200; ++i) {
    const float t = static_cast<float>(i - 100) / 10.0f;
    const float n = static_cast<float>((i * 37) % 11 - 5) / 100.0f;
    data.insert(data.end(), {-2 * t + 5, t + n, 0.5f * n});
  }
  const LinearBasis p = fit_pca(data, 3, 4);
  const float norm = std::sqrt(5.0f);
  CHECK(std::fabs(p.basis[0]) == doctest::Approx(2 / norm).epsilon(0.01));
  CHECK(p.basis[0] > 0);  // largest-magnitude entry positive
  CHECK(p.explained_variance[0] > 100 * p.explained_variance[1]);
  for (int c = 0; c < 3; ++c) CHECK(p.basis[static_cast<size_t>(3 * 3 + c)] == 0.0f);  // rank 3 of 4 requested
  CHECK(p.mean[0] == doctest::Approx(5.1f).epsilon(0.02));
}

TEST_CASE("features: SH rotation keeps colour attached to the rotated direction (degrees 1..3)") {
  const float axis[3] = {0.36f, -0.48f, 0.8f};
  const Mat3 rot = axis_angle(axis, 1.1f);
  const ShRotation shr = make_sh_rotation(rot);
  GaussianScene g = test::random_scene(1, 3, 0, 9);
  std::vector<float> coeffs = g.sh, rotated = g.sh;
  rotate_sh(shr, 3, rotated.data());
  for (int t = 0; t < 20; ++t) {
    float d[3] = {std::sin(0.7f * static_cast<float>(t)), std::cos(1.3f * static_cast<float>(t)), 0.4f};
    const float n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    for (float& v : d) v /= n;
    float rd[3];
    mul_vec(rot, d, rd);
    float a[3], b[3];
    eval_sh_sum(3, coeffs.data(), d, a);
    eval_sh_sum(3, rotated.data(), rd, b);
    for (int c = 0; c < 3; ++c) CHECK(b[c] == doctest::Approx(a[c]).epsilon(1e-4));
  }
  // Band 0 is untouched, identity rotation is identity.
  CHECK(rotated[0] == coeffs[0]);
  const ShRotation id = make_sh_rotation(Mat3());
  for (int i = 0; i < 49; ++i) CHECK(id.band3[i] == doctest::Approx(i % 8 == 0 ? 1.0f : 0.0f).epsilon(1e-5));
}
