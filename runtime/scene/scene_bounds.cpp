#include "scene/scene_bounds.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace exg {

void SceneBounds::center(float out[3]) const {
  for (int a = 0; a < 3; ++a) out[a] = 0.5f * (min[a] + max[a]);
}

float SceneBounds::radius() const {
  float d2 = 0;
  for (int a = 0; a < 3; ++a) d2 += (max[a] - min[a]) * (max[a] - min[a]);
  return 0.5f * std::sqrt(d2);
}

SceneBounds full_bounds(const GaussianScene& scene) {
  SceneBounds b;
  const size_t n = scene.size();
  b.counted = n;
  if (n == 0) return b;
  for (int a = 0; a < 3; ++a) b.min[a] = b.max[a] = scene.positions[static_cast<size_t>(a)];
  for (size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      const float v = scene.positions[3 * i + a];
      b.min[a] = std::min(b.min[a], v);
      b.max[a] = std::max(b.max[a], v);
    }
  return b;
}

SceneBounds robust_bounds(const GaussianScene& scene, float min_opacity, float p) {
  const size_t n = scene.size();
  std::vector<size_t> kept;
  kept.reserve(n);
  for (size_t i = 0; i < n; ++i)
    if (sigmoid(scene.opacity_logits[i]) > min_opacity) kept.push_back(i);
  if (kept.empty()) return full_bounds(scene);
  SceneBounds b;
  b.counted = kept.size();
  std::vector<float> v(kept.size());
  const size_t lo = static_cast<size_t>(p * static_cast<float>(kept.size() - 1));
  const size_t hi = kept.size() - 1 - lo;
  for (int a = 0; a < 3; ++a) {
    for (size_t k = 0; k < kept.size(); ++k) v[k] = scene.positions[3 * kept[k] + a];
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(lo), v.end());
    b.min[a] = v[lo];
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(hi), v.end());
    b.max[a] = v[hi];
  }
  return b;
}

}  // namespace exg
