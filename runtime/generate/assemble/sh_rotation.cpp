// Each band's matrix M solves  sum_m c'_m Y_m(d) = sum_m c_m Y_m(R^T d)  for all d.
// Evaluating both sides at a fixed set of generic directions gives A c' = B c;
// M = (A^T A)^-1 A^T B is exact (up to rounding) because each band's space is
// closed under rotation. Computed in double, stored in float.
#include "generate/assemble/sh_rotation.h"

#include <cmath>

namespace exg {
namespace {

constexpr int kDirections = 16;

// Real SH basis of bands 1..3 with the 3DGS signs and ordering, in double.
void basis(const double d[3], double out[15]) {
  const double x = d[0], y = d[1], z = d[2];
  const double C1 = 0.4886025119029199;
  out[0] = -C1 * y;
  out[1] = C1 * z;
  out[2] = -C1 * x;
  const double xx = x * x, yy = y * y, zz = z * z;
  out[3] = 1.0925484305920792 * x * y;
  out[4] = -1.0925484305920792 * y * z;
  out[5] = 0.31539156525252005 * (2 * zz - xx - yy);
  out[6] = -1.0925484305920792 * x * z;
  out[7] = 0.5462742152960396 * (xx - yy);
  out[8] = -0.5900435899266435 * y * (3 * xx - yy);
  out[9] = 2.890611442640554 * x * y * z;
  out[10] = -0.4570457994644658 * y * (4 * zz - xx - yy);
  out[11] = 0.3731763325901154 * z * (2 * zz - 3 * xx - 3 * yy);
  out[12] = -0.4570457994644658 * x * (4 * zz - xx - yy);
  out[13] = 1.445305721320277 * z * (xx - yy);
  out[14] = -0.5900435899266435 * x * (xx - 3 * yy);
}

// Generic unit directions (golden-angle spiral): no symmetry that would make A singular.
void direction(int i, double d[3]) {
  const double golden = 2.399963229728653;
  const double z = 1.0 - 2.0 * (i + 0.5) / kDirections;
  const double r = std::sqrt(1.0 - z * z);
  d[0] = r * std::cos(golden * i + 0.3);
  d[1] = r * std::sin(golden * i + 0.3);
  d[2] = z;
}

// Solves the n x n system G X = H (n <= 7, G symmetric positive definite) by
// Gauss-Jordan with partial pivoting; H is n x n, overwritten with X.
void solve(int n, double G[7][7], double H[7][7]) {
  for (int col = 0; col < n; ++col) {
    int piv = col;
    for (int r = col + 1; r < n; ++r)
      if (std::fabs(G[r][col]) > std::fabs(G[piv][col])) piv = r;
    for (int c = 0; c < n; ++c) {
      std::swap(G[col][c], G[piv][c]);
      std::swap(H[col][c], H[piv][c]);
    }
    const double inv = 1.0 / G[col][col];
    for (int c = 0; c < n; ++c) {
      G[col][c] *= inv;
      H[col][c] *= inv;
    }
    for (int r = 0; r < n; ++r) {
      if (r == col) continue;
      const double f = G[r][col];
      for (int c = 0; c < n; ++c) {
        G[r][c] -= f * G[col][c];
        H[r][c] -= f * H[col][c];
      }
    }
  }
}

}  // namespace

ShRotation make_sh_rotation(const Mat3& R) {
  double A[kDirections][15], B[kDirections][15];
  for (int i = 0; i < kDirections; ++i) {
    double d[3], rd[3];
    direction(i, d);
    for (int r = 0; r < 3; ++r) rd[r] = R(0, r) * d[0] + R(1, r) * d[1] + R(2, r) * d[2];  // R^T d
    basis(d, A[i]);
    basis(rd, B[i]);
  }
  ShRotation out{};
  float* dst[3] = {out.band1, out.band2, out.band3};
  int first = 0;
  for (int band = 1; band <= 3; ++band) {
    const int n = 2 * band + 1;
    double G[7][7] = {}, H[7][7] = {};
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int i = 0; i < kDirections; ++i) {
          G[a][b] += A[i][first + a] * A[i][first + b];
          H[a][b] += A[i][first + a] * B[i][first + b];
        }
    solve(n, G, H);
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) dst[band - 1][a * n + b] = static_cast<float>(H[a][b]);
    first += n;
  }
  return out;
}

void rotate_sh(const ShRotation& rot, int degree, float* coeffs) {
  const float* mats[3] = {rot.band1, rot.band2, rot.band3};
  for (int band = 1; band <= degree && band <= 3; ++band) {
    const int n = 2 * band + 1, first = band * band;
    const float* M = mats[band - 1];
    for (int c = 0; c < 3; ++c) {
      float in[7], out[7];
      for (int m = 0; m < n; ++m) in[m] = coeffs[(first + m) * 3 + c];
      for (int a = 0; a < n; ++a) {
        float s = 0;
        for (int b = 0; b < n; ++b) s += M[a * n + b] * in[b];
        out[a] = s;
      }
      for (int m = 0; m < n; ++m) coeffs[(first + m) * 3 + c] = out[m];
    }
  }
}

}  // namespace exg
