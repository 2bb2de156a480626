#include "select/selection_features.h"

#include <algorithm>
#include <cmath>

#include "reference/raster/orbit_views.h"
#include "scene/scene_bounds.h"
#include "voxelize/features.h"

namespace exg {

namespace {

constexpr uint32_t kMaxSmoothRadius = 8;
constexpr uint32_t kRaw = kSelectionDim;  // per-cell raw channels before smoothing

float srgb_to_linear(float c) {
  c = std::min(std::max(c, 0.0f), 1.0f);
  return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
}

float lab_f(float t) {
  constexpr float d = 6.0f / 29.0f;
  return t > d * d * d ? std::cbrt(t) : t / (3 * d * d) + 4.0f / 29.0f;
}

// The scene's bounding cube split into kSelectionGrid^3 cells (positions outside
// clamp to the border cells).
struct Grid {
  float lo[3] = {0, 0, 0};
  float size = 1;
  explicit Grid(const GaussianScene& scene) {
    const SceneBounds b = full_bounds(scene);
    float side = 0;
    for (int a = 0; a < 3; ++a) side = std::max(side, b.max[a] - b.min[a]);
    size = std::max(side * 1.001f, 1e-6f);
    for (int a = 0; a < 3; ++a) lo[a] = 0.5f * (b.min[a] + b.max[a]) - 0.5f * size;
  }
  uint32_t cell_of(const float* p) const {
    constexpr uint32_t R = kSelectionGrid;
    uint32_t c[3];
    for (int a = 0; a < 3; ++a) {
      const float t = (p[a] - lo[a]) / size * static_cast<float>(R);
      c[a] = static_cast<uint32_t>(std::min(std::max(t, 0.0f), static_cast<float>(R - 1)));
    }
    return c[0] + R * (c[1] + R * c[2]);
  }
};

void displayed_lab(const GaussianScene& scene, size_t i, float lab[3]) {
  const size_t stride = 3 * static_cast<size_t>(scene.sh_coeffs());
  float rgb[3];
  for (int c = 0; c < 3; ++c) rgb[c] = 0.5f + kShC0 * scene.sh[i * stride + static_cast<size_t>(c)];
  srgb_to_lab(rgb, lab);
}

// Shape channels per occupied cell: the weighted mean of the imported channels'
// PCA-4, or the local-geometry descriptors.
std::vector<float> cell_shape(const GaussianScene& scene, const std::vector<size_t>& opaque,
                              const std::vector<uint32_t>& cell_index, const std::vector<uint32_t>& keys,
                              const std::vector<double>& weight, const Parallel& par) {
  const size_t F = scene.feature_count();
  if (F == 0) {
    float up[3];
    up_vector(scene.axes, up);
    return local_geometry_descriptors(keys, kSelectionGrid, up, par);
  }
  std::vector<float> rows(opaque.size() * F);
  for (size_t r = 0; r < opaque.size(); ++r) std::copy_n(&scene.features[opaque[r] * F], F, &rows[r * F]);
  const LinearBasis pca = fit_pca(rows, static_cast<uint32_t>(F), kSelectionShapeDim);
  std::vector<double> sums(keys.size() * kSelectionShapeDim, 0.0);
  for (size_t r = 0; r < opaque.size(); ++r) {
    float p[kSelectionShapeDim];
    pca.project(&rows[r * F], p);
    const double w = sigmoid(scene.opacity_logits[opaque[r]]);
    for (uint32_t c = 0; c < kSelectionShapeDim; ++c) sums[cell_index[r] * kSelectionShapeDim + c] += w * p[c];
  }
  std::vector<float> out(sums.size());
  for (size_t k = 0; k < keys.size(); ++k)
    for (uint32_t c = 0; c < kSelectionShapeDim; ++c)
      out[k * kSelectionShapeDim + c] = static_cast<float>(sums[k * kSelectionShapeDim + c] / weight[k]);
  return out;
}

// Box-window weighted average of `raw` (kRaw per cell) over the occupied cells
// within `radius` (a dense cell -> index map makes each lookup O(1)).
std::vector<float> smooth_cells(const std::vector<uint32_t>& keys, const std::vector<float>& raw,
                                const std::vector<double>& weight, uint32_t radius, const Parallel& par) {
  constexpr int R = static_cast<int>(kSelectionGrid);
  if (radius == 0) return raw;
  std::vector<int32_t> index(static_cast<size_t>(R) * R * R, -1);
  for (size_t k = 0; k < keys.size(); ++k) index[keys[k]] = static_cast<int32_t>(k);
  std::vector<float> out(raw.size());
  const int r = static_cast<int>(radius);
  constexpr uint32_t kBlock = 1024;
  const uint32_t blocks = static_cast<uint32_t>((keys.size() + kBlock - 1) / kBlock);
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(keys.size(), static_cast<size_t>(b + 1) * kBlock);
    for (size_t k = static_cast<size_t>(b) * kBlock; k < end; ++k) {
      const int x = static_cast<int>(keys[k] % R), y = static_cast<int>(keys[k] / R % R),
                z = static_cast<int>(keys[k] / (R * R));
      double acc[kRaw] = {}, wsum = 0;
      for (int dz = std::max(-r, -z); dz <= std::min(r, R - 1 - z); ++dz)
        for (int dy = std::max(-r, -y); dy <= std::min(r, R - 1 - y); ++dy)
          for (int dx = std::max(-r, -x); dx <= std::min(r, R - 1 - x); ++dx) {
            const int32_t j = index[static_cast<size_t>((x + dx) + R * ((y + dy) + R * (z + dz)))];
            if (j < 0) continue;
            const double w = weight[static_cast<size_t>(j)];
            wsum += w;
            for (uint32_t c = 0; c < kRaw; ++c) acc[c] += w * raw[static_cast<size_t>(j) * kRaw + c];
          }
      for (uint32_t c = 0; c < kRaw; ++c) out[k * kRaw + c] = static_cast<float>(acc[c] / wsum);
    }
  });
  return out;
}

