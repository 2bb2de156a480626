// The 8-d voxel / Gaussian features of sdk/docs/method.md section 3:
//   [colour4 | semantic4], each half unit length.
// Colour half: PCA-4 of all SH coefficients (3 K values), fitted over a set of
// representative Gaussians. Semantic half: imported feature channels (PCA-4) when
// the scene has them, else the local-geometry substitute below.
//
// Substitute (no DINO weights here): a classic point-cloud shape descriptor of
// the occupied cells around each cell (5x5x5 window): with covariance eigenvalues
// l1 >= l2 >= l3 of the neighbours' offsets and n the eigenvector of l3,
//   [linearity (l1-l2)/l1, planarity (l2-l3)/l1, scattering l3/l1, |n . up|],
// standardised over the cells and made unit length. It separates the parts of
// plants and terrain that DINO separates in the paper's examples: stems and twigs
// (linear), leaves and pot walls (planar, told apart by the normal's tilt), soil
// and foliage clumps (scattered), independent of colour.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg {


// A linear map x -> basis * (x - mean) to `output_dim` values (PCA, or a
// standardisation when basis is diagonal).
struct LinearBasis {
  uint32_t input_dim = 0;
  uint32_t output_dim = 0;
  std::vector<float> mean;                // input_dim
  std::vector<float> basis;               // output_dim x input_dim, row-major
  std::vector<float> explained_variance;  // output_dim
  void project(const float* x, float* out) const;
};

// PCA to `output_dim` components over rows of `data` (rows x dim). Components are
// ordered by variance, signs fixed so the largest-magnitude entry is positive;
// dimensions beyond the data's rank get zero rows (so 3 inputs -> 4 outputs works).
LinearBasis fit_pca(const std::vector<float>& data, uint32_t dim, uint32_t output_dim);

// Scales each 4-value half of an 8-d feature to unit length (a zero half stays zero).
void normalize_halves(float* feature8);

// Local-geometry descriptors (4 per cell, before standardisation) for occupied
// cells `keys` (x + R (y + R z), sorted) of a grid of resolution R; `up` is the
// world up in grid axes.
std::vector<float> local_geometry_descriptors(const std::vector<uint32_t>& keys, uint32_t resolution,
                                              const float up[3], const Parallel& par);

// How a bake turned Gaussians into features; stored in the bundle so features
// can be explained later.
struct FeatureModel {
  LinearBasis color;
  LinearBasis semantic;         // PCA of imported channels, or the standardisation of the substitute
  std::string semantic_source;  // "imported:<names>" or "substitute:local-geometry-v1"
};

// Substitute descriptors standardised by `model` (fitted when `fit` is true).
void standardize_descriptors(std::vector<float>& descriptors, LinearBasis& model, bool fit);

}  // namespace exg
