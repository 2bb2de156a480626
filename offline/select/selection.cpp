#include "select/selection.h"

#include <algorithm>
#include <chrono>

#include "select/cluster_preview.h"
#include "select/selection_features.h"

namespace exg {

namespace {
double since_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

Status run_selection(const GaussianScene& scene, SelectionSpec spec, float opacity_threshold, const Parallel& par,
                     SelectionResult& out) {
  out = SelectionResult();
  spec.features.opacity_threshold = opacity_threshold;
  auto t0 = std::chrono::steady_clock::now();
  SelectionFeatures f;
  EXG_RETURN_IF_ERROR(compute_selection_features(scene, spec.features, par, f));
  out.features_ms = since_ms(t0);
  t0 = std::chrono::steady_clock::now();
  EXG_RETURN_IF_ERROR(
      cluster_gaussians(scene, f.rows, f.dim, opacity_threshold, spec.clustering, par, out.model, out.cluster_of));
  out.kmeans_ms = since_ms(t0);
  EXG_RETURN_IF_ERROR(check_selection_clusters(spec, out.model.clusters));
  out.selected = apply_selection(spec, scene, out.cluster_of, &out.changed);
  out.features_version = f.version;
  return Status::ok_status();
}

GaussianScene selected_subset(const GaussianScene& scene, const std::vector<uint8_t>& selected) {
  GaussianScene sub;
  sub.sh_degree = scene.sh_degree;
  sub.feature_names = scene.feature_names;
  sub.axes = scene.axes;
  sub.source_axes = scene.source_axes;
  const size_t K3 = 3 * static_cast<size_t>(scene.sh_coeffs()), F = scene.feature_count();
  size_t n = 0;
  for (uint8_t s : selected) n += s ? 1 : 0;
  sub.resize(n);
  size_t j = 0;
  for (size_t i = 0; i < scene.size(); ++i) {
    if (!selected[i]) continue;
    std::copy_n(&scene.positions[3 * i], 3, &sub.positions[3 * j]);
    std::copy_n(&scene.log_scales[3 * i], 3, &sub.log_scales[3 * j]);
    std::copy_n(&scene.rotations[4 * i], 4, &sub.rotations[4 * j]);
    sub.opacity_logits[j] = scene.opacity_logits[i];
    std::copy_n(&scene.sh[i * K3], K3, &sub.sh[j * K3]);
    std::copy_n(scene.features.data() + i * F, F, sub.features.data() + j * F);
    ++j;
  }
  return sub;
}

}  // namespace exg
