// Placement of generated Gaussians: a similarity applied to a scene (positions,
// rotations, log-scales, SH bands rotated) renders exactly like the original
// seen through the correspondingly moved camera.
#include <doctest/doctest.h>

#include <cmath>

#include "generate/assemble/transform_scene.h"
#include "reference/raster/cpu_rasterizer.h"
#include "support/scene_fixtures.h"

using namespace exg;

namespace {

double psnr(const Image& a, const Image& b) {
  double se = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4)
    for (int c = 0; c < 3; ++c) {
      const double d = static_cast<double>(a.rgba[i + c]) - b.rgba[i + c];
      se += d * d;
    }
  const double mse = se / static_cast<double>(3 * a.rgba.size() / 4);
  return mse == 0 ? 200.0 : 10.0 * std::log10(1.0 / mse);
}

}  // namespace

TEST_CASE("assemble: a placed scene renders as the original through the moved camera (SH degree 0..3)") {
  for (int degree = 0; degree <= 3; ++degree) {
    GaussianScene scene = test::random_scene(400, degree, 0, 17u + static_cast<uint32_t>(degree));
    for (size_t i = 0; i < scene.size(); ++i) scene.positions[3 * i + 2] += 4.0f;  // in front of the camera
    Camera cam = Camera::with_fov(160, 120, 0.9f);
    const float eye[3] = {0.3f, -0.2f, -0.5f}, target[3] = {0, 0, 4}, up[3] = {0, -1, 0};
    cam.look_at(eye, target, up);
    Image original;
    REQUIRE(render_reference(scene, cam, RasterSettings(), Parallel{}, original).ok());

    Similarity xf;
    const float axis[3] = {0.48f, 0.6f, 0.64f};
    xf.R = axis_angle(axis, 1.1f);
    xf.t[0] = 3, xf.t[1] = -1, xf.t[2] = 2;
    xf.scale = 1.7f;
    GaussianScene placed = scene;
    transform_scene(xf, placed);
    // camera' = camera o xf^-1, scaled by s (uniform scaling of camera space does not change the picture).
    Camera moved = cam;
    Mat3 rc;
    for (int k = 0; k < 9; ++k) rc.m[k] = cam.R[k];
    const Mat3 r2 = mul(rc, transpose(xf.R));
    float rt[3];
    mul_vec(r2, xf.t, rt);
    for (int k = 0; k < 9; ++k) moved.R[k] = r2.m[k];
    for (int a = 0; a < 3; ++a) moved.t[a] = xf.scale * cam.t[a] - rt[a];
    Image seen;
    REQUIRE(render_reference(placed, moved, RasterSettings(), Parallel{}, seen).ok());
    const double p = psnr(original, seen);
    MESSAGE("SH degree " << degree << ": PSNR " << p << " dB");
    CHECK(p > 50.0);
    // Without rotating the SH bands the view-dependent colour would be wrong.
    if (degree > 0) {
      GaussianScene unrotated = placed;
      for (size_t i = 0; i < unrotated.size(); ++i)
        for (int k = 1; k < unrotated.sh_coeffs(); ++k)
          for (int c = 0; c < 3; ++c)
            unrotated.sh[(i * static_cast<size_t>(unrotated.sh_coeffs()) + static_cast<size_t>(k)) * 3 + c] =
                scene.sh[(i * static_cast<size_t>(scene.sh_coeffs()) + static_cast<size_t>(k)) * 3 + c];
      Image wrong;
      REQUIRE(render_reference(unrotated, moved, RasterSettings(), Parallel{}, wrong).ok());
      CHECK(psnr(original, wrong) < p - 10.0);
    }
  }
}
