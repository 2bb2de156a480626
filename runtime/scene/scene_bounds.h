// Bounds of a scene's visible content, robust to the few far "floater" Gaussians
// every real capture has: per-axis percentiles of the centres of Gaussians whose
// opacity exceeds a threshold.
#pragma once

#include "scene/gaussian_scene.h"

namespace exg {

struct SceneBounds {
  float min[3] = {0, 0, 0};
  float max[3] = {0, 0, 0};
  size_t counted = 0;  // Gaussians that passed the opacity threshold
  void center(float out[3]) const;
  float radius() const;  // half the diagonal
};

// Exact bounds of all centres.
SceneBounds full_bounds(const GaussianScene& scene);
// Percentile bounds [p, 1-p] per axis of centres with sigmoid(opacity) > min_opacity;
// falls back to all centres when none pass.
SceneBounds robust_bounds(const GaussianScene& scene, float min_opacity = 0.1f, float p = 0.01f);

}  // namespace exg
