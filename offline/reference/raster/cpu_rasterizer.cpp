#include "reference/raster/cpu_rasterizer.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "reference/raster/sh.h"

namespace exg {
namespace {

constexpr int kTile = kRasterTileSize;
constexpr int kTilePixels = kTile * kTile;
constexpr int kMaxImageSide = 32768;
constexpr uint32_t kPreprocessBlock = 2048;  // Gaussians per preprocess task
constexpr uint32_t kListChunks = 16;         // fixed, so lists never depend on thread count
constexpr float kNearZ = 0.2f;
constexpr float kLowPass = 0.3f;
constexpr float kMinAlpha = 1.0f / 255.0f;
constexpr float kMaxAlpha = 0.99f;
constexpr float kMinTransmittance = 0.0001f;

// Everything the per-Gaussian preprocess needs from the camera and settings.
struct View {
  float R[9], t[3];
  float fx, fy, cx, cy;
  float lim_x, lim_y;  // 1.3 * tan(half fov): clamp of x/z and y/z for the Jacobian
  float campos[3];
  int width, height, grid_x, grid_y;
  int sh_degree;  // degree evaluated
  int sh_stride;  // floats per Gaussian in scene.sh
  bool antialiased;
};

View make_view(const GaussianScene& scene, const Camera& cam, const RasterSettings& s) {
  View v{};
  std::memcpy(v.R, cam.R, sizeof v.R);
  std::memcpy(v.t, cam.t, sizeof v.t);
  v.fx = cam.fx;
  v.fy = cam.fy;
  v.cx = cam.cx;
  v.cy = cam.cy;
  v.lim_x = 1.3f * cam.tan_half_fov_x();
  v.lim_y = 1.3f * cam.tan_half_fov_y();
  cam.position(v.campos);
  v.width = cam.width;
  v.height = cam.height;
  v.grid_x = (cam.width + kTile - 1) / kTile;
  v.grid_y = (cam.height + kTile - 1) / kTile;
  v.sh_degree = std::min(scene.sh_degree, s.max_sh_degree);
  v.sh_stride = 3 * scene.sh_coeffs();
  v.antialiased = s.antialiased;
  return v;
}

bool all_finite(const float* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i])) return false;
  return true;
}


// cov2d = J W Sigma W^T J^T (no low-pass yet), with the Jacobian taken at the
// view-space point whose x/z, y/z are clamped to the widened frustum.
void covariance2d(const View& v, const float pv[3], const float sigma[6], float cov[3]) {
  const float tz = pv[2];
  const float tx = std::min(v.lim_x, std::max(-v.lim_x, pv[0] / tz)) * tz;
  const float ty = std::min(v.lim_y, std::max(-v.lim_y, pv[1] / tz)) * tz;
  const float j00 = v.fx / tz, j02 = -(v.fx * tx) / (tz * tz);
  const float j11 = v.fy / tz, j12 = -(v.fy * ty) / (tz * tz);
  float rows[2][3];  // T = J W
  for (int k = 0; k < 3; ++k) {
    rows[0][k] = j00 * v.R[k] + j02 * v.R[6 + k];
    rows[1][k] = j11 * v.R[3 + k] + j12 * v.R[6 + k];
  }
  const float S[3][3] = {{sigma[0], sigma[1], sigma[2]}, {sigma[1], sigma[3], sigma[4]}, {sigma[2], sigma[4], sigma[5]}};
  float u[2][3];  // T Sigma
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) u[r][k] = rows[r][0] * S[0][k] + rows[r][1] * S[1][k] + rows[r][2] * S[2][k];
  auto dot3 = [](const float* a, const float* b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
  cov[0] = dot3(u[0], rows[0]);
  cov[1] = dot3(u[0], rows[1]);
  cov[2] = dot3(u[1], rows[1]);
}

// Tile index of a pixel-space bound, clamped to [0, grid] before the truncating
// conversion (equal to the original's clamp after it, and free of overflow).
int tile_bound(float value, int grid) {
  const float clamped = std::min(static_cast<float>(grid), std::max(0.0f, value));
  return static_cast<int>(clamped);
}

