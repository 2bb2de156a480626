#include "lod/merge_levels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <string>

#include "scene/covariance.h"

namespace exg {
namespace {

constexpr double kMaxAlpha = 0.99;  // the rasterizer's clamp: optical depth stays finite
constexpr double kScreenDilation = 0.3;  // px^2 the rasterizers add to every splat's 2D covariance
constexpr double kPatchArea = 12.0 / 6.283185307179586;  // uniform square / Gaussian of equal second moments

// Proper rotation matrix (row-major) as a unit w-first quaternion (Shepperd).
void quaternion_of(const double m[9], float q[4]) {
  const double tr = m[0] + m[4] + m[8];
  double w, x, y, z;
  if (tr > 0) {
    const double s = 2.0 * std::sqrt(tr + 1.0);
    w = 0.25 * s, x = (m[7] - m[5]) / s, y = (m[2] - m[6]) / s, z = (m[3] - m[1]) / s;
  } else if (m[0] > m[4] && m[0] > m[8]) {
    const double s = 2.0 * std::sqrt(1.0 + m[0] - m[4] - m[8]);
    w = (m[7] - m[5]) / s, x = 0.25 * s, y = (m[1] + m[3]) / s, z = (m[2] + m[6]) / s;
  } else if (m[4] > m[8]) {
    const double s = 2.0 * std::sqrt(1.0 + m[4] - m[0] - m[8]);
    w = (m[2] - m[6]) / s, x = (m[1] + m[3]) / s, y = 0.25 * s, z = (m[5] + m[7]) / s;
  } else {
    const double s = 2.0 * std::sqrt(1.0 + m[8] - m[0] - m[4]);
    w = (m[3] - m[1]) / s, x = (m[2] + m[6]) / s, y = (m[5] + m[7]) / s, z = 0.25 * s;
  }
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  q[0] = float(w / n), q[1] = float(x / n), q[2] = float(y / n), q[3] = float(z / n);
}

// Product of the two largest of three scales: the projected area up to pi, seen face on.
double area_of(const double s[3]) {
  const double lo = std::min({s[0], s[1], s[2]});
  return s[0] * s[1] * s[2] / std::max(lo, 1e-30);
}

// The same with `dilation` (a variance) added on every axis: the footprint a
// rasterizer's screen-space dilation gives the Gaussian.
double dilated_area_of(const double s[3], double dilation) {
  const double d[3] = {std::sqrt(s[0] * s[0] + dilation), std::sqrt(s[1] * s[1] + dilation), std::sqrt(s[2] * s[2] + dilation)};
  return area_of(d);
}

struct Member {
  uint64_t key;
  uint32_t index;
};

uint64_t cell_key(const float* p, float cell) {
  uint64_t key = 0;
  for (int a = 0; a < 3; ++a) {
    // 21 bits an axis, offset so that negative cells sort too; clamped far out.
    const double c = std::floor(double(p[a]) / cell) + double(1 << 20);
    key = (key << 21) | uint64_t(std::min(std::max(c, 0.0), double((1 << 21) - 1)));
  }
  return key;
}

}  // namespace

void symmetric_eigen3(const double sigma[6], double values[3], double vectors[9]) {
  double a[9] = {sigma[0], sigma[1], sigma[2], sigma[1], sigma[3], sigma[4], sigma[2], sigma[4], sigma[5]};
  double v[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  for (int sweep = 0; sweep < 32; ++sweep) {
    const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
    const double diag = a[0] * a[0] + a[4] * a[4] + a[8] * a[8];
    if (off <= 1e-30 * diag || off == 0) break;
    static const int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
    for (const auto& pq : kPairs) {
      const int p = pq[0], q = pq[1];
      const double apq = a[p * 3 + q];
      if (apq == 0) continue;
      const double theta = (a[q * 3 + q] - a[p * 3 + p]) / (2.0 * apq);
      const double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1.0));
      const double c = 1.0 / std::sqrt(t * t + 1.0), s = t * c;
      // A <- J^T A J, V <- V J with J the rotation in the (p, q) plane.
      for (int k = 0; k < 3; ++k) {
        const double akp = a[k * 3 + p], akq = a[k * 3 + q];
        a[k * 3 + p] = c * akp - s * akq;
        a[k * 3 + q] = s * akp + c * akq;
      }
      for (int k = 0; k < 3; ++k) {
        const double apk = a[p * 3 + k], aqk = a[q * 3 + k];
        a[p * 3 + k] = c * apk - s * aqk;
        a[q * 3 + k] = s * apk + c * aqk;
      }
      for (int k = 0; k < 3; ++k) {
        const double vkp = v[k * 3 + p], vkq = v[k * 3 + q];
        v[k * 3 + p] = c * vkp - s * vkq;
        v[k * 3 + q] = s * vkp + c * vkq;
      }
    }
  }
  for (int k = 0; k < 3; ++k) values[k] = a[k * 3 + k];
  // A proper rotation: flip the last column of a reflection.
  const double det = v[0] * (v[4] * v[8] - v[5] * v[7]) - v[1] * (v[3] * v[8] - v[5] * v[6]) +
                     v[2] * (v[3] * v[7] - v[4] * v[6]);
  if (det < 0)
    for (int r = 0; r < 3; ++r) v[r * 3 + 2] = -v[r * 3 + 2];
  std::copy(v, v + 9, vectors);
}

