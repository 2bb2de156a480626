// SH colour against the real SH polynomials written out by hand (double precision),
// in the original 3DGS ordering and signs.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "reference/raster/sh.h"

namespace {

// Y_k(x, y, z) for a unit direction, written independently of the runtime code
// (the z-polynomials use x^2 + y^2 = 1 - z^2).
double hand_basis(int k, double x, double y, double z) {
  switch (k) {
    case 0: return 0.28209479177387814;
    case 1: return -0.4886025119029199 * y;
    case 2: return 0.4886025119029199 * z;
    case 3: return -0.4886025119029199 * x;
    case 4: return 1.0925484305920792 * x * y;
    case 5: return -1.0925484305920792 * y * z;
    case 6: return 0.31539156525252005 * (3.0 * z * z - 1.0);
    case 7: return -1.0925484305920792 * x * z;
    case 8: return 0.5462742152960396 * (x * x - y * y);
    case 9: return -0.5900435899266435 * y * (3.0 * x * x - y * y);
    case 10: return 2.890611442640554 * x * y * z;
    case 11: return -0.4570457994644658 * y * (5.0 * z * z - 1.0);
    case 12: return 0.3731763325901154 * z * (5.0 * z * z - 3.0);
    case 13: return -0.4570457994644658 * x * (5.0 * z * z - 1.0);
    case 14: return 1.445305721320277 * z * (x * x - y * y);
    case 15: return -0.5900435899266435 * x * (x * x - 3.0 * y * y);
  }
  return 0.0;
}

void unit(double x, double y, double z, float out[3]) {
  const double n = std::sqrt(x * x + y * y + z * z);
  out[0] = static_cast<float>(x / n);
  out[1] = static_cast<float>(y / n);
  out[2] = static_cast<float>(z / n);
}

const double kDirs[][3] = {{0, 0, 1}, {1, 0, 0}, {0, -1, 0}, {1, 2, 3}, {-0.3, 0.8, -0.5}, {2, -1, 0.25}};

}  // namespace

TEST_CASE("sh: degree 0 is 0.5 + C0 * dc, clamped at 0 on every channel") {
  const float dir[3] = {0, 0, 1};
  const float dc[3] = {1.0f, -1.0f, -3.0f};
  float rgb[3];
  exg::eval_sh_color(0, dc, dir, rgb);
  CHECK(rgb[0] == doctest::Approx(0.5 + 0.28209479177387814).epsilon(1e-6));
  CHECK(rgb[1] == doctest::Approx(0.5 - 0.28209479177387814).epsilon(1e-6));
  CHECK(rgb[2] == 0.0f);  // 0.5 - 0.846 < 0
  const float negative[3] = {-2.0f, -2.0f, -2.0f};
  exg::eval_sh_color(0, negative, dir, rgb);
  CHECK(rgb[0] == 0.0f);
  CHECK(rgb[1] == 0.0f);
  CHECK(rgb[2] == 0.0f);
  exg::eval_sh_sum(0, negative, dir, rgb);
  CHECK(rgb[1] == doctest::Approx(-2.0 * 0.28209479177387814).epsilon(1e-6));
}

TEST_CASE("sh: hand values on the +z axis") {
  // On +z only Y0, Y2 (C1), Y6 (2 C2[2]) and Y12 (2 C3[3]) are non-zero.
  const float dir[3] = {0, 0, 1};
  std::vector<float> coeffs(16 * 3, 1.0f);  // every coefficient 1 on every channel
  float rgb[3];
  exg::eval_sh_sum(3, coeffs.data(), dir, rgb);
  const double expected = 0.28209479177387814 + 0.4886025119029199 + 2 * 0.31539156525252005 + 2 * 0.3731763325901154;
  for (float v : rgb) CHECK(v == doctest::Approx(expected).epsilon(1e-6));
  exg::eval_sh_sum(1, coeffs.data(), dir, rgb);
  CHECK(rgb[0] == doctest::Approx(0.28209479177387814 + 0.4886025119029199).epsilon(1e-6));
}

TEST_CASE("sh: each basis function matches its polynomial (degrees 1..3)") {
  for (const auto& d : kDirs) {
    float dir[3];
    unit(d[0], d[1], d[2], dir);
    for (int degree = 1; degree <= 3; ++degree) {
      const int count = (degree + 1) * (degree + 1);
      for (int k = 0; k < count; ++k) {
        // Coefficient k is 1 on channel k % 3 only: that channel returns Y_k.
        std::vector<float> coeffs(static_cast<size_t>(count) * 3, 0.0f);
        coeffs[static_cast<size_t>(k) * 3 + k % 3] = 1.0f;
        float rgb[3];
        exg::eval_sh_sum(degree, coeffs.data(), dir, rgb);
        CAPTURE(k);
        CAPTURE(degree);
        CHECK(rgb[k % 3] == doctest::Approx(hand_basis(k, dir[0], dir[1], dir[2])).epsilon(1e-5));
        CHECK(rgb[(k + 1) % 3] == 0.0f);
        float basis[16];
        exg::sh_basis(degree, dir, basis);
        CHECK(basis[k] == doctest::Approx(hand_basis(k, dir[0], dir[1], dir[2])).epsilon(1e-5));
      }
    }
  }
}

TEST_CASE("sh: random coefficients, degrees 0..3, sum + 0.5 clamped per channel") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (const auto& d : kDirs) {
    float dir[3];
    unit(d[0], d[1], d[2], dir);
    std::vector<float> coeffs(48);
    for (float& c : coeffs) c = u(rng);
    for (int degree = 0; degree <= 3; ++degree) {
      float rgb[3];
      exg::eval_sh_color(degree, coeffs.data(), dir, rgb);
      for (int c = 0; c < 3; ++c) {
        double sum = 0.5;
        for (int k = 0; k < (degree + 1) * (degree + 1); ++k) sum += hand_basis(k, dir[0], dir[1], dir[2]) * coeffs[k * 3 + c];
        CHECK(rgb[c] == doctest::Approx(sum < 0 ? 0.0 : sum).epsilon(1e-5));
      }
    }
  }
}
