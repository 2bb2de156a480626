// Comparing scenes by their pictures: the CPU reference render of documented
// view 0 (framed on a reference scene so both pictures share one camera) and
// the PSNR between two renders, over the whole frame or the covered pixels.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"
#include "scene/scene_bounds.h"
#include "util/thread_pool.h"

namespace exg::test {

inline exg::Image render_view0(const GaussianScene& s, const GaussianScene& framing) {
  exg::ThreadPool pool(2);
  const exg::Camera cam = exg::orbit_view(exg::robust_bounds(framing), framing.axes, 0, 320, 180);
  exg::Image img;
  const Status st = exg::render_reference(s, cam, exg::RasterSettings{}, pool.parallel(), img);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return img;
}

// PSNR over RGB clamped to [0, 1]; `foreground`: only pixels either image covers
// (alpha > 1/255), since the black background is most of the frame.
inline double psnr(const exg::Image& a, const exg::Image& b, bool foreground) {
  REQUIRE(a.rgba.size() == b.rgba.size());
  double se = 0;
  size_t count = 0;
  for (size_t p = 0; p < a.rgba.size(); p += 4) {
    if (foreground && a.rgba[p + 3] <= 1.0f / 255.0f && b.rgba[p + 3] <= 1.0f / 255.0f) continue;
    for (size_t c = 0; c < 3; ++c) {
      const double d = std::min(1.0f, std::max(0.0f, a.rgba[p + c])) - std::min(1.0f, std::max(0.0f, b.rgba[p + c]));
      se += d * d;
      ++count;
    }
  }
  REQUIRE(count > 0);
  const double mse = se / static_cast<double>(count);
  return mse == 0 ? 200.0 : 10.0 * std::log10(1.0 / mse);
}

}  // namespace exg::test
