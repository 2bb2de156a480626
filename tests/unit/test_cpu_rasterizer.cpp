// The CPU reference rasterizer against analytic values of the original 3DGS
// tile-rasterizer semantics (sdk/docs/rendering.md section 1).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "reference/raster/cpu_rasterizer.h"
#include "util/thread_pool.h"

namespace {

constexpr double kC0 = 0.28209479177387814;

struct TestGaussian {
  float pos[3];
  float scale[3];                // linear
  float quat[4] = {1, 0, 0, 0};  // w x y z
  float opacity_logit = 0;
  float rgb[3] = {0.5f, 0.5f, 0.5f};  // displayed colour (SH0)
};

float logit(double o) { return static_cast<float>(std::log(o / (1.0 - o))); }

exg::GaussianScene make_scene(const std::vector<TestGaussian>& gs) {
  exg::GaussianScene s;
  s.resize(gs.size());
  for (size_t i = 0; i < gs.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      s.positions[3 * i + k] = gs[i].pos[k];
      s.log_scales[3 * i + k] = std::log(gs[i].scale[k]);
      s.sh[3 * i + k] = static_cast<float>((gs[i].rgb[k] - 0.5) / kC0);
    }
    for (int k = 0; k < 4; ++k) s.rotations[4 * i + k] = gs[i].quat[k];
    s.opacity_logits[i] = gs[i].opacity_logit;
  }
  return s;
}

// Identity pose, principal point on the integer pixel (size/2, size/2).
exg::Camera square_camera(int size, float focal) {
  exg::Camera c;
  c.width = size;
  c.height = size;
  c.fx = c.fy = focal;
  c.cx = c.cy = static_cast<float>(size / 2);
  return c;
}

exg::Image render(const exg::GaussianScene& scene, const exg::Camera& cam, const exg::RasterSettings& s = {}) {
  exg::Image img;
  const exg::Status st = exg::render_reference(scene, cam, s, exg::Parallel{}, img);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return img;
}

double total_alpha(const exg::Image& img) {
  double sum = 0;
  for (size_t i = 3; i < img.rgba.size(); i += 4) sum += img.rgba[i];
  return sum;
}

}  // namespace

TEST_CASE("raster: single isotropic Gaussian, peak and footprint") {
  const exg::Camera cam = square_camera(64, 100.0f);
  const double o = 0.8, s = 0.1, z = 4.0;
  TestGaussian g{{0, 0, static_cast<float>(z)}, {0.1f, 0.1f, 0.1f}};
  g.opacity_logit = logit(o);
  g.rgb[0] = 0.9f;
  g.rgb[1] = 0.5f;
  g.rgb[2] = 0.2f;
  const exg::Image img = render(make_scene({g}), cam);
  const double sigma2 = std::pow(100.0 * s / z, 2) + 0.3;
  const float* peak = img.pixel(32, 32);
  for (int c = 0; c < 3; ++c) CHECK(peak[c] == doctest::Approx(o * g.rgb[c]).epsilon(1e-6));
  CHECK(peak[3] == doctest::Approx(o).epsilon(1e-6));
  int drawn = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const double r2 = (x - 32) * (x - 32) + (y - 32) * (y - 32);
      const double alpha = o * std::exp(-0.5 * r2 / sigma2);
      const float* p = img.pixel(x, y);
      CAPTURE(x);
      CAPTURE(y);
      if (alpha < 1.0 / 255 * (1 - 1e-4)) {
        CHECK(p[3] == 0.0f);
        CHECK(p[0] == 0.0f);
      } else if (alpha > 1.0 / 255 * (1 + 1e-4)) {
        ++drawn;
        CHECK(p[3] == doctest::Approx(alpha).epsilon(1e-5));
        CHECK(p[0] == doctest::Approx(alpha * g.rgb[0]).epsilon(1e-5));
      }
    }
  }
  CHECK(drawn > 150);  // r < 8.35 px: about 219 pixels
  CHECK(img.pixel(40, 32)[3] > 0.0f);   // r = 8: alpha 0.006
  CHECK(img.pixel(41, 32)[3] == 0.0f);  // r = 9: alpha 0.0029 < 1/255
}