// Standardises each channel over the opaque Gaussians (cells weighted by their
// opaque count), then scales each term by 1/sqrt(its channel count).
struct ChannelScale {
  double mean[kRaw] = {};
  double scale[kRaw] = {};
};

ChannelScale fit_scale(const std::vector<float>& cells, const std::vector<uint32_t>& count) {
  ChannelScale s;
  double n = 0;
  for (size_t k = 0; k < count.size(); ++k) n += count[k];
  for (uint32_t c = 0; c < kRaw; ++c) {
    double m = 0, v = 0;
    for (size_t k = 0; k < count.size(); ++k) m += count[k] * static_cast<double>(cells[k * kRaw + c]);
    m /= n;
    for (size_t k = 0; k < count.size(); ++k) {
      const double d = cells[k * kRaw + c] - m;
      v += count[k] * d * d;
    }
    const double sd = std::sqrt(v / n);
    const double term = c < kSelectionColourDim ? kSelectionColourDim : kSelectionShapeDim;
    s.mean[c] = m;
    s.scale[c] = sd > 1e-9 ? 1.0 / (sd * std::sqrt(term)) : 0.0;
  }
  return s;
}

}  // namespace

void srgb_to_lab(const float rgb[3], float lab[3]) {
  const float r = srgb_to_linear(rgb[0]), g = srgb_to_linear(rgb[1]), b = srgb_to_linear(rgb[2]);
  // sRGB (D65) -> XYZ, normalised by the D65 white point.
  const float x = (0.4124564f * r + 0.3575761f * g + 0.1804375f * b) / 0.95047f;
  const float y = 0.2126729f * r + 0.7151522f * g + 0.0721750f * b;
  const float z = (0.0193339f * r + 0.1191920f * g + 0.9503041f * b) / 1.08883f;
  const float fx = lab_f(x), fy = lab_f(y), fz = lab_f(z);
  lab[0] = 116.0f * fy - 16.0f;
  lab[1] = 500.0f * (fx - fy);
  lab[2] = 200.0f * (fy - fz);
}

