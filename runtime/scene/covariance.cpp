#include "scene/covariance.h"

#include <cmath>

namespace exg {

bool gaussian_covariance3d(const float* log_scale, const float* quat, float sigma[6]) {
  const float norm = std::sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3]);
  if (!(norm > 0.0f) || !std::isfinite(norm)) return false;
  const float w = quat[0] / norm, x = quat[1] / norm, y = quat[2] / norm, z = quat[3] / norm;
  const float rot[9] = {1.f - 2.f * (y * y + z * z), 2.f * (x * y - w * z),       2.f * (x * z + w * y),
                        2.f * (x * y + w * z),       1.f - 2.f * (x * x + z * z), 2.f * (y * z - w * x),
                        2.f * (x * z - w * y),       2.f * (y * z + w * x),       1.f - 2.f * (x * x + y * y)};
  float m[9];  // M = R S: column k scaled by s_k
  for (int k = 0; k < 3; ++k) {
    const float sk = std::exp(log_scale[k]);
    for (int r = 0; r < 3; ++r) m[r * 3 + k] = rot[r * 3 + k] * sk;
  }
  auto dot_rows = [&](int i, int j) { return m[i * 3] * m[j * 3] + m[i * 3 + 1] * m[j * 3 + 1] + m[i * 3 + 2] * m[j * 3 + 2]; };
  sigma[0] = dot_rows(0, 0);
  sigma[1] = dot_rows(0, 1);
  sigma[2] = dot_rows(0, 2);
  sigma[3] = dot_rows(1, 1);
  sigma[4] = dot_rows(1, 2);
  sigma[5] = dot_rows(2, 2);
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(sigma[i])) return false;
  return true;
}

}  // namespace exg
