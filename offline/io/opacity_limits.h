// Opacity at its ends. Alpha 0 and 1 have infinite logits, which some tools
// write (PlayCanvas's splat-transform writes -inf for a quantised alpha of 0);
// readers clamp alpha to [eps, 1 - eps] as common converters do, so a file
// read here and by those tools gives the same splats.
#pragma once

#include <cmath>

namespace exg::io {

constexpr double kOpacityEps = 1e-6;

// The logit of alpha 1 - eps (opaque) or eps: +-13.8155.
inline float saturated_opacity_logit(bool opaque) {
  const float l = static_cast<float>(std::log((1.0 - kOpacityEps) / kOpacityEps));
  return opaque ? l : -l;
}

// True for logits at (or past) the clamp: what `info` counts as saturated.
inline bool is_saturated_opacity_logit(float logit) { return std::fabs(logit) >= saturated_opacity_logit(true) * 0.9999f; }

}  // namespace exg::io
