#include "eval/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace exg {
namespace {

// Keys in order (the VoxelSet contract), sorting a copy only when a caller broke it.
std::vector<uint32_t> sorted_keys(const VoxelSet& s) {
  std::vector<uint32_t> k = s.keys;
  if (!std::is_sorted(k.begin(), k.end())) std::sort(k.begin(), k.end());
  k.erase(std::unique(k.begin(), k.end()), k.end());
  return k;
}

bool usable(const VoxelSet& s) { return s.resolution > 0 && !s.keys.empty(); }

// Coarse coordinates of a fine key.
void coarse_of(uint32_t fine_key, uint32_t rf, uint32_t rc, int64_t out[3]) {
  uint32_t f[3];
  VoxelSet::coords_of(fine_key, rf, f);
  for (int a = 0; a < 3; ++a) out[a] = static_cast<int64_t>(static_cast<uint64_t>(f[a]) * rc / rf);
}

bool has(const std::vector<uint32_t>& keys, int64_t x, int64_t y, int64_t z, uint32_t r) {
  const int64_t ri = r;
  if (x < 0 || y < 0 || z < 0 || x >= ri || y >= ri || z >= ri) return false;
  return std::binary_search(keys.begin(), keys.end(),
                            VoxelSet::key_of(static_cast<uint32_t>(x), static_cast<uint32_t>(y),
                                             static_cast<uint32_t>(z), r));
}

}  // namespace

double coverage(const VoxelSet& generated_fine, const VoxelSet& conditioning_coarse) {
  if (!usable(conditioning_coarse)) return 0.0;
  const std::vector<uint32_t> cond = sorted_keys(conditioning_coarse);
  if (!usable(generated_fine)) return 0.0;
  const uint32_t rc = conditioning_coarse.resolution, rf = generated_fine.resolution;
  std::vector<uint32_t> hit;
  hit.reserve(generated_fine.keys.size());
  for (uint32_t k : generated_fine.keys) {
    int64_t c[3];
    coarse_of(k, rf, rc, c);
    hit.push_back(VoxelSet::key_of(static_cast<uint32_t>(c[0]), static_cast<uint32_t>(c[1]),
                                   static_cast<uint32_t>(c[2]), rc));
  }
  std::sort(hit.begin(), hit.end());
  hit.erase(std::unique(hit.begin(), hit.end()), hit.end());
  size_t covered = 0;
  for (uint32_t k : cond) covered += std::binary_search(hit.begin(), hit.end(), k) ? 1 : 0;
  return static_cast<double>(covered) / static_cast<double>(cond.size());
}

double spill(const VoxelSet& generated_fine, const VoxelSet& conditioning_coarse) {
  if (!usable(generated_fine)) return 0.0;
  if (!usable(conditioning_coarse)) return 1.0;
  const std::vector<uint32_t> cond = sorted_keys(conditioning_coarse);
  const uint32_t rc = conditioning_coarse.resolution, rf = generated_fine.resolution;
  size_t outside = 0;
  for (uint32_t k : generated_fine.keys) {
    int64_t c[3];
    coarse_of(k, rf, rc, c);
    bool near = false;
    for (int dz = -1; dz <= 1 && !near; ++dz)
      for (int dy = -1; dy <= 1 && !near; ++dy)
        for (int dx = -1; dx <= 1 && !near; ++dx) near = has(cond, c[0] + dx, c[1] + dy, c[2] + dz, rc);
    outside += near ? 0 : 1;
  }
  return static_cast<double>(outside) / static_cast<double>(generated_fine.keys.size());
}

double iou(const VoxelSet& a, const VoxelSet& b) {
  const bool ea = a.keys.empty(), eb = b.keys.empty();
  if (ea && eb) return 1.0;
  if (ea || eb) return 0.0;
  if (a.resolution != b.resolution) return std::numeric_limits<double>::quiet_NaN();
  const std::vector<uint32_t> ka = sorted_keys(a), kb = sorted_keys(b);
  size_t i = 0, j = 0, both = 0;
  while (i < ka.size() && j < kb.size()) {
    if (ka[i] < kb[j]) {
      ++i;
    } else if (kb[j] < ka[i]) {
      ++j;
    } else {
      ++both, ++i, ++j;
    }
  }
  return static_cast<double>(both) / static_cast<double>(ka.size() + kb.size() - both);
}

FeatureStats feature_stats(const VoxelSet& set) {
  FeatureStats s;
  s.mean.assign(kFeatureDim, 0.0);
  s.cov.assign(kFeatureDim * kFeatureDim, 0.0);
  const size_t n = set.keys.size();
  if (n == 0 || set.features.size() != n * kFeatureDim) return s;
  s.count = n;
  // Two passes (mean, then centred products) in a fixed order: stable and deterministic.
  for (size_t v = 0; v < n; ++v)
    for (size_t d = 0; d < kFeatureDim; ++d) s.mean[d] += set.features[v * kFeatureDim + d];
  for (double& m : s.mean) m /= static_cast<double>(n);
  for (size_t v = 0; v < n; ++v) {
    double c[kFeatureDim];
    for (size_t d = 0; d < kFeatureDim; ++d) c[d] = set.features[v * kFeatureDim + d] - s.mean[d];
    for (size_t i = 0; i < kFeatureDim; ++i)
      for (size_t j = 0; j < kFeatureDim; ++j) s.cov[i * kFeatureDim + j] += c[i] * c[j];
  }
  for (double& c : s.cov) c /= static_cast<double>(n);
  return s;
}

namespace {
double l2_difference(const std::vector<double>& a, const std::vector<double>& b) {
  double sum = 0;
  for (size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    const double d = (i < a.size() ? a[i] : 0.0) - (i < b.size() ? b[i] : 0.0);
    sum += d * d;
  }
  return std::sqrt(sum);
}
}  // namespace

double mean_distance(const FeatureStats& a, const FeatureStats& b) { return l2_difference(a.mean, b.mean); }
double cov_distance(const FeatureStats& a, const FeatureStats& b) { return l2_difference(a.cov, b.cov); }
double mean_distance(const VoxelSet& a, const VoxelSet& b) { return mean_distance(feature_stats(a), feature_stats(b)); }
double cov_distance(const VoxelSet& a, const VoxelSet& b) { return cov_distance(feature_stats(a), feature_stats(b)); }

}  // namespace exg
