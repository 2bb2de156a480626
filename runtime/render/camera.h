// Pinhole camera with the original 3DGS conventions: camera space is x right,
// y down, z forward (OpenCV/COLMAP); pixel (i, j) has its centre at the integer
// coordinates (i, j), so a centred principal point is ((W-1)/2, (H-1)/2).
#pragma once

#include <cstdint>

namespace exg {

struct Camera {
  int width = 0;
  int height = 0;
  float fx = 0, fy = 0;  // focal lengths in pixels
  float cx = 0, cy = 0;  // principal point, pixel-centre-at-integer convention
  // World -> camera: p_cam = R * p_world + t, R row-major.
  float R[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  float t[3] = {0, 0, 0};

  float tan_half_fov_x() const { return 0.5f * static_cast<float>(width) / fx; }
  float tan_half_fov_y() const { return 0.5f * static_cast<float>(height) / fy; }
  // Camera centre in world space: -R^T t.
  void position(float out[3]) const;
  // Camera with a vertical field of view (radians) and centred principal point.
  static Camera with_fov(int width, int height, float fov_y);
  // Places the camera at eye looking at target; `up` is the world direction that
  // should appear up on screen (the camera's -y).
  void look_at(const float eye[3], const float target[3], const float up[3]);
};

}  // namespace exg
