#include "io/axis_flip.h"

namespace exg::io {

GaussianScene in_rdf_axes(const GaussianScene& scene) {
  GaussianScene s = scene;
  if (scene.axes != AxisConvention::rub) return s;
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t c = 1; c < 3; ++c) {
      s.positions[3 * i + c] = -s.positions[3 * i + c];
      s.rotations[4 * i + 1 + c] = -s.rotations[4 * i + 1 + c];
    }
    for (size_t j = 1; j < k; ++j)
      for (size_t c = 0; c < 3; ++c) s.sh[(i * k + j) * 3 + c] *= kFlipShSign[j - 1];
  }
  s.axes = AxisConvention::rdf;
  return s;
}

}  // namespace exg::io
