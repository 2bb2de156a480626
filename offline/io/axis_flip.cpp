#include "io/axis_flip.h"

namespace exg::io {
namespace {

// A half turn about x (F: flips y and z) or about z (G: flips x and y), with
// the SH signs that go with it.
GaussianScene half_turned(const GaussianScene& scene, size_t first_axis, const float* sh_sign, AxisConvention to) {
  GaussianScene s = scene;
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < s.size(); ++i) {
    for (size_t c = first_axis; c < first_axis + 2; ++c) {
      s.positions[3 * i + c] = -s.positions[3 * i + c];
      s.rotations[4 * i + 1 + c] = -s.rotations[4 * i + 1 + c];
    }
    for (size_t j = 1; j < k; ++j)
      for (size_t c = 0; c < 3; ++c) s.sh[(i * k + j) * 3 + c] *= sh_sign[j - 1];
  }
  s.axes = to;
  return s;
}

}  // namespace

GaussianScene rdf_to_gltf(const GaussianScene& rdf) { return half_turned(rdf, 0, kTurnZShSign, AxisConvention::rub); }
GaussianScene gltf_to_rdf(const GaussianScene& gltf) { return half_turned(gltf, 0, kTurnZShSign, AxisConvention::rdf); }

GaussianScene in_rdf_axes(const GaussianScene& scene) {
  return scene.axes == AxisConvention::rub ? half_turned(scene, 1, kFlipShSign, AxisConvention::rdf) : scene;
}

GaussianScene in_rub_axes(const GaussianScene& scene) {
  return scene.axes == AxisConvention::rdf ? half_turned(scene, 1, kFlipShSign, AxisConvention::rub) : scene;
}

}  // namespace exg::io
