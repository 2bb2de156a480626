#include "select/cluster_preview.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

#include "image/png.h"
#include "image/text.h"
#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"
#include "scene/scene_bounds.h"

namespace exg {

namespace {

constexpr int kMaxSide = 32768;         // the rasterizer's limit, also applied to the sheet
constexpr uint32_t kAllClusters = ~0u;  // coloured_scene: keep every Gaussian

Status invalid(const std::string& message) {
  return make_error(StatusCode::invalid_argument, "cluster preview", message);
}

Status validate(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t clusters, int view,
                int width, int height) {
  const std::string reason = scene.check_consistent();
  if (!reason.empty()) return invalid("scene: " + reason);
  if (clusters == 0) return invalid("clusters must be at least 1");
  if (assignment.size() != scene.size())
    return invalid(std::to_string(assignment.size()) + " cluster indices for " + std::to_string(scene.size()) +
                   " Gaussians");
  for (size_t i = 0; i < assignment.size(); ++i)
    if (assignment[i] >= clusters)
      return invalid("Gaussian " + std::to_string(i) + ": cluster " + std::to_string(assignment[i]) + " not below " +
                     std::to_string(clusters));
  if (view < 0 || view >= kOrbitViewCount)
    return invalid("view " + std::to_string(view) + " outside 0.." + std::to_string(kOrbitViewCount - 1));
  if (width < 1 || height < 1 || width > kMaxSide || height > kMaxSide)
    return invalid("size " + std::to_string(width) + "x" + std::to_string(height) + " outside 1.." +
                   std::to_string(kMaxSide));
  return Status::ok_status();
}

// The Gaussians of cluster `only` (or all) with DC colour = their cluster's
// palette colour and no higher SH; geometry and opacity copied unchanged.
GaussianScene coloured_scene(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t only) {
  GaussianScene out;
  out.sh_degree = 0;
  out.axes = scene.axes;
  out.source_axes = scene.source_axes;
  size_t kept = 0;
  for (uint32_t c : assignment) kept += (only == kAllClusters || c == only) ? 1 : 0;
  out.resize(kept);
  size_t j = 0;
  for (size_t i = 0; i < scene.size(); ++i) {
    if (only != kAllClusters && assignment[i] != only) continue;
    for (int a = 0; a < 3; ++a) {
      out.positions[3 * j + a] = scene.positions[3 * i + a];
      out.log_scales[3 * j + a] = scene.log_scales[3 * i + a];
      const float colour = static_cast<float>(cluster_colour(assignment[i])[a]) / 255.0f;
      out.sh[3 * j + a] = (colour - 0.5f) / kShC0;
    }
    for (int a = 0; a < 4; ++a) out.rotations[4 * j + a] = scene.rotations[4 * i + a];
    out.opacity_logits[j] = scene.opacity_logits[i];
    ++j;
  }
  return out;
}

Status render_rgb8(const GaussianScene& coloured, const Camera& cam, const Parallel& par, std::vector<uint8_t>& rgb) {
  Image image;
  EXG_RETURN_IF_ERROR(render_reference(coloured, cam, RasterSettings{}, par, image));
  rgb.resize(static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * 3);
  for (size_t p = 0; p < rgb.size() / 3; ++p)
    for (size_t c = 0; c < 3; ++c) rgb[3 * p + c] = to_unorm8(image.rgba[4 * p + c]);
  return Status::ok_status();
}

// Copies a w x h RGB8 image into the sheet at (x, y).
void blit(ClusterSheet& sheet, int x, int y, int w, int h, const std::vector<uint8_t>& rgb) {
  for (int row = 0; row < h; ++row) {
    const uint8_t* src = &rgb[static_cast<size_t>(row) * static_cast<size_t>(w) * 3];
    uint8_t* dst = &sheet.rgb[(static_cast<size_t>(y + row) * static_cast<size_t>(sheet.width) + x) * 3];
    std::copy(src, src + static_cast<size_t>(w) * 3, dst);
  }
}

// The colour bar above tile t: one colour, or for tile 0 all clusters' colours
// in equal segments.
void draw_bar(ClusterSheet& sheet, int t, uint32_t clusters) {
  const int x0 = sheet.tile_x(t);
  const int y0 = sheet.tile_y(t) - kSheetBar;
  for (int y = y0; y < y0 + kSheetBar; ++y)
    for (int x = 0; x < sheet.tile_width; ++x) {
      const uint32_t c =
          t > 0 ? static_cast<uint32_t>(t - 1)
                : static_cast<uint32_t>(static_cast<uint64_t>(x) * clusters / static_cast<uint64_t>(sheet.tile_width));
      uint8_t* dst = &sheet.rgb[(static_cast<size_t>(y) * static_cast<size_t>(sheet.width) + (x0 + x)) * 3];
      for (int a = 0; a < 3; ++a) dst[a] = cluster_colour(c)[a];
    }
}

Status layout_sheet(uint32_t clusters, int tile_width, int tile_height, ClusterSheet& sheet) {
  const uint64_t tiles = static_cast<uint64_t>(clusters) + 1;
  uint64_t columns = static_cast<uint64_t>(std::ceil(std::sqrt(static_cast<double>(tiles))));
  while (columns * columns < tiles) ++columns;  // guard against sqrt rounding
  const uint64_t rows = (tiles + columns - 1) / columns;
  const uint64_t w = columns * static_cast<uint64_t>(tile_width + kSheetGap) + kSheetGap;
  const uint64_t h = rows * static_cast<uint64_t>(tile_height + kSheetBar + kSheetGap) + kSheetGap;
  if (w > static_cast<uint64_t>(kMaxSide) || h > static_cast<uint64_t>(kMaxSide))
    return invalid("contact sheet of " + std::to_string(w) + "x" + std::to_string(h) + " pixels exceeds " +
                   std::to_string(kMaxSide) + " per side; use smaller tiles");
  sheet.width = static_cast<int>(w);
  sheet.height = static_cast<int>(h);
  sheet.columns = static_cast<int>(columns);
  sheet.rows = static_cast<int>(rows);
  sheet.tile_width = tile_width;
  sheet.tile_height = tile_height;
  sheet.rgb.assign(static_cast<size_t>(w) * static_cast<size_t>(h) * 3, kSheetGapGrey);
  return Status::ok_status();
}

// "#c n p%": the cluster's id, its Gaussians and their share of the scene.
std::string size_label(uint32_t cluster, uint64_t size, size_t total) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "#%u %llu %.1f%%", cluster, static_cast<unsigned long long>(size),
                total ? 100.0 * static_cast<double>(size) / static_cast<double>(total) : 0.0);
  return buf;
}

}  // namespace