// The 2D footprint: cov2d with the low-pass, (anti-aliased) opacity and conic.
// Returns false when culled (g.cull is set to the reason, non_finite by default).
bool project_footprint(const GaussianScene& scene, size_t i, const View& v, const float pv[3], ProjectedGaussian& g) {
  float sigma[6];
  if (!gaussian_covariance3d(&scene.log_scales[3 * i], &scene.rotations[4 * i], sigma)) return false;
  float cov[3];
  covariance2d(v, pv, sigma, cov);
  const float det_raw = cov[0] * cov[2] - cov[1] * cov[1];
  cov[0] += kLowPass;
  cov[2] += kLowPass;
  std::memcpy(g.cov2d, cov, sizeof cov);
  const float det = cov[0] * cov[2] - cov[1] * cov[1];
  if (!all_finite(cov, 3) || !std::isfinite(det)) return false;
  if (det <= 0.0f) {
    g.cull = CullReason::degenerate;
    return false;
  }
  g.opacity = sigmoid(scene.opacity_logits[i]);
  if (v.antialiased) g.opacity *= std::sqrt(std::max(0.000025f, det_raw / det));
  const float det_inv = 1.0f / det;
  g.conic[0] = cov[2] * det_inv;
  g.conic[1] = -cov[1] * det_inv;
  g.conic[2] = cov[0] * det_inv;
  return all_finite(g.conic, 3) && std::isfinite(g.opacity);
}

// Radius from the larger eigenvalue and the square it covers in tiles. The float
// radius is used for the rectangle (as the original's int converted back); the
// reported int is capped so the conversion cannot overflow.
bool tile_extent(const View& v, ProjectedGaussian& g) {
  const float mid = 0.5f * (g.cov2d[0] + g.cov2d[2]);
  const float det = g.cov2d[0] * g.cov2d[2] - g.cov2d[1] * g.cov2d[1];
  const float disc = std::sqrt(std::max(0.1f, mid * mid - det));
  const float radius = std::ceil(3.0f * std::sqrt(std::max(mid + disc, mid - disc)));
  g.radius = static_cast<int>(std::min(radius, 1073741824.0f));
  const float tile = static_cast<float>(kTile);
  g.tile_min[0] = tile_bound((g.mean[0] - radius) / tile, v.grid_x);
  g.tile_min[1] = tile_bound((g.mean[1] - radius) / tile, v.grid_y);
  g.tile_max[0] = tile_bound((g.mean[0] + radius + tile - 1.0f) / tile, v.grid_x);
  g.tile_max[1] = tile_bound((g.mean[1] + radius + tile - 1.0f) / tile, v.grid_y);
  return (g.tile_max[0] - g.tile_min[0]) * (g.tile_max[1] - g.tile_min[1]) != 0;
}

// SH colour seen along normalize(mean - camera centre).
void shade(const GaussianScene& scene, size_t i, const View& v, ProjectedGaussian& g) {
  const float* p = &scene.positions[3 * i];
  float dir[3];
  for (int k = 0; k < 3; ++k) dir[k] = p[k] - v.campos[k];
  const float len = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (float& d : dir) d = d / len;
  eval_sh_color(v.sh_degree, &scene.sh[i * static_cast<size_t>(v.sh_stride)], dir, g.color);
}

void project(const GaussianScene& scene, size_t i, const View& v, ProjectedGaussian& g) {
  g = ProjectedGaussian{};  // cull = non_finite until a step says otherwise
  const float* p = &scene.positions[3 * i];
  if (!all_finite(p, 3)) return;
  float pv[3];
  for (int r = 0; r < 3; ++r) pv[r] = v.R[r * 3] * p[0] + v.R[r * 3 + 1] * p[1] + v.R[r * 3 + 2] * p[2] + v.t[r];
  if (!all_finite(pv, 3)) return;
  g.depth = pv[2];
  if (pv[2] <= kNearZ) {
    g.cull = CullReason::near_plane;
    return;
  }
  g.mean[0] = v.fx * (pv[0] / pv[2]) + v.cx;
  g.mean[1] = v.fy * (pv[1] / pv[2]) + v.cy;
  if (!all_finite(g.mean, 2) || !project_footprint(scene, i, v, pv, g)) return;
  if (!tile_extent(v, g)) {
    g.cull = CullReason::off_screen;
    return;
  }
  shade(scene, i, v, g);
  g.cull = CullReason::none;
}

