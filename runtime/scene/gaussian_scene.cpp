#include "scene/gaussian_scene.h"

namespace exg {

const char* axis_convention_name(AxisConvention a) {
  switch (a) {
    case AxisConvention::rdf: return "rdf (x right, y down, z forward; up -y; COLMAP/3DGS)";
    case AxisConvention::rub: return "rub (x right, y up, z back; SPZ)";
    case AxisConvention::unknown: break;
  }
  return "unknown";
}

void GaussianScene::resize(size_t n) {
  positions.resize(3 * n);
  log_scales.resize(3 * n);
  rotations.resize(4 * n);
  opacity_logits.resize(n);
  sh.resize(n * 3 * static_cast<size_t>(sh_coeffs()));
  features.resize(n * feature_names.size());
}

void GaussianScene::clear() { resize(0); }

void GaussianScene::append(const GaussianScene& other) {
  if (size() == 0) {
    *this = other;
    return;
  }
  auto add = [](std::vector<float>& to, const std::vector<float>& from) { to.insert(to.end(), from.begin(), from.end()); };
  add(positions, other.positions);
  add(log_scales, other.log_scales);
  add(rotations, other.rotations);
  add(opacity_logits, other.opacity_logits);
  add(sh, other.sh);
  add(features, other.features);
}

std::string GaussianScene::check_consistent() const {
  const size_t n = size();
  if (sh_degree < 0 || sh_degree > 3) return "sh_degree " + std::to_string(sh_degree) + " outside 0..3";
  if (positions.size() != 3 * n) return "positions array has the wrong length";
  if (log_scales.size() != 3 * n) return "log_scales array has the wrong length";
  if (rotations.size() != 4 * n) return "rotations array has the wrong length";
  if (sh.size() != 3 * n * static_cast<size_t>(sh_coeffs())) return "sh array has the wrong length";
  if (features.size() != n * feature_names.size()) return "features array has the wrong length";
  return "";
}

}  // namespace exg
