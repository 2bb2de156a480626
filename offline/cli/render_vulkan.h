// `excellgen render --backend vulkan`: the scene through the Vulkan renderer in
// the headless helper, N frames, the median frame time and its split.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "render/camera.h"
#include "reference/raster/cpu_rasterizer.h"
#include "scene/gaussian_scene.h"

namespace exg::cli {

struct VulkanRenderReport {
  std::string device;
  double frame_ms = 0, preprocess_ms = 0, sort_ms = 0, draw_ms = 0;  // medians over the frames
  bool gpu_timestamps = false;
  uint32_t sorted = 0;
};

// rgba <- the last frame, RGBA8. unsupported when this build has no Vulkan.
Status render_vulkan(const GaussianScene& scene, const Camera& cam, const RasterSettings& settings, int frames,
                     const Parallel& par, std::vector<uint8_t>& rgba, VulkanRenderReport& report);

}  // namespace exg::cli
