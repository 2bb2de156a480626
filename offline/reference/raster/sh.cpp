#include "reference/raster/sh.h"

#include <algorithm>

namespace exg {

// Each basis value is formed with the same operation order as the original
// computeColorFromSH, and the sum below adds terms in the same order, so the
// result matches that code bit for bit when FMA contraction is off.
void sh_basis(int degree, const float dir[3], float* out) {
  degree = std::min(std::max(degree, 0), 3);
  out[0] = kShC0;
  if (degree < 1) return;
  const float x = dir[0], y = dir[1], z = dir[2];
  out[1] = -(kShC1 * y);
  out[2] = kShC1 * z;
  out[3] = -(kShC1 * x);
  if (degree < 2) return;
  const float xx = x * x, yy = y * y, zz = z * z;
  const float xy = x * y, yz = y * z, xz = x * z;
  out[4] = kShC2[0] * xy;
  out[5] = kShC2[1] * yz;
  out[6] = kShC2[2] * (2.0f * zz - xx - yy);
  out[7] = kShC2[3] * xz;
  out[8] = kShC2[4] * (xx - yy);
  if (degree < 3) return;
  out[9] = kShC3[0] * y * (3.0f * xx - yy);
  out[10] = kShC3[1] * xy * z;
  out[11] = kShC3[2] * y * (4.0f * zz - xx - yy);
  out[12] = kShC3[3] * z * (2.0f * zz - 3.0f * xx - 3.0f * yy);
  out[13] = kShC3[4] * x * (4.0f * zz - xx - yy);
  out[14] = kShC3[5] * z * (xx - yy);
  out[15] = kShC3[6] * x * (xx - 3.0f * yy);
}

void eval_sh_sum(int degree, const float* coeffs, const float dir[3], float out_rgb[3]) {
  degree = std::min(std::max(degree, 0), 3);
  float basis[16];
  sh_basis(degree, dir, basis);
  const int count = sh_coeff_count(degree);
  for (int c = 0; c < 3; ++c) {
    float sum = basis[0] * coeffs[c];
    for (int k = 1; k < count; ++k) sum = sum + basis[k] * coeffs[k * 3 + c];
    out_rgb[c] = sum;
  }
}

void eval_sh_color(int degree, const float* coeffs, const float dir[3], float out_rgb[3]) {
  eval_sh_sum(degree, coeffs, dir, out_rgb);
  for (int c = 0; c < 3; ++c) out_rgb[c] = std::max(out_rgb[c] + 0.5f, 0.0f);
}

}  // namespace exg