TEST_CASE("raster: preprocess radius and tiles; whole tiles are evaluated beyond the radius") {
  const exg::Camera cam = square_camera(64, 100.0f);
  TestGaussian g{{0, 0, 4}, {0.1f, 0.1f, 0.1f}};
  g.opacity_logit = 8.0f;  // 0.99966: alpha clamps to 0.99
  const exg::GaussianScene scene = make_scene({g});
  const exg::ProjectedGaussian pg = exg::preprocess_gaussian(scene, 0, cam, {});
  REQUIRE(pg.visible());
  // lambda_max = 6.55 + sqrt(0.1) -> radius ceil(3 * 2.6203) = 8; tiles (32 -+ 8) -> [1, 3).
  CHECK(pg.radius == 8);
  CHECK(pg.tile_min[0] == 1);
  CHECK(pg.tile_max[0] == 3);
  CHECK(pg.tile_min[1] == 1);
  CHECK(pg.tile_max[1] == 3);
  CHECK(pg.mean[0] == 32.0f);
  CHECK(pg.depth == 4.0f);
  const exg::Image img = render(scene, cam);
  // Pixel (40, 33) is 8.06 px away (> radius), in touched tile (2, 2), alpha 0.0069.
  const double expected = 1.0 / (1.0 + std::exp(-8.0)) * std::exp(-0.5 * 65.0 / 6.55);
  CHECK(img.pixel(40, 33)[3] == doctest::Approx(expected).epsilon(1e-5));
  CHECK(img.pixel(32, 32)[3] == doctest::Approx(0.99).epsilon(1e-6));
}

TEST_CASE("raster: preprocess matches an independent double computation") {
  exg::Camera cam = exg::Camera::with_fov(96, 64, 0.9f);
  const float eye[3] = {1.0f, -0.5f, -3.0f}, target[3] = {0, 0, 0}, up[3] = {0, -1, 0};
  cam.look_at(eye, target, up);
  exg::GaussianScene scene;
  scene.sh_degree = 1;
  scene.resize(2);
  const float pos[2][3] = {{0.2f, -0.3f, 0.4f}, {3.5f, 0.4f, 0.5f}};  // the second beyond 1.3 tan(fov/2)
  const float log_scale[3] = {std::log(0.05f), std::log(0.2f), std::log(0.01f)};
  const float quat[4] = {0.9f, 0.3f, -0.2f, 0.4f};  // not unit length
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < 3; ++k) {
      scene.positions[3 * i + k] = pos[i][k];
      scene.log_scales[3 * i + k] = log_scale[k];
    }
    for (int k = 0; k < 4; ++k) scene.rotations[4 * i + k] = quat[k];
    scene.opacity_logits[i] = 0.4f;
    for (int k = 0; k < 12; ++k) scene.sh[12 * i + k] = 0.0f;
    scene.sh[12 * i + 1 * 3 + 0] = 0.7f;  // red: coefficient of -C1 * y
  }
  for (bool aa : {false, true}) {
    exg::RasterSettings settings;
    settings.antialiased = aa;
    for (int i = 0; i < 2; ++i) {
      const exg::ProjectedGaussian g = exg::preprocess_gaussian(scene, static_cast<size_t>(i), cam, settings);
      double pv[3];
      for (int r = 0; r < 3; ++r) pv[r] = cam.R[r * 3] * pos[i][0] + cam.R[r * 3 + 1] * pos[i][1] + cam.R[r * 3 + 2] * pos[i][2] + cam.t[r];
      // Rotation from the normalised quaternion, Sigma = R diag(s^2) R^T.
      const double n = std::sqrt(0.81 + 0.09 + 0.04 + 0.16);
      const double w = 0.9 / n, x = 0.3 / n, y = -0.2 / n, z = 0.4 / n;
      const double Rq[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                               {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                               {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
      const double s2[3] = {0.05 * 0.05, 0.2 * 0.2, 0.01 * 0.01};
      double sigma[3][3];
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) sigma[a][b] = Rq[a][0] * s2[0] * Rq[b][0] + Rq[a][1] * s2[1] * Rq[b][1] + Rq[a][2] * s2[2] * Rq[b][2];
      const double limx = 1.3 * 0.5 * 96 / cam.fx, limy = 1.3 * 0.5 * 64 / cam.fy;
      const double tx = std::fmin(limx, std::fmax(-limx, pv[0] / pv[2])) * pv[2];
      const double ty = std::fmin(limy, std::fmax(-limy, pv[1] / pv[2])) * pv[2];
      const double J[2][3] = {{cam.fx / pv[2], 0, -cam.fx * tx / (pv[2] * pv[2])}, {0, cam.fy / pv[2], -cam.fy * ty / (pv[2] * pv[2])}};
      double T[2][3];  // J W
      for (int r = 0; r < 2; ++r)
        for (int k = 0; k < 3; ++k) T[r][k] = J[r][0] * cam.R[k] + J[r][1] * cam.R[3 + k] + J[r][2] * cam.R[6 + k];
      double cov[2][2] = {{0, 0}, {0, 0}};
      for (int r = 0; r < 2; ++r)
        for (int q = 0; q < 2; ++q)
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) cov[r][q] += T[r][a] * sigma[a][b] * T[q][b];
      const double det_raw = cov[0][0] * cov[1][1] - cov[0][1] * cov[0][1];
      cov[0][0] += 0.3;
      cov[1][1] += 0.3;
      const double det = cov[0][0] * cov[1][1] - cov[0][1] * cov[0][1];
      CAPTURE(i);
      CAPTURE(aa);
      CHECK(g.depth == doctest::Approx(pv[2]).epsilon(1e-6));
      CHECK(g.mean[0] == doctest::Approx(cam.fx * pv[0] / pv[2] + cam.cx).epsilon(1e-5));
      CHECK(g.mean[1] == doctest::Approx(cam.fy * pv[1] / pv[2] + cam.cy).epsilon(1e-5));
      CHECK(g.cov2d[0] == doctest::Approx(cov[0][0]).epsilon(1e-4));
      CHECK(g.cov2d[1] == doctest::Approx(cov[0][1]).epsilon(1e-4));
      CHECK(g.cov2d[2] == doctest::Approx(cov[1][1]).epsilon(1e-4));
      CHECK(g.conic[0] == doctest::Approx(cov[1][1] / det).epsilon(1e-4));
      CHECK(g.conic[1] == doctest::Approx(-cov[0][1] / det).epsilon(1e-4));
      CHECK(g.conic[2] == doctest::Approx(cov[0][0] / det).epsilon(1e-4));
      const double mid = 0.5 * (cov[0][0] + cov[1][1]);
      const double lmax = mid + std::sqrt(std::fmax(0.1, mid * mid - det));
      CHECK(g.radius == static_cast<int>(std::ceil(3 * std::sqrt(lmax))));
      const double o = 1 / (1 + std::exp(-0.4)) * (aa ? std::sqrt(det_raw / det) : 1.0);
      CHECK(g.opacity == doctest::Approx(o).epsilon(1e-5));
      if (i == 0) {
        REQUIRE(g.visible());
        // SH direction from the camera centre (eye) to the mean; red = 0.5 - C1 * y * 0.7.
        const double d[3] = {pos[i][0] - eye[0], pos[i][1] - eye[1], pos[i][2] - eye[2]};
        const double dy = d[1] / std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        CHECK(g.color[0] == doctest::Approx(0.5 - 0.4886025119029199 * dy * 0.7).epsilon(1e-5));
        CHECK(g.color[1] == doctest::Approx(0.5).epsilon(1e-6));
      } else {
        CHECK(pv[0] / pv[2] > limx);  // the clamp was exercised
      }
    }
  }
}