Status cluster_gaussians(const GaussianScene& scene, const std::vector<float>& features, uint32_t dim,
                         float opacity_threshold, const KMeansOptions& options, const Parallel& par,
                         KMeansResult& model, std::vector<uint32_t>& cluster_of) {
  if (dim == 0 || features.size() != dim * scene.size())
    return make_error(StatusCode::invalid_argument, "selection",
                      std::to_string(features.size()) + " feature values for " + std::to_string(scene.size()) +
                          " Gaussians (" + std::to_string(dim) + " each)");
  std::vector<float> fit;
  for (size_t i = 0; i < scene.size(); ++i)
    if (sigmoid(scene.opacity_logits[i]) > opacity_threshold)
      fit.insert(fit.end(), &features[dim * i], &features[dim * i + dim]);
  if (fit.empty())
    return make_error(StatusCode::invalid_argument, "selection",
                      "no Gaussian has opacity above " + std::to_string(opacity_threshold));
  KMeansOptions o = options;
  o.clusters = static_cast<uint32_t>(std::min<size_t>(o.clusters, fit.size() / dim));
  KMeansResult m;
  EXG_RETURN_IF_ERROR(kmeans(fit, dim, o, par, m));
  cluster_of = kmeans_assign(m, features, par);
  model = std::move(m);
  return Status::ok_status();
}

Status render_cluster_preview(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t clusters,
                              int view, int width, int height, const Parallel& par, std::vector<uint8_t>& rgb_out) {
  EXG_RETURN_IF_ERROR(validate(scene, assignment, clusters, view, width, height));
  const Camera cam = orbit_view(robust_bounds(scene), scene.axes, view, width, height);
  return render_rgb8(coloured_scene(scene, assignment, kAllClusters), cam, par, rgb_out);
}

Status render_cluster_sheet(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t clusters,
                            int view, int tile_width, int tile_height, const Parallel& par, ClusterSheet& out) {
  EXG_RETURN_IF_ERROR(validate(scene, assignment, clusters, view, tile_width, tile_height));
  ClusterSheet sheet;
  EXG_RETURN_IF_ERROR(layout_sheet(clusters, tile_width, tile_height, sheet));
  const Camera cam = orbit_view(robust_bounds(scene), scene.axes, view, tile_width, tile_height);
  std::vector<uint8_t> rgb;
  std::vector<uint64_t> sizes(clusters, 0);
  for (uint32_t c : assignment) ++sizes[c];
  const int scale = std::max(1, tile_height / 120);
  for (uint32_t t = 0; t <= clusters; ++t) {
    const uint32_t only = t == 0 ? kAllClusters : t - 1;
    EXG_RETURN_IF_ERROR(render_rgb8(coloured_scene(scene, assignment, only), cam, par, rgb));
    const int ti = static_cast<int>(t);
    blit(sheet, sheet.tile_x(ti), sheet.tile_y(ti), tile_width, tile_height, rgb);
    draw_bar(sheet, ti, clusters);
    if (t > 0) draw_label(sheet.rgb.data(), sheet.width, sheet.height, sheet.tile_x(ti), sheet.tile_y(ti),
                          size_label(t - 1, sizes[t - 1], assignment.size()), scale);
  }
  out = std::move(sheet);
  return Status::ok_status();
}

}  // namespace exg
