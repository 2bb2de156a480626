// What quantisation costs: reference renders of the de-quantised bank against
// the unquantised selection (same Gaussians, same scale clamp) from every
// documented orbit view, as PSNR of the 8-bit RGB images.
#pragma once

#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include <string>

#include "scene/gaussian_scene.h"

namespace exg {

// PSNR (dB) of two 8-bit images of equal size; 99 when identical.
double psnr_rgb8(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b);

// Renders `scene` from orbit view `view` (framed on `framing`) into RGB8.
Status render_view_rgb8(const GaussianScene& scene, const GaussianScene& framing, int view, int width, int height,
                        const Parallel& par, std::vector<uint8_t>& rgb);

// The same, written as an RGB PNG at `path` (the CLI's --render pictures).
Status render_view_png(const GaussianScene& scene, int view, int width, int height, const Parallel& par,
                       const std::string& path);

// PSNR per documented view of `decoded` against `reference`, both framed on `reference`.
Status bank_psnr_per_view(const GaussianScene& decoded, const GaussianScene& reference, int width, int height,
                          const Parallel& par, std::vector<double>& psnr);

}  // namespace exg