GaussianScene merge_cells(const GaussianScene& scene, float cell, double dilation) {
  GaussianScene out;
  out.sh_degree = scene.sh_degree;
  out.axes = scene.axes;
  out.source_axes = scene.source_axes;
  const size_t n = scene.size();
  const size_t k3 = 3 * size_t(scene.sh_coeffs());
  std::vector<Member> members;
  members.reserve(n);
  std::vector<float> sigmas(6 * n);
  for (size_t i = 0; i < n; ++i) {
    const float* p = &scene.positions[3 * i];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) continue;
    if (!gaussian_covariance3d(&scene.log_scales[3 * i], &scene.rotations[4 * i], &sigmas[6 * i])) continue;
    members.push_back({cell_key(p, cell), uint32_t(i)});
  }
  // Cells in key order, members in index order: the result depends on nothing else.
  std::sort(members.begin(), members.end(),
            [](const Member& a, const Member& b) { return a.key != b.key ? a.key < b.key : a.index < b.index; });
  std::vector<double> sh(k3);
  for (size_t first = 0; first < members.size();) {
    size_t last = first;
    while (last < members.size() && members[last].key == members[first].key) ++last;
    double weight = 0, depth_area = 0, mean[3] = {0, 0, 0};
    std::fill(sh.begin(), sh.end(), 0.0);
    for (size_t m = first; m < last; ++m) {
      const size_t i = members[m].index;
      double s[3];
      for (int a = 0; a < 3; ++a) s[a] = std::exp(double(scene.log_scales[3 * i + a]));
      const double alpha = std::min(kMaxAlpha, double(sigmoid(scene.opacity_logits[i])));
      const double area = dilated_area_of(s, dilation);
      const double w = alpha * area;
      weight += w;
      depth_area += -std::log1p(-alpha) * area;
      for (int a = 0; a < 3; ++a) mean[a] += w * scene.positions[3 * i + a];
      for (size_t c = 0; c < k3; ++c) sh[c] += w * scene.sh[i * k3 + c];
    }
    if (!(weight > 0) || !std::isfinite(weight)) {
      first = last;
      continue;
    }
    for (double& v : mean) v /= weight;
    double sigma[6] = {0, 0, 0, 0, 0, 0};
    for (size_t m = first; m < last; ++m) {
      const size_t i = members[m].index;
      double s[3];
      for (int a = 0; a < 3; ++a) s[a] = std::exp(double(scene.log_scales[3 * i + a]));
      const double w = std::min(kMaxAlpha, double(sigmoid(scene.opacity_logits[i]))) * dilated_area_of(s, dilation);
      const double d[3] = {scene.positions[3 * i] - mean[0], scene.positions[3 * i + 1] - mean[1],
                           scene.positions[3 * i + 2] - mean[2]};
      const float* si = &sigmas[6 * i];
      sigma[0] += w * (si[0] + d[0] * d[0]);
      sigma[1] += w * (si[1] + d[0] * d[1]);
      sigma[2] += w * (si[2] + d[0] * d[2]);
      sigma[3] += w * (si[3] + d[1] * d[1]);
      sigma[4] += w * (si[4] + d[1] * d[2]);
      sigma[5] += w * (si[5] + d[2] * d[2]);
    }
    for (double& v : sigma) v /= weight;
    double values[3], vectors[9];
    symmetric_eigen3(sigma, values, vectors);
    double scales[3];
    const double floor_value = 1e-12 * std::max({values[0], values[1], values[2], 1e-30});
    for (int a = 0; a < 3; ++a) scales[a] = std::sqrt(std::max(values[a], floor_value));
    // Coverage (alpha times area, in units of the two largest scales' product):
    // the members' sum where they do not overlap, at most what their optical
    // depth gives over the footprint of a uniform patch with the merged moments
    // (12 / 2 pi times the Gaussian's), so a dense cell covers its patch and no
    // more. A Gaussian alone keeps its opacity; a merge that would need alpha
    // above the clamp widens instead, keeping the coverage.
    const double area = dilated_area_of(scales, dilation), patch = kPatchArea * area;
    const double coverage = std::min(weight, patch * -std::expm1(-depth_area / patch));
    double alpha = coverage / area;
    if (alpha > kMaxAlpha) {
      // Widen by k (scales times k) until the dilated footprint holds the
      // coverage at the clamp: (k^2 a + D)(k^2 b + D) = q^2 for the two largest.
      double sorted[3] = {scales[0] * scales[0], scales[1] * scales[1], scales[2] * scales[2]};
      std::sort(sorted, sorted + 3);
      const double a = sorted[1], b = sorted[2], q = coverage / kMaxAlpha, D = dilation;
      const double k2 = (-D * (a + b) + std::sqrt(D * D * (a + b) * (a + b) - 4 * a * b * (D * D - q * q))) / (2 * a * b);
      const double widen = std::sqrt(std::max(1.0, k2));
      for (double& sc : scales) sc *= widen;
      alpha = kMaxAlpha;
    }
    const size_t o = out.size();
    out.resize(o + 1);
    for (int a = 0; a < 3; ++a) {
      out.positions[3 * o + a] = float(mean[a]);
      out.log_scales[3 * o + a] = float(std::log(scales[a]));
    }
    quaternion_of(vectors, &out.rotations[4 * o]);
    out.opacity_logits[o] = float(std::log(alpha / (1.0 - alpha)));
    for (size_t c = 0; c < k3; ++c) out.sh[o * k3 + c] = float(sh[c] / weight);
    first = last;
  }
  return out;
}

