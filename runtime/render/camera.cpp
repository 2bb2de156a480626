#include "render/camera.h"

#include <cmath>

namespace exg {

void Camera::position(float out[3]) const {
  for (int i = 0; i < 3; ++i) out[i] = -(R[0 * 3 + i] * t[0] + R[1 * 3 + i] * t[1] + R[2 * 3 + i] * t[2]);
}

Camera Camera::with_fov(int w, int h, float fov_y) {
  Camera c;
  c.width = w;
  c.height = h;
  c.fy = 0.5f * static_cast<float>(h) / std::tan(0.5f * fov_y);
  c.fx = c.fy;
  c.cx = 0.5f * static_cast<float>(w - 1);
  c.cy = 0.5f * static_cast<float>(h - 1);
  return c;
}

static void normalize3(float v[3]) {
  const float n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  if (n > 0) {
    v[0] /= n;
    v[1] /= n;
    v[2] /= n;
  }
}

static void cross3(const float a[3], const float b[3], float out[3]) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

void Camera::look_at(const float eye[3], const float target[3], const float up[3]) {
  float z[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};  // forward
  normalize3(z);
  float down[3] = {-up[0], -up[1], -up[2]};
  float x[3];
  cross3(down, z, x);  // right = down x forward (x = y cross z for a right-handed frame)
  normalize3(x);
  float y[3];
  cross3(z, x, y);  // down
  for (int i = 0; i < 3; ++i) {
    R[0 * 3 + i] = x[i];
    R[1 * 3 + i] = y[i];
    R[2 * 3 + i] = z[i];
  }
  for (int r = 0; r < 3; ++r) t[r] = -(R[r * 3 + 0] * eye[0] + R[r * 3 + 1] * eye[1] + R[r * 3 + 2] * eye[2]);
}

}  // namespace exg
