// Levels of detail (runtime/lod): the merge against an independent
// recomputation of the mixture's moments, and each level's picture, at the
// distance the renderer's pixel rule first chooses it, against full detail
// (CPU reference; the generated plant and a constructed lawn of thin blades).
#include <doctest/doctest.h>

#include <excellgen/excellgen.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "support/lod_cases.h"
#include "lod/merge_levels.h"
#include "scene/covariance.h"
#include "support/render_compare.h"

namespace {

using exg::GaussianScene;
using exg::test::LodCase;

double logit(double a) { return std::log(a / (1 - a)); }

void add(GaussianScene& s, const double p[3], const double ls[3], const double q[4], double alpha, const double rgb[3]) {
  const size_t i = s.size();
  s.resize(i + 1);
  for (int a = 0; a < 3; ++a) {
    s.positions[3 * i + a] = float(p[a]);
    s.log_scales[3 * i + a] = float(ls[a]);
    s.sh[s.sh_coeffs() * 3 * i + a] = float((rgb[a] - 0.5) / exg::kShC0);
  }
  for (int a = 0; a < 4; ++a) s.rotations[4 * i + a] = float(q[a]);
  s.opacity_logits[i] = float(logit(alpha));
}

void covariance_of(const GaussianScene& s, size_t i, double out[6]) {
  float f[6];
  REQUIRE(exg::gaussian_covariance3d(&s.log_scales[3 * i], &s.rotations[4 * i], f));
  for (int k = 0; k < 6; ++k) out[k] = f[k];
}

}  // namespace

TEST_CASE("lod: the symmetric 3x3 eigen decomposition rebuilds its matrix with a proper rotation") {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int t = 0; t < 200; ++t) {
    double sigma[6];
    if (t < 3) {  // diagonal, repeated and zero eigenvalues
      const double d[3][3] = {{1, 2, 3}, {2, 2, 2}, {4, 0, 1}};
      sigma[0] = d[t][0], sigma[3] = d[t][1], sigma[5] = d[t][2], sigma[1] = sigma[2] = sigma[4] = 0;
    } else {
      double a[9];
      for (double& v : a) v = n(rng);
      double m[9];
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) m[r * 3 + c] = a[r * 3] * a[c * 3] + a[r * 3 + 1] * a[c * 3 + 1] + a[r * 3 + 2] * a[c * 3 + 2];
      sigma[0] = m[0], sigma[1] = m[1], sigma[2] = m[2], sigma[3] = m[4], sigma[4] = m[5], sigma[5] = m[8];
    }
    double values[3], v[9];
    exg::symmetric_eigen3(sigma, values, v);
    const double det = v[0] * (v[4] * v[8] - v[5] * v[7]) - v[1] * (v[3] * v[8] - v[5] * v[6]) + v[2] * (v[3] * v[7] - v[4] * v[6]);
    CHECK(det == doctest::Approx(1.0).epsilon(1e-9));
    const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
    double scale = std::max({std::fabs(values[0]), std::fabs(values[1]), std::fabs(values[2])});
    for (int k = 0; k < 6; ++k) {
      double rebuilt = 0;
      for (int e = 0; e < 3; ++e) rebuilt += v[idx[k][0] * 3 + e] * values[e] * v[idx[k][1] * 3 + e];
      CHECK(std::fabs(rebuilt - sigma[k]) <= 1e-10 * scale);
    }
  }
}