// What the blend loop reads per Gaussian, plus its final tile rectangle.
struct BlendSplat {
  float x, y, a, b, c, opacity;
  float skip_power;  // power < skip_power guarantees opacity * exp(power) < 1/255
  float rgb[3];
  int px0, py0, px1, py1;  // inclusive pixel box outside which alpha < 1/255 for sure
  int tx0, ty0, tx1, ty1;  // tiles [t0, t1) it is listed in; empty when not drawn
  uint32_t depth_bits;     // view z > 0.2 as bits: ordered like the float
};

// Conservative support of a Gaussian: where opacity * exp(power) can reach 1/255.
// With R^2 = 2 ln(255 o), that is the ellipse a dx^2 + 2b dx dy + c dy^2 <= R^2.
// The box is widened (1.05 R^2 + 0.2) to cover float rounding of the kernel's
// power; the rounding bound needs b^2 <= 0.9999 ac (no heavy cancellation), so
// more correlated conics keep the whole image as their box. Skipping pixels
// outside it only skips work the kernel would skip: the image is unchanged.
void set_support(const ProjectedGaussian& g, const View& v, BlendSplat& s) {
  const double r2 = std::max(0.0, 2.0 * std::log(255.0 * static_cast<double>(g.opacity)));
  s.skip_power = static_cast<float>(-0.5 * r2 - 0.01);
  s.px0 = 0;
  s.py0 = 0;
  s.px1 = v.width - 1;
  s.py1 = v.height - 1;
  const double a = g.conic[0], b = g.conic[1], c = g.conic[2];
  const double det = a * c - b * b;
  if (!(det > 0.0) || !(a > 0.0) || b * b > 0.9999 * a * c) return;
  const double widened = 1.05 * r2 + 0.2;
  const double ex = std::sqrt(widened * c / det), ey = std::sqrt(widened * a / det);
  auto clamp_px = [](double value, int hi) { return static_cast<int>(std::min(static_cast<double>(hi) + 1.0, std::max(-1.0, value))); };
  s.px0 = std::max(s.px0, clamp_px(std::ceil(g.mean[0] - ex), v.width));
  s.px1 = std::min(s.px1, clamp_px(std::floor(g.mean[0] + ex), v.width));
  s.py0 = std::max(s.py0, clamp_px(std::ceil(g.mean[1] - ey), v.height));
  s.py1 = std::min(s.py1, clamp_px(std::floor(g.mean[1] + ey), v.height));
}

void make_blend_splat(const ProjectedGaussian& g, const View& v, BlendSplat& s) {
  s = BlendSplat{};
  // Opacity below 1/255 never passes the alpha test (exp(power) <= 1).
  if (!g.visible() || !(g.opacity >= kMinAlpha)) return;
  s.x = g.mean[0];
  s.y = g.mean[1];
  s.a = g.conic[0];
  s.b = g.conic[1];
  s.c = g.conic[2];
  s.opacity = g.opacity;
  std::memcpy(s.rgb, g.color, sizeof s.rgb);
  std::memcpy(&s.depth_bits, &g.depth, sizeof s.depth_bits);
  set_support(g, v, s);
  if (s.px0 > s.px1 || s.py0 > s.py1) return;
  s.tx0 = std::max(g.tile_min[0], s.px0 / kTile);
  s.ty0 = std::max(g.tile_min[1], s.py0 / kTile);
  s.tx1 = std::min(g.tile_max[0], s.px1 / kTile + 1);
  s.ty1 = std::min(g.tile_max[1], s.py1 / kTile + 1);
  if (s.tx0 >= s.tx1 || s.ty0 >= s.ty1) s.tx0 = s.tx1 = s.ty0 = s.ty1 = 0;
}

void preprocess_blocks(const GaussianScene& scene, const View& v, const Parallel& par,
                       std::vector<BlendSplat>& splats) {
  const size_t n = scene.size();
  splats.resize(n);
  const uint32_t blocks = static_cast<uint32_t>((n + kPreprocessBlock - 1) / kPreprocessBlock);
  par.for_each(blocks, [&](uint32_t block) {
    const size_t end = std::min(n, (static_cast<size_t>(block) + 1) * kPreprocessBlock);
    for (size_t i = static_cast<size_t>(block) * kPreprocessBlock; i < end; ++i) {
      ProjectedGaussian g;
      project(scene, i, v, g);
      make_blend_splat(g, v, splats[i]);
    }
  });
}

// Per-tile key lists, like the original's duplicated (tile, depth) keys: keys of
// tile t are keys[start[t], start[t+1]), each (depth bits << 32 | Gaussian index),
// so sorting them orders by depth with ties broken by index.
struct TileLists {
  std::vector<size_t> start;
  std::vector<uint64_t> keys;
};

