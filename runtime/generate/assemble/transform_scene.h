// Applies a similarity (uniform scale, rotation, translation) to Gaussians:
// positions transformed, rotations composed, log-scales + log(scale), SH bands
// 1..3 rotated, so the moved scene renders as the original seen from a moved camera.
#pragma once

#include "core/math3.h"
#include "scene/gaussian_scene.h"

namespace exg {

// In place; `R` in `xf` must be a proper rotation.
void transform_scene(const Similarity& xf, GaussianScene& scene);

}  // namespace exg
