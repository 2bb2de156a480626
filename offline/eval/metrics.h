// Generation quality metrics over VoxelSets, for `excellgen eval`: how well a
// generated fine set honours its coarse conditioning (coverage, spill), how much
// two sets overlap (IoU), and how far apart their feature distributions are.
// Every metric is defined for empty sets (see each one).
#pragma once

#include <cstddef>
#include <vector>

#include "grid/voxel_set.h"

namespace exg {

// Fraction of conditioning cells holding at least one generated voxel; a fine
// cell maps to coarse cell floor(x * Rc / Rf) (integer division by the ratio).
// Empty conditioning: 0.
double coverage(const VoxelSet& generated_fine, const VoxelSet& conditioning_coarse);

// Fraction of generated voxels whose coarse cell is not within one coarse cell
// (26-neighbourhood) of a conditioning cell. Empty generated set: 0.
double spill(const VoxelSet& generated_fine, const VoxelSet& conditioning_coarse);

// |A n B| / |A u B| over keys; two empty sets: 1. Sets of different resolutions
// (both non-empty) are not comparable: NaN.
double iou(const VoxelSet& a, const VoxelSet& b);

// Mean (kFeatureDim) and population covariance (kFeatureDim^2, row-major) of a
// set's features. A set without features (or empty) gives count 0 and zeros.
constexpr size_t kFeatureDim = 8;
struct FeatureStats {
  size_t count = 0;
  std::vector<double> mean;
  std::vector<double> cov;
};
FeatureStats feature_stats(const VoxelSet& set);

// Euclidean distance between the means; Frobenius norm of the covariance difference.
double mean_distance(const FeatureStats& a, const FeatureStats& b);
double cov_distance(const FeatureStats& a, const FeatureStats& b);
double mean_distance(const VoxelSet& a, const VoxelSet& b);
double cov_distance(const VoxelSet& a, const VoxelSet& b);

}  // namespace exg
