#include "reference/raster/orbit_views.h"

#include <algorithm>
#include <cmath>

namespace exg {

void up_vector(AxisConvention axes, float up[3]) {
  up[0] = 0;
  up[1] = axes == AxisConvention::rub ? 1.0f : -1.0f;
  up[2] = 0;
}

const char* orbit_view_name(int k) {
  static const char* kNames[kOrbitViewCount] = {"front",      "front-right", "right",      "back-right", "back",
                                                "back-left",  "left",        "front-left", "high"};
  return (k >= 0 && k < kOrbitViewCount) ? kNames[k] : "?";
}

Camera orbit_view(const SceneBounds& bounds, AxisConvention axes, int k, int width, int height) {
  Camera cam = Camera::with_fov(width, height, kOrbitFovY);
  float up[3];
  up_vector(axes, up);
  // Horizontal frame: forward f (+z) and right-ish r (+x); up is along y.
  const float pi = 3.14159265358979f;
  const float azimuth = k < 8 ? static_cast<float>(k) * pi / 4 : 0.0f;
  const float elevation = (k < 8 ? 20.0f : 70.0f) * pi / 180.0f;
  // Direction from the target to the eye: start at -forward (front), rotate about up.
  const float horiz[3] = {-std::sin(azimuth), 0.0f, -std::cos(azimuth)};
  float dir[3];
  for (int a = 0; a < 3; ++a) dir[a] = std::cos(elevation) * horiz[a] + std::sin(elevation) * up[a];
  const float half_fov_x = std::atan(std::tan(0.5f * kOrbitFovY) * static_cast<float>(width) / static_cast<float>(height));
  const float half_fov = std::min(0.5f * kOrbitFovY, half_fov_x);
  const float radius = std::max(bounds.radius(), 1e-6f);
  const float distance = 1.05f * radius / std::sin(half_fov);
  float target[3], eye[3];
  bounds.center(target);
  for (int a = 0; a < 3; ++a) eye[a] = target[a] + distance * dir[a];
  cam.look_at(eye, target, up);
  return cam;
}

}  // namespace exg
