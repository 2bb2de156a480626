// The fixed set of documented cameras that frame a scene, so every backend (CPU
// reference, Vulkan) renders the same picture for `--view K`:
//   K = 0..7  orbit at 20 degrees above the horizon, azimuth K * 45 degrees
//             (K = 0 "front": camera on the -forward side looking along +forward,
//             where forward is +z for y-up/-y-up scenes),
//   K = 8     high view, 70 degrees above the horizon, azimuth 0.
// Framing: the robust bounds' sphere fills the smaller field of view (45 degrees
// vertical), with 5% margin. Up is -y for RDF/unknown scenes, +y for RUB.
#pragma once

#include "render/camera.h"
#include "scene/gaussian_scene.h"
#include "scene/scene_bounds.h"

namespace exg {

constexpr int kOrbitViewCount = 9;
constexpr float kOrbitFovY = 0.78539816f;  // 45 degrees

// World up for a convention (unit vector).
void up_vector(AxisConvention axes, float up[3]);
// Camera for view k (0 <= k < kOrbitViewCount) around the bounds.
Camera orbit_view(const SceneBounds& bounds, AxisConvention axes, int k, int width, int height);
const char* orbit_view_name(int k);

}  // namespace exg
