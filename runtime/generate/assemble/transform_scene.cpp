#include "generate/assemble/transform_scene.h"

#include <cmath>

#include "generate/assemble/sh_rotation.h"

namespace exg {

void transform_scene(const Similarity& xf, GaussianScene& s) {
  float qr[4];
  quat_from_mat(xf.R, qr);
  const float log_scale = std::log(xf.scale);
  const int K = s.sh_coeffs();
  const bool rotate_sh_bands = s.sh_degree > 0;
  const ShRotation shr = rotate_sh_bands ? make_sh_rotation(xf.R) : ShRotation{};
  for (size_t i = 0; i < s.size(); ++i) {
    float p[3];
    xf.apply(&s.positions[3 * i], p);
    for (int a = 0; a < 3; ++a) s.positions[3 * i + a] = p[a];
    float q[4];
    quat_mul(qr, &s.rotations[4 * i], q);
    for (int a = 0; a < 4; ++a) s.rotations[4 * i + a] = q[a];
    for (int a = 0; a < 3; ++a) s.log_scales[3 * i + a] += log_scale;
    if (rotate_sh_bands) rotate_sh(shr, s.sh_degree, &s.sh[i * static_cast<size_t>(K) * 3]);
  }
}

}  // namespace exg