Status compute_selection_features(const GaussianScene& scene, const SelectionFeatureOptions& o, const Parallel& par,
                                  SelectionFeatures& out) {
  auto invalid = [](const std::string& m) { return make_error(StatusCode::invalid_argument, "selection features", m); };
  if (scene.size() == 0) return invalid("scene has no Gaussians");
  if (!(o.opacity_threshold >= 0 && o.opacity_threshold < 1)) return invalid("opacity threshold must be in [0, 1)");
  if (o.smooth_radius > kMaxSmoothRadius)
    return invalid("smoothing radius " + std::to_string(o.smooth_radius) + " exceeds " +
                   std::to_string(kMaxSmoothRadius) + " cells");
  const Grid grid(scene);
  std::vector<size_t> opaque;
  for (size_t i = 0; i < scene.size(); ++i)
    if (sigmoid(scene.opacity_logits[i]) > o.opacity_threshold) opaque.push_back(i);
  if (opaque.empty()) return invalid("no Gaussian has opacity above " + std::to_string(o.opacity_threshold));

  std::vector<uint32_t> keys;
  keys.reserve(opaque.size());
  for (size_t i : opaque) keys.push_back(grid.cell_of(&scene.positions[3 * i]));
  std::vector<uint32_t> cell_index(keys);  // per opaque Gaussian, its cell's rank below
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  for (uint32_t& k : cell_index) k = static_cast<uint32_t>(std::lower_bound(keys.begin(), keys.end(), k) - keys.begin());

  // Per cell: opacity mass, opaque count, opacity-weighted Lab.
  std::vector<double> weight(keys.size(), 0.0), lab_sum(keys.size() * 3, 0.0);
  std::vector<uint32_t> count(keys.size(), 0);
  for (size_t r = 0; r < opaque.size(); ++r) {
    float lab[3];
    displayed_lab(scene, opaque[r], lab);
    const double w = sigmoid(scene.opacity_logits[opaque[r]]);
    const uint32_t k = cell_index[r];
    weight[k] += w;
    ++count[k];
    for (int c = 0; c < 3; ++c) lab_sum[k * 3 + static_cast<size_t>(c)] += w * lab[c];
  }
  const std::vector<float> shape = cell_shape(scene, opaque, cell_index, keys, weight, par);
  std::vector<float> raw(keys.size() * kRaw);
  for (size_t k = 0; k < keys.size(); ++k) {
    for (uint32_t c = 0; c < 3; ++c) raw[k * kRaw + c] = static_cast<float>(lab_sum[k * 3 + c] / weight[k]);
    std::copy_n(&shape[k * kSelectionShapeDim], kSelectionShapeDim, &raw[k * kRaw + kSelectionColourDim]);
  }
  std::vector<float> cells = smooth_cells(keys, raw, weight, o.smooth_radius, par);
  const ChannelScale s = fit_scale(cells, count);
  for (size_t k = 0; k < keys.size(); ++k)
    for (uint32_t c = 0; c < kRaw; ++c) {
      float& v = cells[k * kRaw + c];
      v = static_cast<float>((v - s.mean[c]) * s.scale[c]);
    }

  // Every Gaussian takes its cell's features; one in a cell without an opaque
  // Gaussian takes its own colour and the mean shape (zero after standardising).
  out = SelectionFeatures();
  out.version = std::string(scene.feature_count() ? "lab-imported" : "lab-geometry") + "-smooth" +
                std::to_string(o.smooth_radius) + "-v1";
  out.rows.assign(scene.size() * kRaw, 0.0f);
  for (size_t i = 0; i < scene.size(); ++i) {
    const uint32_t key = grid.cell_of(&scene.positions[3 * i]);
    auto it = std::lower_bound(keys.begin(), keys.end(), key);
    float* row = &out.rows[i * kRaw];
    if (it != keys.end() && *it == key) {
      std::copy_n(&cells[static_cast<size_t>(it - keys.begin()) * kRaw], kRaw, row);
      continue;
    }
    float lab[3];
    displayed_lab(scene, i, lab);
    for (uint32_t c = 0; c < 3; ++c) row[c] = static_cast<float>((lab[c] - s.mean[c]) * s.scale[c]);
  }
  return Status::ok_status();
}

}  // namespace exg
