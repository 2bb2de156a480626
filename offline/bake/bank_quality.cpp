#include "bake/bank_quality.h"

#include <cmath>

#include "image/png.h"
#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"

namespace exg {

double psnr_rgb8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size() || a.empty()) return 0;
  double se = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    const double d = static_cast<double>(a[i]) - static_cast<double>(b[i]);
    se += d * d;
  }
  if (se == 0) return 99;
  return 10.0 * std::log10(255.0 * 255.0 / (se / static_cast<double>(a.size())));
}

Status render_view_rgb8(const GaussianScene& scene, const GaussianScene& framing, int view, int width, int height,
                        const Parallel& par, std::vector<uint8_t>& rgb) {
  const Camera cam = orbit_view(robust_bounds(framing), framing.axes, view, width, height);
  Image img;
  EXG_RETURN_IF_ERROR(render_reference(scene, cam, RasterSettings(), par, img));
  rgb.resize(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
  for (size_t p = 0; p < rgb.size() / 3; ++p)
    for (int c = 0; c < 3; ++c) rgb[3 * p + c] = to_unorm8(img.rgba[4 * p + c]);
  return Status();
}

Status render_view_png(const GaussianScene& scene, int view, int width, int height, const Parallel& par,
                       const std::string& path) {
  std::vector<uint8_t> rgb;
  EXG_RETURN_IF_ERROR(render_view_rgb8(scene, scene, view, width, height, par, rgb));
  return write_png(path, width, height, 3, rgb.data());
}

Status bank_psnr_per_view(const GaussianScene& decoded, const GaussianScene& reference, int width, int height,
                          const Parallel& par, std::vector<double>& psnr) {
  psnr.clear();
  for (int v = 0; v < kOrbitViewCount; ++v) {
    std::vector<uint8_t> a, b;
    EXG_RETURN_IF_ERROR(render_view_rgb8(decoded, reference, v, width, height, par, a));
    EXG_RETURN_IF_ERROR(render_view_rgb8(reference, reference, v, width, height, par, b));
    psnr.push_back(psnr_rgb8(a, b));
  }
  return Status();
}

}  // namespace exg