Status build_lod_levels(const GaussianScene& scene, float finest_cell, int max_levels, std::vector<LodLevel>& out,
                        const Parallel& par, float lod_pixels) {
  out.clear();
  if (!(finest_cell > 0) || !std::isfinite(finest_cell))
    return make_error(StatusCode::invalid_argument, "lod", "cell size " + std::to_string(finest_cell) + " is not finite and positive");
  if (!(lod_pixels > 0) || !std::isfinite(lod_pixels))
    return make_error(StatusCode::invalid_argument, "lod", "lod_pixels " + std::to_string(lod_pixels) + " is not finite and positive");
  std::vector<LodLevel> candidates;
  float cell = finest_cell;
  for (int level = 0; level < max_levels && std::isfinite(cell); ++level, cell *= 2.0f) candidates.push_back(LodLevel{cell, {}});
  // Each level merges the full scene on its own: independent tasks.
  // Where a level is drawn its cell spans about lod_pixels pixels, so a pixel
  // is cell / lod_pixels there: the full detail's splats each carry the
  // rasterizer's 0.3 px^2 dilation, whose coverage the merge must keep.
  par.for_each(static_cast<uint32_t>(candidates.size()), [&](uint32_t k) {
    const double pixel = double(candidates[k].cell) / double(lod_pixels);
    candidates[k].scene = merge_cells(scene, candidates[k].cell, kScreenDilation * pixel * pixel);
  });
  size_t previous = scene.size();
  for (LodLevel& c : candidates) {
    if (c.scene.size() == 0) break;
    if (3 * c.scene.size() > 2 * previous) continue;  // too little saved to be worth a level
    previous = c.scene.size();
    out.push_back(std::move(c));
  }
  return Status::ok_status();
}

}  // namespace exg
