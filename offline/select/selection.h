// The whole selection of a capture, shared by `excellgen select` and `bake` so
// both see the same clusters and keep the same Gaussians: selection features ->
// k-means (fitted on the opaque Gaussians, every Gaussian assigned) -> the
// spec's steps.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"
#include "select/kmeans.h"
#include "select/selection_spec.h"

namespace exg {

struct SelectionResult {
  KMeansResult model;
  std::vector<uint32_t> cluster_of;  // per Gaussian
  std::vector<uint8_t> selected;     // per Gaussian, 1 = kept
  std::vector<size_t> changed;       // per step: Gaussians it flipped
  std::string features_version;
  double features_ms = 0, kmeans_ms = 0;
};

// `spec.features.opacity_threshold` is overridden by `opacity_threshold` (the
// bake's occupancy threshold). Errors: bad features or clustering options, a
// step naming a cluster beyond the clustering's count.
Status run_selection(const GaussianScene& scene, SelectionSpec spec, float opacity_threshold, const Parallel& par,
                     SelectionResult& out);

// The Gaussians flagged in `selected`, unchanged and in order (same axes, SH
// degree and feature channels).
GaussianScene selected_subset(const GaussianScene& scene, const std::vector<uint8_t>& selected);

}  // namespace exg
