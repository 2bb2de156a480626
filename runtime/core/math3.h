// Small 3D math for transforms of Gaussians: row-major 3x3 matrices, unit
// quaternions (w, x, y, z) and similarities (uniform scale, rotation, translation).
// Header-only, float, no dependencies.
#pragma once

#include <cmath>

namespace exg {

struct Mat3 {
  float m[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  float operator()(int r, int c) const { return m[r * 3 + c]; }
  float& operator()(int r, int c) { return m[r * 3 + c]; }
};

inline Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j);
  return r;
}

inline Mat3 transpose(const Mat3& a) {
  Mat3 r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r(i, j) = a(j, i);
  return r;
}

inline void mul_vec(const Mat3& a, const float v[3], float out[3]) {
  for (int i = 0; i < 3; ++i) out[i] = a(i, 0) * v[0] + a(i, 1) * v[1] + a(i, 2) * v[2];
}

// Rotation by `angle` radians about a unit axis (Rodrigues).
inline Mat3 axis_angle(const float axis[3], float angle) {
  const float c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  const float x = axis[0], y = axis[1], z = axis[2];
  Mat3 r;
  r.m[0] = t * x * x + c;     r.m[1] = t * x * y - s * z; r.m[2] = t * x * z + s * y;
  r.m[3] = t * x * y + s * z; r.m[4] = t * y * y + c;     r.m[5] = t * y * z - s * x;
  r.m[6] = t * x * z - s * y; r.m[7] = t * y * z + s * x; r.m[8] = t * z * z + c;
  return r;
}

// Quaternion (w, x, y, z) of a proper rotation matrix (Shepperd's method: pick the
// largest diagonal term for numerical stability). Result has w >= 0.
inline void quat_from_mat(const Mat3& r, float q[4]) {
  const float tr = r(0, 0) + r(1, 1) + r(2, 2);
  float w, x, y, z;
  if (tr > 0) {
    const float s = std::sqrt(tr + 1) * 2;
    w = 0.25f * s; x = (r(2, 1) - r(1, 2)) / s; y = (r(0, 2) - r(2, 0)) / s; z = (r(1, 0) - r(0, 1)) / s;
  } else if (r(0, 0) > r(1, 1) && r(0, 0) > r(2, 2)) {
    const float s = std::sqrt(1 + r(0, 0) - r(1, 1) - r(2, 2)) * 2;
    w = (r(2, 1) - r(1, 2)) / s; x = 0.25f * s; y = (r(0, 1) + r(1, 0)) / s; z = (r(0, 2) + r(2, 0)) / s;
  } else if (r(1, 1) > r(2, 2)) {
    const float s = std::sqrt(1 + r(1, 1) - r(0, 0) - r(2, 2)) * 2;
    w = (r(0, 2) - r(2, 0)) / s; x = (r(0, 1) + r(1, 0)) / s; y = 0.25f * s; z = (r(1, 2) + r(2, 1)) / s;
  } else {
    const float s = std::sqrt(1 + r(2, 2) - r(0, 0) - r(1, 1)) * 2;
    w = (r(1, 0) - r(0, 1)) / s; x = (r(0, 2) + r(2, 0)) / s; y = (r(1, 2) + r(2, 1)) / s; z = 0.25f * s;
  }
  const float sign = w < 0 ? -1.0f : 1.0f;
  q[0] = sign * w; q[1] = sign * x; q[2] = sign * y; q[3] = sign * z;
}

// Rotation matrix of a (not necessarily unit) quaternion; a zero quaternion gives identity.
inline Mat3 mat_from_quat(const float qin[4]) {
  const float n = std::sqrt(qin[0] * qin[0] + qin[1] * qin[1] + qin[2] * qin[2] + qin[3] * qin[3]);
  Mat3 r;
  if (!(n > 0)) return r;
  const float w = qin[0] / n, x = qin[1] / n, y = qin[2] / n, z = qin[3] / n;
  r.m[0] = 1 - 2 * (y * y + z * z); r.m[1] = 2 * (x * y - w * z);     r.m[2] = 2 * (x * z + w * y);
  r.m[3] = 2 * (x * y + w * z);     r.m[4] = 1 - 2 * (x * x + z * z); r.m[5] = 2 * (y * z - w * x);
  r.m[6] = 2 * (x * z - w * y);     r.m[7] = 2 * (y * z + w * x);     r.m[8] = 1 - 2 * (x * x + y * y);
  return r;
}

// a * b: the rotation b followed by a.
inline void quat_mul(const float a[4], const float b[4], float out[4]) {
  const float w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const float x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const float y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const float z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  out[0] = w; out[1] = x; out[2] = y; out[3] = z;
}

// p' = scale * R p + t.
struct Similarity {
  Mat3 R;
  float t[3] = {0, 0, 0};
  float scale = 1;

  void apply(const float p[3], float out[3]) const {
    float r[3];
    mul_vec(R, p, r);
    for (int i = 0; i < 3; ++i) out[i] = scale * r[i] + t[i];
  }
  Similarity inverse() const {
    Similarity inv;
    inv.R = transpose(R);
    inv.scale = 1 / scale;
    float rt[3];
    mul_vec(inv.R, t, rt);
    for (int i = 0; i < 3; ++i) inv.t[i] = -inv.scale * rt[i];
    return inv;
  }
  // Row-major 4x4 matrix.
  void to_matrix(float out[16]) const {
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) out[r * 4 + c] = scale * R(r, c);
      out[r * 4 + 3] = t[r];
    }
    out[12] = out[13] = out[14] = 0;
    out[15] = 1;
  }
};

}  // namespace exg
