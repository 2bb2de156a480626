// The exemplar region: a cube in the source scene mapped to canonical [-1, 1)^3
// by a similarity. Canonical space is right-handed with +y = the exemplar's up
// (glTF-like), so hosts can place generated volumes without knowing the capture's
// axis convention.
#pragma once

#include <vector>

#include "core/math3.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg {

struct RegionOptions {
  bool has_center = false;
  float center[3] = {0, 0, 0};  // source units
  bool has_size = false;
  float size = 0;               // cube edge, source units
  float yaw_degrees = 0;        // rotation about the up axis
  bool has_up = false;
  float up[3] = {0, -1, 0};     // default: from the scene's axis convention
  float margin = 1.02f;         // default cube = bounding box's largest side * margin
};

struct Region {
  float center[3];
  float size;
  float yaw_degrees;
  float up[3];
  Similarity to_canonical;
  Similarity from_canonical;
};

// Resolves the options against the Gaussians flagged in `kept` (the default cube
// fits their bounding box in the region's rotated frame).
Status resolve_region(const RegionOptions& options, const GaussianScene& scene, const std::vector<uint8_t>& kept,
                      Region& out);

}  // namespace exg