TEST_CASE("raster: a thin ellipse deposits the same alpha rotated 0, 45 and 90 degrees") {
  const exg::Camera cam = square_camera(128, 100.0f);
  const double pi = 3.14159265358979323846;
  double sums[3];
  const double angles[3] = {0.0, 45.0, 90.0};
  for (int k = 0; k < 3; ++k) {
    const double half = 0.5 * angles[k] * pi / 180.0;
    TestGaussian g{{0, 0, 4}, {0.4f, 0.02f, 0.02f}};  // 10 px by 0.74 px (with the 0.3 low-pass)
    g.quat[0] = static_cast<float>(std::cos(half));
    g.quat[3] = static_cast<float>(std::sin(half));  // about the optical axis
    g.opacity_logit = 0.0f;                           // opacity 0.5
    const exg::Image img = render(make_scene({g}), cam);
    sums[k] = total_alpha(img);
    if (k == 1) {
      // Major axis along image (+1, +1): x right, y down.
      CHECK(img.pixel(64 + 5, 64 + 5)[3] > 0.3f);
      CHECK(img.pixel(64 + 5, 64 - 5)[3] == 0.0f);
    }
  }
  const double analytic = 2 * pi * std::sqrt(100.3) * std::sqrt(0.55) * 0.5;
  for (double s : sums) CHECK(s == doctest::Approx(analytic).epsilon(0.02));
  CHECK(sums[1] == doctest::Approx(sums[0]).epsilon(0.005));
  CHECK(sums[2] == doctest::Approx(sums[0]).epsilon(0.005));
}

