// CPU reference rasterizer for 3D Gaussian splats with the semantics of the
// original 3DGS tile rasterizer (sdk/docs/rendering.md section 1). It is the oracle
// the GPU renderers are compared against and the software fallback.
//
// Conventions: camera space x right, y down, z forward; pixel (i, j) is evaluated
// at the integer coordinates (i, j); the projected mean is u = fx * (x/z) + cx,
// v = fy * (y/z) + cy. All math is float32 like the original.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "render/camera.h"
#include "scene/covariance.h"
#include "scene/gaussian_scene.h"

namespace exg {

inline constexpr int kRasterTileSize = 16;

struct RasterSettings {
  float background[3] = {0, 0, 0};
  // Mip-splatting style captures: opacity *= sqrt(det(cov2d) / det(cov2d + 0.3 I)).
  bool antialiased = false;
  int max_sh_degree = 3;  // 0..3; the scene's own degree caps it
};

// Linear float RGBA, row-major, alpha = 1 - final transmittance (background not
// included in alpha; it is included in RGB).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<float> rgba;
  const float* pixel(int x, int y) const { return &rgba[(static_cast<size_t>(y) * width + x) * 4]; }
};

enum class CullReason : uint8_t {
  none,         // visible: the Gaussian goes into the tile lists
  near_plane,   // view-space z <= 0.2
  non_finite,   // NaN/inf in the inputs or the projection, or a zero quaternion
  degenerate,   // det(cov2d) <= 0
  off_screen,   // its tile rectangle is empty
};

// The per-Gaussian preprocess result, as the original's preprocess computes it.
// Fields after `cull` are meaningful up to the step that culled it (colour is only
// evaluated for visible Gaussians).
struct ProjectedGaussian {
  CullReason cull = CullReason::non_finite;
  float mean[2] = {0, 0};   // pixel coordinates (u, v)
  float depth = 0;          // view-space z, the sort key
  float cov2d[3] = {0, 0, 0};  // xx, xy, yy in px^2, with the +0.3 low-pass included
  float conic[3] = {0, 0, 0};  // a, b, c of the inverse of cov2d
  float opacity = 0;        // sigmoid(logit), times the anti-aliasing factor if enabled
  float color[3] = {0, 0, 0};
  int radius = 0;           // ceil(3 sqrt(lambda_max)) in pixels
  int tile_min[2] = {0, 0};  // touched tiles [tile_min, tile_max)
  int tile_max[2] = {0, 0};
  bool visible() const { return cull == CullReason::none; }
};

// Checks camera, scene and settings; ok or invalid_argument with the reason.
Status validate_render_inputs(const GaussianScene& scene, const Camera& cam, const RasterSettings& s);

// Preprocess of Gaussian `index` (inputs assumed valid: see validate_render_inputs;
// an index out of range gives cull = non_finite).
ProjectedGaussian preprocess_gaussian(const GaussianScene& scene, size_t index, const Camera& cam,
                                      const RasterSettings& s);

// Preprocess of every Gaussian, in parallel; out[i] is Gaussian i.
Status preprocess_scene(const GaussianScene& scene, const Camera& cam, const RasterSettings& s,
                        const Parallel& par, std::vector<ProjectedGaussian>& out);

// Renders the scene. The image is bit-identical for any thread count.
Status render_reference(const GaussianScene& scene, const Camera& cam, const RasterSettings& s,
                        const Parallel& par, Image& out);

}  // namespace exg
