// Per-Gaussian features for selecting parts of a capture (issue 15): the stand-in
// for the paper's distilled semantic features when choosing what to bake.
//
// Three terms, each computed on a grid of kSelectionGrid^3 cells over the scene's
// bounding cube from the opaque Gaussians (sigmoid(opacity) > threshold):
//  - colour: CIELAB (D65) of the displayed DC colour, opacity-weighted per cell.
//    Perceptual, and it keeps lightness, which the unit-length colour PCA of the
//    voxel features throws away (a white pot and a pale leaf differ mostly there);
//  - shape: imported semantic channels (PCA to 4) when the file has them, else the
//    local-geometry descriptors of voxelize/features.h (linearity, planarity,
//    scattering, |normal . up|) of the occupied cells;
//  - spatial coherence: both terms are averaged over the occupied cells within
//    `smooth_radius` cells (a box window, weights = opacity mass), so a cluster
//    follows connected parts instead of speckling where colours overlap.
// Each channel is standardised over the opaque Gaussians, then each term scaled
// by 1/sqrt(its channel count), so colour and shape carry the same total variance
// (neither swamps the other, whatever the capture's units or palette).
//
// Deterministic: a pure function of the scene and the options (per-cell sums in
// a fixed order; parallel work in fixed blocks).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg {

constexpr uint32_t kSelectionGrid = 128;
constexpr uint32_t kSelectionColourDim = 3;
constexpr uint32_t kSelectionShapeDim = 4;
constexpr uint32_t kSelectionDim = kSelectionColourDim + kSelectionShapeDim;

struct SelectionFeatureOptions {
  float opacity_threshold = 0.1f;
  uint32_t smooth_radius = 2;  // cells of the 128^3 grid: a 5^3 window, 1/25 of the scene's extent
};

struct SelectionFeatures {
  uint32_t dim = kSelectionDim;
  std::vector<float> rows;       // dim per Gaussian: [L a b | shape4], weighted as above
  std::string version;           // what computed them, e.g. "lab-geometry-smooth2-v1"
};

// CIELAB (D65, L in [0, 100]) of an sRGB colour with components in [0, 1].
void srgb_to_lab(const float rgb[3], float lab[3]);

// invalid_argument when the scene is empty, no Gaussian passes the threshold, or
// the options are out of range (threshold in [0, 1), radius <= 8).
Status compute_selection_features(const GaussianScene& scene, const SelectionFeatureOptions& options,
                                  const Parallel& par, SelectionFeatures& out);

}  // namespace exg