TEST_CASE("raster: near plane cull at view z <= 0.2") {
  const exg::Camera cam = square_camera(32, 50.0f);
  for (float z : {0.2f, 0.1f, -1.0f}) {
    TestGaussian g{{0, 0, z}, {0.001f, 0.001f, 0.001f}};
    g.opacity_logit = 4.0f;
    const exg::GaussianScene scene = make_scene({g});
    CHECK(exg::preprocess_gaussian(scene, 0, cam, {}).cull == exg::CullReason::near_plane);
    CHECK(total_alpha(render(scene, cam)) == 0.0);
  }
  TestGaussian g{{0, 0, 0.21f}, {0.001f, 0.001f, 0.001f}};
  g.opacity_logit = 4.0f;
  const exg::GaussianScene scene = make_scene({g});
  CHECK(exg::preprocess_gaussian(scene, 0, cam, {}).visible());
  CHECK(render(scene, cam).pixel(16, 16)[3] > 0.9f);
}

TEST_CASE("raster: front to back, the nearer opaque Gaussian wins regardless of input order") {
  const exg::Camera cam = square_camera(48, 60.0f);
  TestGaussian red{{0, 0, 2}, {0.2f, 0.2f, 0.2f}};
  red.opacity_logit = 8.0f;
  red.rgb[0] = 1.0f;
  red.rgb[1] = red.rgb[2] = 0.0f;
  TestGaussian green{{0.05f, 0, 3}, {0.6f, 0.6f, 0.6f}};
  green.opacity_logit = 8.0f;
  green.rgb[1] = 1.0f;
  green.rgb[0] = green.rgb[2] = 0.0f;
  const exg::Image a = render(make_scene({red, green}), cam);
  const exg::Image b = render(make_scene({green, red}), cam);
  REQUIRE(a.rgba.size() == b.rgba.size());
  CHECK(std::memcmp(a.rgba.data(), b.rgba.data(), a.rgba.size() * sizeof(float)) == 0);
  const float* p = a.pixel(24, 24);
  CHECK(p[0] == doctest::Approx(0.99).epsilon(1e-6));
  CHECK(p[1] < 1e-6f);  // T would drop below 1e-4: green is never added
  // Where only green covers (22 px from red's centre: red's alpha < 1/255) green shows.
  CHECK(a.pixel(24 + 22, 24)[1] > 0.1f);
  CHECK(a.pixel(24 + 22, 24)[0] < 1e-6f);
}

TEST_CASE("raster: background and the transmittance stop") {
  const exg::Camera cam = square_camera(32, 50.0f);
  exg::RasterSettings settings;
  settings.background[0] = 0.2f;
  settings.background[1] = 0.4f;
  settings.background[2] = 0.6f;
  SUBCASE("empty scene is the background with alpha 0") {
    const exg::Image img = render(exg::GaussianScene{}, cam, settings);
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const float* p = img.pixel(x, y);
        CHECK((p[0] == 0.2f && p[1] == 0.4f && p[2] == 0.6f && p[3] == 0.0f));
      }
  }
  SUBCASE("opacity 0.5 layers: 13 are added, the 14th would take T below 1e-4") {
    std::vector<TestGaussian> layers;
    for (int k = 0; k < 20; ++k) {
      TestGaussian g{{0, 0, 2.0f + 0.1f * static_cast<float>(k)}, {0.05f, 0.05f, 0.05f}};
      g.opacity_logit = 0.0f;  // sigmoid(0) = 0.5 exactly
      const float c = k < 13 ? 0.5f : 3.0f;
      g.rgb[0] = g.rgb[1] = g.rgb[2] = c;
      layers.push_back(g);
    }
    std::vector<TestGaussian> shuffled(layers.rbegin(), layers.rend());
    const exg::GaussianScene scene = make_scene(shuffled);
    // The 0.5 colour is exact: (0.5 - 0.5) / C0 = 0.
    REQUIRE(exg::preprocess_gaussian(scene, 19, cam, settings).color[0] == 0.5f);
    const exg::Image img = render(scene, cam, settings);
    const float* p = img.pixel(16, 16);
    // C = 0.25 * (1 + 1/2 + ... + 2^-12) = 0.5 - 2^-14, T = 2^-13: all exact in float.
    const double T = std::ldexp(1.0, -13);
    for (int c = 0; c < 3; ++c) CHECK(p[c] == doctest::Approx(0.5 - std::ldexp(1.0, -14) + T * settings.background[c]).epsilon(1e-7));
    CHECK(p[3] == doctest::Approx(1.0 - T).epsilon(1e-7));
  }
  SUBCASE("alpha 0.99 then anything: only the first is added") {
    TestGaussian front{{0, 0, 2}, {0.05f, 0.05f, 0.05f}};
    front.opacity_logit = 9.0f;
    front.rgb[0] = 1.0f;
    front.rgb[1] = front.rgb[2] = 0.0f;
    TestGaussian back{{0, 0, 3}, {0.05f, 0.05f, 0.05f}};
    back.opacity_logit = 9.0f;
    back.rgb[0] = back.rgb[1] = back.rgb[2] = 1.0f;
    const exg::Image img = render(make_scene({back, front}), cam, settings);
    const float* p = img.pixel(16, 16);
    const float T = 1.0f - 0.99f;
    CHECK(p[0] == doctest::Approx(0.99f + T * 0.2f).epsilon(1e-6));
    CHECK(p[1] == doctest::Approx(T * 0.4f).epsilon(1e-6));
    CHECK(p[2] == doctest::Approx(T * 0.6f).epsilon(1e-6));
  }
}