TEST_CASE("lod: a lone Gaussian is kept as it is; two merge to their mixture's moments, optical depth and colour") {
  GaussianScene s;
  s.sh_degree = 0;
  const double q0[4] = {0.9, 0.1, -0.3, 0.2}, q1[4] = {0.2, 0.7, 0.1, -0.4};
  const double p0[3] = {0.1, 0.2, 0.3}, p1[3] = {0.3, 0.25, 0.15}, p2[3] = {5.5, 0.5, 0.5};
  const double l0[3] = {std::log(0.05), std::log(0.02), std::log(0.01)}, l1[3] = {std::log(0.03), std::log(0.06), std::log(0.02)};
  const double c0[3] = {0.9, 0.2, 0.1}, c1[3] = {0.1, 0.8, 0.3};
  add(s, p0, l0, q0, 0.7, c0);
  add(s, p1, l1, q1, 0.4, c1);
  add(s, p2, l0, q1, 0.5, c1);  // alone in its cell
  const GaussianScene m = exg::merge_cells(s, 1.0f);
  REQUIRE(m.size() == 2);
  // Cells in key order: (0,0,0) first, then (5,0,0).
  double want[6], got[6];
  covariance_of(s, 2, want);
  covariance_of(m, 1, got);
  for (int k = 0; k < 6; ++k) CHECK(got[k] == doctest::Approx(want[k]).epsilon(1e-4));
  for (int a = 0; a < 3; ++a) CHECK(m.positions[3 + a] == doctest::Approx(p2[a]).epsilon(1e-6));
  CHECK(exg::sigmoid(m.opacity_logits[1]) == doctest::Approx(0.5).epsilon(1e-4));
  for (int a = 0; a < 3; ++a) CHECK(m.sh[3 + a] == doctest::Approx(s.sh[6 + a]).epsilon(1e-6));

  // The pair, recomputed here: weights alpha * (product of the two largest scales).
  const double area0 = 0.05 * 0.02, area1 = 0.06 * 0.03, w0 = 0.7 * area0, w1 = 0.4 * area1, w = w0 + w1;
  double mean[3];
  for (int a = 0; a < 3; ++a) mean[a] = (w0 * p0[a] + w1 * p1[a]) / w;
  double s0[6], s1[6];
  covariance_of(s, 0, s0);
  covariance_of(s, 1, s1);
  const int idx[6][2] = {{0, 0}, {0, 1}, {0, 2}, {1, 1}, {1, 2}, {2, 2}};
  covariance_of(m, 0, got);
  for (int k = 0; k < 6; ++k) {
    const int i = idx[k][0], j = idx[k][1];
    const double mix = (w0 * (s0[k] + (p0[i] - mean[i]) * (p0[j] - mean[j])) + w1 * (s1[k] + (p1[i] - mean[i]) * (p1[j] - mean[j]))) / w;
    CHECK(got[k] == doctest::Approx(mix).epsilon(1e-4));
  }
  for (int a = 0; a < 3; ++a) CHECK(m.positions[a] == doctest::Approx(mean[a]).epsilon(1e-6));
  // Coverage: alpha times area summed, capped by the optical depth -ln(1 - alpha)
  // area spread over a uniform patch of the merged moments (12 / 2 pi its area).
  double sc[3];
  for (int a = 0; a < 3; ++a) sc[a] = std::exp(double(m.log_scales[a]));
  std::sort(sc, sc + 3);
  const double patch = 12.0 / (2.0 * M_PI) * sc[1] * sc[2];
  const double depth = -std::log(1 - 0.7) * area0 - std::log(1 - 0.4) * area1;
  const double coverage = std::min(w, patch * (1 - std::exp(-depth / patch)));
  CHECK(exg::sigmoid(m.opacity_logits[0]) == doctest::Approx(coverage / (sc[1] * sc[2])).epsilon(1e-4));
  for (int a = 0; a < 3; ++a) CHECK(0.5 + exg::kShC0 * m.sh[a] == doctest::Approx((w0 * c0[a] + w1 * c1[a]) / w).epsilon(1e-5));

  // Identical Gaussians stacked: between the blend's 1 - (1 - a)^2 = 0.51 and the sum 0.6.
  GaussianScene twin;
  twin.sh_degree = 0;
  add(twin, p0, l0, q0, 0.3, c0);
  add(twin, p0, l0, q0, 0.3, c0);
  const GaussianScene t = exg::merge_cells(twin, 1.0f);
  REQUIRE(t.size() == 1);
  const double k = 12.0 / (2.0 * M_PI);
  CHECK(exg::sigmoid(t.opacity_logits[0]) == doctest::Approx(std::min(0.6, k * (1 - std::pow(0.7, 2.0 / k)))).epsilon(1e-4));
  // Opaque members packed densely: alpha at the clamp, the Gaussian widened to keep the coverage.
  GaussianScene dense;
  dense.sh_degree = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      const double p[3] = {0.05 + 0.1 * i, 0.5, 0.05 + 0.1 * j}, l[3] = {std::log(0.05), std::log(0.001), std::log(0.05)};
      const double q[4] = {1, 0, 0, 0};
      add(dense, p, l, q, 0.95, c0);
    }
  const GaussianScene d = exg::merge_cells(dense, 1.0f);
  REQUIRE(d.size() == 1);
  CHECK(exg::sigmoid(d.opacity_logits[0]) == doctest::Approx(0.99).epsilon(1e-4));
  // The 1 x 1 patch covered: alpha 0.99 over the widened Gaussian's 2 pi s_x s_z.
  const double sx = std::exp(double(d.log_scales[0])), sz = std::exp(double(d.log_scales[2]));
  CHECK(0.99 * 2 * M_PI * sx * sz == doctest::Approx(1.0).epsilon(0.05));

  std::vector<exg::LodLevel> levels;
  CHECK(exg::build_lod_levels(s, 0.0f, 3, levels).code() == exg::StatusCode::invalid_argument);
  CHECK(exg::build_lod_levels(s, NAN, 3, levels).code() == exg::StatusCode::invalid_argument);
}