template <class F>
void for_each_tile(const BlendSplat& s, int grid_x, F&& f) {
  for (int ty = s.ty0; ty < s.ty1; ++ty)
    for (int tx = s.tx0; tx < s.tx1; ++tx) f(static_cast<size_t>(ty) * grid_x + tx);
}

// Counting sort by tile over fixed chunks of Gaussians: chunk c's entries of a
// tile follow chunk c-1's, so the lists are the same for any scheduling.
void build_tile_lists(const std::vector<BlendSplat>& splats, const View& v, const Parallel& par, TileLists& lists) {
  const size_t n = splats.size();
  const size_t tiles = static_cast<size_t>(v.grid_x) * v.grid_y;
  std::vector<size_t> cursor(kListChunks * tiles, 0);
  auto chunk_range = [&](uint32_t c, size_t& begin, size_t& end) {
    begin = n * c / kListChunks;
    end = n * (c + 1) / kListChunks;
  };
  par.for_each(kListChunks, [&](uint32_t c) {
    size_t begin, end;
    chunk_range(c, begin, end);
    size_t* counts = &cursor[c * tiles];
    for (size_t i = begin; i < end; ++i) for_each_tile(splats[i], v.grid_x, [&](size_t t) { ++counts[t]; });
  });
  lists.start.assign(tiles + 1, 0);
  size_t total = 0;
  for (size_t t = 0; t < tiles; ++t) {
    lists.start[t] = total;
    for (size_t c = 0; c < kListChunks; ++c) {
      const size_t count = cursor[c * tiles + t];
      cursor[c * tiles + t] = total;
      total += count;
    }
  }
  lists.start[tiles] = total;
  lists.keys.resize(total);
  par.for_each(kListChunks, [&](uint32_t c) {
    size_t begin, end;
    chunk_range(c, begin, end);
    size_t* next = &cursor[c * tiles];
    for (size_t i = begin; i < end; ++i) {
      const uint64_t key = (static_cast<uint64_t>(splats[i].depth_bits) << 32) | static_cast<uint64_t>(i);
      for_each_tile(splats[i], v.grid_x, [&](size_t t) { lists.keys[next[t]++] = key; });
    }
  });
}

// Per-pixel state of one tile while blending front to back.
struct TileState {
  float T[kTilePixels];
  float C[3][kTilePixels];
  bool done[kTilePixels];
  int active;
};

// One Gaussian over the pixels of its support inside the tile [x0,x1) x [y0,y1).
void blend_splat(const BlendSplat& s, int x0, int y0, int x1, int y1, TileState& st) {
  const int bx0 = std::max(x0, s.px0), bx1 = std::min(x1 - 1, s.px1);
  const int by0 = std::max(y0, s.py0), by1 = std::min(y1 - 1, s.py1);
  for (int y = by0; y <= by1; ++y) {
    const float dy = s.y - static_cast<float>(y);
    for (int x = bx0; x <= bx1; ++x) {
      const int p = (y - y0) * kTile + (x - x0);
      if (st.done[p]) continue;
      const float dx = s.x - static_cast<float>(x);
      const float power = -0.5f * (s.a * dx * dx + s.c * dy * dy) - s.b * dx * dy;
      if (power > 0.0f || power < s.skip_power) continue;
      const float alpha = std::min(kMaxAlpha, s.opacity * std::exp(power));
      if (alpha < kMinAlpha) continue;
      const float test_T = st.T[p] * (1.0f - alpha);
      if (test_T < kMinTransmittance) {  // saturated: this Gaussian is not added
        st.done[p] = true;
        --st.active;
        continue;
      }
      for (int ch = 0; ch < 3; ++ch) st.C[ch][p] += s.rgb[ch] * alpha * st.T[p];
      st.T[p] = test_T;
    }
  }
}

