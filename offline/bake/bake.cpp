#include "bake/bake.h"

#include <excellgen/excellgen_version.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_map>

#include "generate/assemble/transform_scene.h"
#include "bake/bank_builder.h"
#include "select/selection.h"
#include "voxelize/features.h"
#include "voxelize/hierarchy.h"

namespace exg {
namespace {

double since_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool is_pow2(uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

Status check_options(const BakeOptions& o) {
  if (!is_pow2(o.finest_resolution) || !is_pow2(o.fine_resolution) || !is_pow2(o.coarse_resolution) ||
      o.finest_resolution > 1024 || o.fine_resolution > o.finest_resolution || o.coarse_resolution >= o.fine_resolution)
    return Status(StatusCode::invalid_argument,
                  "resolutions must be powers of two with finest >= fine > coarse and finest <= 1024 (got " +
                      std::to_string(o.finest_resolution) + "/" + std::to_string(o.fine_resolution) + "/" +
                      std::to_string(o.coarse_resolution) + ")");
  if (!(o.opacity_threshold >= 0 && o.opacity_threshold < 1))
    return Status(StatusCode::invalid_argument, "opacity threshold must be in [0, 1)");
  return check_selection_clusters(o.selection, o.selection.clustering.clusters);
}

contents::PcaBasis to_contents(const LinearBasis& b) {
  contents::PcaBasis p;
  p.input_dim = b.input_dim;
  p.output_dim = b.output_dim;
  p.mean = b.mean;
  p.basis = b.basis;
  p.explained_variance = b.explained_variance;
  return p;
}

std::vector<float> matrix16(const Similarity& s) {
  std::vector<float> m(16);
  s.to_matrix(m.data());
  return m;
}

int8_t to_snorm8(float v) { return static_cast<int8_t>(std::lround(std::min(std::max(v, -1.0f), 1.0f) * 127.0f)); }

// Selection: the one `excellgen select` previews, so cluster numbers and the kept
// Gaussians agree; returns the kept flag per Gaussian.
Status select_gaussians(const GaussianScene& scene, const BakeOptions& o, const Parallel& par, BakeResult& out,
                        std::vector<uint8_t>& selected) {
  SelectionResult sel;
  EXG_RETURN_IF_ERROR(run_selection(scene, o.selection, o.opacity_threshold, par, sel));
  out.report.features_ms = sel.features_ms;
  out.report.kmeans_ms = sel.kmeans_ms;
  out.report.cluster_sizes.assign(sel.model.clusters, 0);
  for (uint32_t c : sel.cluster_of) out.report.cluster_sizes[c]++;
  // Kept clusters: those with a selected Gaussian (regions can split a cluster).
  std::vector<uint8_t> any(sel.model.clusters, 0);
  size_t n = 0;
  for (size_t i = 0; i < scene.size(); ++i)
    if (sel.selected[i]) any[sel.cluster_of[i]] = 1, ++n;
  if (n == 0) return Status(StatusCode::invalid_argument, "the selection keeps no Gaussian: nothing to bake");
  auto& m = out.contents.metadata;
  for (uint32_t c = 0; c < sel.model.clusters; ++c)
    if (any[c]) m.kept_clusters.push_back(c);
  m.kmeans_clusters = sel.model.clusters;
  m.selection = selection_spec_json(o.selection);
  m.selection_features = sel.features_version;
  out.cluster_of = std::move(sel.cluster_of);
  selected = std::move(sel.selected);
  return Status();
}

// The selected Gaussians inside the region, moved to canonical space.
GaussianScene canonical_selection(const GaussianScene& scene, const std::vector<uint8_t>& selected, const Region& region) {
  GaussianScene sub = selected_subset(scene, selected);
  transform_scene(region.to_canonical, sub);
  // Keep only centres inside [-1, 1)^3.
  std::vector<uint8_t> inside(sub.size(), 1);
  for (size_t i = 0; i < sub.size(); ++i)
    for (int a = 0; a < 3; ++a) inside[i] = inside[i] && voxel_index(sub.positions[3 * i + a], 2) >= 0;
  GaussianScene in = selected_subset(sub, inside);
  in.axes = in.source_axes = AxisConvention::rub;  // canonical: +y up, right-handed
  return in;
}

// 8-d features of every level's voxels: each voxel takes the features of its
// representative Gaussian, computed at the finest level.
void voxel_features(const GaussianScene& c, const std::vector<VoxelGrid>& levels, const Parallel& par,
                    BundleContents& out) {
  const VoxelGrid& finest = levels[0];
  const uint32_t K3 = 3 * static_cast<uint32_t>(c.sh_coeffs());
  const size_t F = c.feature_count();
  std::vector<float> rows(finest.keys.size() * K3);
  for (size_t v = 0; v < finest.keys.size(); ++v) std::copy_n(&c.sh[finest.representative[v] * K3], K3, &rows[v * K3]);
  const LinearBasis color = fit_pca(rows, K3, 4);

  std::vector<float> semantic(finest.keys.size() * 4, 0.0f);
  LinearBasis sem_model;
  if (F > 0) {
    std::vector<float> frows(finest.keys.size() * F);
    for (size_t v = 0; v < finest.keys.size(); ++v)
      std::copy_n(&c.features[finest.representative[v] * F], F, &frows[v * F]);
    sem_model = fit_pca(frows, static_cast<uint32_t>(F), 4);
    for (size_t v = 0; v < finest.keys.size(); ++v) sem_model.project(&frows[v * F], &semantic[4 * v]);
    out.metadata.semantic_source = "imported:" + c.feature_names.front() + ".." + c.feature_names.back();
  } else {
    const float up[3] = {0, 1, 0};
    semantic = local_geometry_descriptors(finest.keys, finest.resolution, up, par);
    standardize_descriptors(semantic, sem_model, true);
    out.metadata.semantic_source = "substitute:local-geometry-v1";
  }
  out.metadata.color_pca = to_contents(color);
  out.metadata.semantic_pca = to_contents(sem_model);

  std::unordered_map<uint32_t, uint32_t> finest_of;  // representative Gaussian -> finest voxel
  for (size_t v = 0; v < finest.keys.size(); ++v) finest_of[finest.representative[v]] = static_cast<uint32_t>(v);
  for (const VoxelGrid& level : levels) {
    if (level.resolution != out.metadata.fine_resolution && level.resolution != out.metadata.coarse_resolution) continue;
    contents::VoxelLevel l;
    l.resolution = level.resolution;
    l.keys = level.keys;
    l.features.resize(level.keys.size() * 8);
    for (size_t v = 0; v < level.keys.size(); ++v) {
      const uint32_t g = level.representative[v];
      float f[8];
      color.project(&c.sh[g * K3], f);
      std::copy_n(&semantic[4 * finest_of.at(g)], 4, f + 4);
      normalize_halves(f);
      for (int k = 0; k < 8; ++k) l.features[8 * v + k] = to_snorm8(f[k]);
    }
    out.voxels.levels.push_back(std::move(l));
  }
}

}  // namespace

namespace {

// Metres per source unit from the options: given, or from the kept Gaussians'
// height (canonical y is up; a canonical unit is half the region's edge).
Status physical_scale(const BakeOptions& o, const GaussianScene& canonical, float region_size, float& out) {
  auto bad = [](const std::string& m) { return Status(StatusCode::invalid_argument, "bake: " + m); };
  out = 0;
  if (o.metres_per_unit != 0 && o.height_m != 0) return bad("give the physical scale once: --metres-per-unit or --height-m");
  if (o.metres_per_unit != 0) {
    if (!(std::isfinite(o.metres_per_unit) && o.metres_per_unit > 0)) return bad("--metres-per-unit must be a positive number");
    out = o.metres_per_unit;
    return Status();
  }
  if (o.height_m == 0) return Status();
  if (!(std::isfinite(o.height_m) && o.height_m > 0)) return bad("--height-m must be a positive number of metres");
  float lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < canonical.size(); ++i)
    if (sigmoid(canonical.opacity_logits[i]) > o.opacity_threshold) {
      lo = std::min(lo, canonical.positions[3 * i + 1]);
      hi = std::max(hi, canonical.positions[3 * i + 1]);
    }
  const double height_units = (static_cast<double>(hi) - lo) * region_size / 2.0;
  if (!(height_units > 0)) return bad("--height-m needs kept Gaussians spread along up (the selection is flat or empty)");
  out = static_cast<float>(o.height_m / height_units);
  return Status();
}

}  // namespace

Status bake_exemplar(const GaussianScene& scene, const BakeOptions& o, const Parallel& par, BakeResult& out) {
  out = BakeResult();
  const auto t_start = std::chrono::steady_clock::now();
  EXG_RETURN_IF_ERROR(check_options(o));
  const std::string bad = scene.check_consistent();
  if (!bad.empty()) return Status(StatusCode::invalid_argument, "inconsistent scene: " + bad);
  if (scene.size() == 0) return Status(StatusCode::invalid_argument, "the exemplar has no Gaussians");
  out.report.source_gaussians = scene.size();

  std::vector<uint8_t> selected;
  EXG_RETURN_IF_ERROR(select_gaussians(scene, o, par, out, selected));
  std::vector<uint8_t> kept(scene.size());
  for (size_t i = 0; i < scene.size(); ++i) kept[i] = selected[i] && sigmoid(scene.opacity_logits[i]) > o.opacity_threshold;
  Region region;
  EXG_RETURN_IF_ERROR(resolve_region(o.region, scene, kept, region));

  auto t0 = std::chrono::steady_clock::now();
  const GaussianScene canonical = canonical_selection(scene, selected, region);
  out.report.selected_gaussians = canonical.size();
  std::vector<uint32_t> resolutions;
  for (uint32_t r = o.finest_resolution; r >= o.coarse_resolution; r /= 2) resolutions.push_back(r);
  std::vector<VoxelGrid> levels;
  Status st = build_hierarchy(canonical, o.opacity_threshold, resolutions, levels);
  if (!st.ok()) return Status(st.code(), "region and selection keep nothing to voxelise: " + st.message());
  for (const VoxelGrid& l : levels) out.report.voxels.push_back({l.resolution, l.keys.size()});
  out.contents.metadata.fine_resolution = o.fine_resolution;
  out.contents.metadata.coarse_resolution = o.coarse_resolution;
  voxel_features(canonical, levels, par, out.contents);
  out.report.voxelize_ms = since_ms(t0);

  t0 = std::chrono::steady_clock::now();
  const VoxelGrid& fine = levels[static_cast<size_t>(std::log2(o.finest_resolution / o.fine_resolution))];
  std::vector<uint32_t> order;
  build_bank(canonical, fine, out.contents.bank, &order);
  out.bank_reference = bank_reference_scene(canonical, order, o.fine_resolution);
  out.report.bank_gaussians = order.size();
  out.report.bank_ms = since_ms(t0);

  contents::Metadata& m = out.contents.metadata;
  m.source_name = o.source_name;
  m.credit = o.credit;
  m.licence = o.licence;
  m.tool = "excellgen " EXG_VERSION_STRING;
  m.to_canonical = matrix16(region.to_canonical);
  m.from_canonical = matrix16(region.from_canonical);
  m.source_up.assign(region.up, region.up + 3);
  m.region_center.assign(region.center, region.center + 3);
  m.region_size = region.size;
  m.region_yaw_degrees = region.yaw_degrees;
  m.finest_resolution = o.finest_resolution;
  m.fine_resolution = o.fine_resolution;
  m.coarse_resolution = o.coarse_resolution;
  m.opacity_threshold = o.opacity_threshold;
  m.sh_degree = static_cast<uint32_t>(scene.sh_degree);
  m.kmeans_iterations = o.selection.clustering.iterations;
  m.kmeans_seed = o.selection.clustering.seed;
  m.source_gaussians = scene.size();
  m.selected_gaussians = canonical.size();
  EXG_RETURN_IF_ERROR(physical_scale(o, canonical, region.size, m.metres_per_unit));

  out.contents.weights.trained = false;
  out.contents.weights.architecture = "untrained";
  out.contents.weights.iterations = 0;
  out.report.total_ms = since_ms(t_start);
  return Status();
}

}  // namespace exg