TEST_CASE("lod: levels shrink, and at the distance the pixel rule first picks each one it renders within 35 dB of full detail") {
  for (const LodCase& c : {exg::test::generated_plant_case(), exg::test::lawn_case()}) {
    std::vector<exg::LodLevel> levels;
    REQUIRE(exg::build_lod_levels(c.scene, c.cell, 3, levels).ok());
    REQUIRE(levels.size() >= 2);
    size_t previous = c.scene.size();
    for (const exg::LodLevel& l : levels) {
      CHECK(3 * l.scene.size() <= 2 * previous);
      previous = l.scene.size();
    }
    for (const exg::LodLevel& l : levels) {
      const exg::Camera cam = exg::test::camera_where_cell_spans(c, l.cell, exg::test::kLodPixels, 320, 180);
      const exg::Image full = exg::test::render(c.scene, cam), coarse = exg::test::render(l.scene, cam);
      const double fg = exg::test::psnr(full, coarse, true), all = exg::test::psnr(full, coarse, false);
      MESSAGE(c.name << ": cell " << l.cell << ", " << l.scene.size() << " of " << c.scene.size()
                     << " splats: PSNR against full detail " << all << " dB (covered pixels " << fg << " dB)");
      // Coverage kept: the picture's summed alpha (the merge keeps alpha times area).
      double coverage[2] = {0, 0};
      for (size_t px = 3; px < full.rgba.size(); px += 4) coverage[0] += full.rgba[px], coverage[1] += coarse.rgba[px];
      MESSAGE("  summed alpha " << coverage[1] << " against " << coverage[0]);
      CHECK(coverage[1] >= 0.9 * coverage[0]);
      CHECK(coverage[1] <= 1.1 * coverage[0]);
      // Over the frame, as the issue measures; over the covered pixels alone it
      // is 19-34 dB (measured): edges of sub-pixel detail a merge cannot keep.
      CHECK(all >= 35.0);
      CHECK(fg >= 15.0);
    }
  }
}

TEST_CASE("lod: levels are the same bytes with 1 and 2 threads") {
  const LodCase& c = exg::test::lawn_case();
  std::vector<exg::LodLevel> serial, threaded;
  REQUIRE(exg::build_lod_levels(c.scene, c.cell, 3, serial).ok());
  exg::ThreadPool pool(2);
  REQUIRE(exg::build_lod_levels(c.scene, c.cell, 3, threaded, pool.parallel()).ok());
  REQUIRE(serial.size() == threaded.size());
  for (size_t k = 0; k < serial.size(); ++k) {
    CHECK(serial[k].cell == threaded[k].cell);
    CHECK(serial[k].scene.positions == threaded[k].scene.positions);
    CHECK(serial[k].scene.log_scales == threaded[k].scene.log_scales);
    CHECK(serial[k].scene.rotations == threaded[k].scene.rotations);
    CHECK(serial[k].scene.opacity_logits == threaded[k].scene.opacity_logits);
    CHECK(serial[k].scene.sh == threaded[k].scene.sh);
  }
}