void render_tile(size_t tile, const View& v, const std::vector<BlendSplat>& splats, TileLists& lists,
                 const float bg[3], Image& out) {
  const int x0 = static_cast<int>(tile % v.grid_x) * kTile, y0 = static_cast<int>(tile / v.grid_x) * kTile;
  const int x1 = std::min(v.width, x0 + kTile), y1 = std::min(v.height, y0 + kTile);
  uint64_t* keys = lists.keys.data() + lists.start[tile];
  uint64_t* keys_end = lists.keys.data() + lists.start[tile + 1];
  std::sort(keys, keys_end);
  TileState st;
  std::fill(std::begin(st.T), std::end(st.T), 1.0f);
  std::memset(st.C, 0, sizeof st.C);
  std::memset(st.done, 0, sizeof st.done);
  st.active = (x1 - x0) * (y1 - y0);
  for (const uint64_t* k = keys; k != keys_end && st.active > 0; ++k)
    blend_splat(splats[static_cast<uint32_t>(*k)], x0, y0, x1, y1, st);
  for (int y = y0; y < y1; ++y) {
    float* row = &out.rgba[(static_cast<size_t>(y) * v.width + x0) * 4];
    for (int x = x0; x < x1; ++x, row += 4) {
      const int p = (y - y0) * kTile + (x - x0);
      for (int ch = 0; ch < 3; ++ch) row[ch] = st.C[ch][p] + st.T[p] * bg[ch];
      row[3] = 1.0f - st.T[p];
    }
  }
}

Status invalid(const std::string& message) { return make_error(StatusCode::invalid_argument, "render", message); }

}  // namespace


Status validate_render_inputs(const GaussianScene& scene, const Camera& cam, const RasterSettings& s) {
  if (cam.width <= 0 || cam.height <= 0 || cam.width > kMaxImageSide || cam.height > kMaxImageSide)
    return invalid("camera size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                   " outside 1.." + std::to_string(kMaxImageSide));
  if (!(cam.fx > 0.0f) || !(cam.fy > 0.0f) || !std::isfinite(cam.fx) || !std::isfinite(cam.fy))
    return invalid("camera focal lengths must be finite and positive");
  if (!std::isfinite(cam.cx) || !std::isfinite(cam.cy) || !all_finite(cam.R, 9) || !all_finite(cam.t, 3))
    return invalid("camera principal point or pose is not finite");
  const std::string reason = scene.check_consistent();
  if (!reason.empty()) return invalid("scene: " + reason);
  if (scene.size() > std::numeric_limits<uint32_t>::max()) return invalid("scene has more than 2^32-1 Gaussians");
  if (s.max_sh_degree < 0 || s.max_sh_degree > 3)
    return invalid("max_sh_degree " + std::to_string(s.max_sh_degree) + " outside 0..3");
  if (!all_finite(s.background, 3)) return invalid("background is not finite");
  return Status::ok_status();
}

ProjectedGaussian preprocess_gaussian(const GaussianScene& scene, size_t index, const Camera& cam,
                                      const RasterSettings& s) {
  ProjectedGaussian g;
  if (index < scene.size()) project(scene, index, make_view(scene, cam, s), g);
  return g;
}

Status preprocess_scene(const GaussianScene& scene, const Camera& cam, const RasterSettings& s,
                        const Parallel& par, std::vector<ProjectedGaussian>& out) {
  EXG_RETURN_IF_ERROR(validate_render_inputs(scene, cam, s));
  const View v = make_view(scene, cam, s);
  const size_t n = scene.size();
  out.resize(n);
  const uint32_t blocks = static_cast<uint32_t>((n + kPreprocessBlock - 1) / kPreprocessBlock);
  par.for_each(blocks, [&](uint32_t block) {
    const size_t end = std::min(n, (static_cast<size_t>(block) + 1) * kPreprocessBlock);
    for (size_t i = static_cast<size_t>(block) * kPreprocessBlock; i < end; ++i) project(scene, i, v, out[i]);
  });
  return Status::ok_status();
}

Status render_reference(const GaussianScene& scene, const Camera& cam, const RasterSettings& s,
                        const Parallel& par, Image& out) {
  EXG_RETURN_IF_ERROR(validate_render_inputs(scene, cam, s));
  const View v = make_view(scene, cam, s);
  std::vector<BlendSplat> splats;
  preprocess_blocks(scene, v, par, splats);
  TileLists lists;
  build_tile_lists(splats, v, par, lists);
  out.width = v.width;
  out.height = v.height;
  out.rgba.resize(static_cast<size_t>(v.width) * v.height * 4);
  const uint32_t tiles = static_cast<uint32_t>(static_cast<size_t>(v.grid_x) * v.grid_y);
  par.for_each(tiles, [&](uint32_t t) { render_tile(t, v, splats, lists, s.background, out); });
  return Status::ok_status();
}

}  // namespace exg