TEST_CASE("raster: same image bits with 1 and 2 threads on a random SH3 scene") {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  exg::GaussianScene scene;
  scene.sh_degree = 3;
  scene.resize(4000);
  for (size_t i = 0; i < scene.size(); ++i) {
    scene.positions[3 * i + 0] = 1.5f * u(rng);
    scene.positions[3 * i + 1] = 1.0f * u(rng);
    scene.positions[3 * i + 2] = 1.5f * u(rng);
    for (int k = 0; k < 3; ++k) scene.log_scales[3 * i + k] = -3.5f + 1.5f * u(rng);
    for (int k = 0; k < 4; ++k) scene.rotations[4 * i + k] = u(rng);
    scene.opacity_logits[i] = 3.0f * u(rng);
    for (int k = 0; k < 48; ++k) scene.sh[48 * i + k] = (k < 3 ? 1.0f : 0.3f) * u(rng);
  }
  exg::Camera cam = exg::Camera::with_fov(203, 150, 0.8f);  // partial tiles on both axes
  const float eye[3] = {0.5f, -0.8f, -4.0f}, target[3] = {0, 0, 0}, up[3] = {0, -1, 0};
  cam.look_at(eye, target, up);
  exg::RasterSettings settings;
  settings.background[2] = 0.25f;
  exg::Image serial, one, two;
  REQUIRE(exg::render_reference(scene, cam, settings, exg::Parallel{}, serial).ok());
  {
    exg::ThreadPool pool(1);
    REQUIRE(exg::render_reference(scene, cam, settings, pool.parallel(), one).ok());
  }
  {
    exg::ThreadPool pool(2);
    REQUIRE(exg::render_reference(scene, cam, settings, pool.parallel(), two).ok());
    exg::Image again;
    REQUIRE(exg::render_reference(scene, cam, settings, pool.parallel(), again).ok());
    CHECK(std::memcmp(two.rgba.data(), again.rgba.data(), two.rgba.size() * sizeof(float)) == 0);
  }
  REQUIRE(serial.rgba.size() == 203u * 150u * 4u);
  CHECK(std::memcmp(serial.rgba.data(), one.rgba.data(), serial.rgba.size() * sizeof(float)) == 0);
  CHECK(std::memcmp(serial.rgba.data(), two.rgba.data(), serial.rgba.size() * sizeof(float)) == 0);
  CHECK(total_alpha(serial) > 1000.0);  // the scene is actually drawn
}

TEST_CASE("raster: bad input is an invalid_argument error") {
  const exg::GaussianScene good = make_scene({TestGaussian{{0, 0, 2}, {0.1f, 0.1f, 0.1f}}});
  exg::Image img;
  auto check_invalid = [&](const exg::GaussianScene& scene, const exg::Camera& cam, const exg::RasterSettings& s) {
    const exg::Status st = exg::render_reference(scene, cam, s, exg::Parallel{}, img);
    CHECK(st.code() == exg::StatusCode::invalid_argument);
    CHECK(!st.message().empty());
    std::vector<exg::ProjectedGaussian> pre;
    CHECK(exg::preprocess_scene(scene, cam, s, exg::Parallel{}, pre).code() == exg::StatusCode::invalid_argument);
  };
  const exg::Camera cam = square_camera(32, 50.0f);
  exg::Camera zero = cam;
  zero.width = 0;
  check_invalid(good, zero, {});
  exg::Camera no_focal = cam;
  no_focal.fx = 0.0f;
  check_invalid(good, no_focal, {});
  exg::Camera nan_pose = cam;
  nan_pose.t[2] = std::nanf("");
  check_invalid(good, nan_pose, {});
  exg::GaussianScene broken = good;
  broken.positions.pop_back();
  check_invalid(broken, cam, {});
  broken = good;
  broken.sh.push_back(0.0f);
  check_invalid(broken, cam, {});
  exg::RasterSettings bad_degree;
  bad_degree.max_sh_degree = 4;
  check_invalid(good, cam, bad_degree);
  CHECK(exg::render_reference(good, cam, {}, exg::Parallel{}, img).ok());
}
