#include "select/region.h"

#include <algorithm>
#include <cmath>

#include "reference/raster/orbit_views.h"

namespace exg {
namespace {

// Rows = canonical axes in source coordinates: y = up, x = the source axis most
// perpendicular to up (projected), z = x cross y; then yaw about up.
Mat3 canonical_rotation(const float up_in[3], float yaw_degrees) {
  float up[3] = {up_in[0], up_in[1], up_in[2]};
  const float n = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
  for (float& v : up) v /= n;
  float ref[3] = {1, 0, 0};
  if (std::fabs(up[0]) > 0.9f) ref[0] = 0, ref[2] = 1;
  const float d = ref[0] * up[0] + ref[1] * up[1] + ref[2] * up[2];
  float x[3];
  for (int a = 0; a < 3; ++a) x[a] = ref[a] - d * up[a];
  const float xn = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
  for (float& v : x) v /= xn;
  const float z[3] = {x[1] * up[2] - x[2] * up[1], x[2] * up[0] - x[0] * up[2], x[0] * up[1] - x[1] * up[0]};
  Mat3 base;
  for (int a = 0; a < 3; ++a) {
    base(0, a) = x[a];
    base(1, a) = up[a];
    base(2, a) = z[a];
  }
  const float yaxis[3] = {0, 1, 0};
  return mul(axis_angle(yaxis, yaw_degrees * 3.14159265358979f / 180.0f), base);
}

}  // namespace

Status resolve_region(const RegionOptions& o, const GaussianScene& scene, const std::vector<uint8_t>& kept,
                      Region& out) {
  float up[3];
  if (o.has_up) {
    for (int a = 0; a < 3; ++a) up[a] = o.up[a];
  } else {
    up_vector(scene.axes, up);
  }
  const float un = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
  if (!(un > 1e-6f) || !std::isfinite(un)) return Status(StatusCode::invalid_argument, "region up axis must be a non-zero vector");
  for (float& v : up) v /= un;
  if (!std::isfinite(o.yaw_degrees)) return Status(StatusCode::invalid_argument, "region yaw must be finite");
  if (o.has_size && !(o.size > 0 && std::isfinite(o.size)))
    return Status(StatusCode::invalid_argument, "region size must be a positive number");
  const Mat3 R = canonical_rotation(up, o.yaw_degrees);

  // Bounding box of the kept Gaussians in the rotated frame.
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  size_t count = 0;
  for (size_t i = 0; i < scene.size(); ++i) {
    if (!kept[i]) continue;
    float p[3];
    mul_vec(R, &scene.positions[3 * i], p);
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], p[a]), hi[a] = std::max(hi[a], p[a]);
    ++count;
  }
  if (count == 0 && (!o.has_center || !o.has_size))
    return Status(StatusCode::invalid_argument, "the selection keeps no Gaussian, so there is no region to fit");

  float center_rot[3];
  if (o.has_center) {
    mul_vec(R, o.center, center_rot);
  } else {
    for (int a = 0; a < 3; ++a) center_rot[a] = 0.5f * (lo[a] + hi[a]);
  }
  float size = o.size;
  if (!o.has_size) {
    size = 0;
    for (int a = 0; a < 3; ++a) size = std::max(size, 2.0f * std::max(hi[a] - center_rot[a], center_rot[a] - lo[a]));
    size = std::max(size * o.margin, 1e-6f);
  }
  Region r;
  const Mat3 Rt = transpose(R);
  mul_vec(Rt, center_rot, r.center);
  r.size = size;
  r.yaw_degrees = o.yaw_degrees;
  for (int a = 0; a < 3; ++a) r.up[a] = up[a];
  // canonical = (2 / size) * R * (p - center)
  r.to_canonical.R = R;
  r.to_canonical.scale = 2.0f / size;
  for (int a = 0; a < 3; ++a) r.to_canonical.t[a] = -r.to_canonical.scale * center_rot[a];
  r.from_canonical = r.to_canonical.inverse();
  out = r;
  return Status();
}

}  // namespace exg
