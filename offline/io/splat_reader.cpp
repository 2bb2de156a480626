// `.splat`: 32-byte records (float32 position, float32 linear scale, RGBA8 with
// A = opacity, quaternion bytes q*128+128 w-first). No header, no SH beyond DC.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "io/opacity_limits.h"
#include "io/scene_io.h"

namespace exg::io {

// Opacity bytes 0 and 255 would map to infinite logits: clamped (io/opacity_limits.h).
constexpr float kOpacityEpsF = static_cast<float>(kOpacityEps);

Status read_splat(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  if (size == 0) return make_error(StatusCode::malformed, name, "empty file");
  if (size % 32 != 0)
    return make_error(StatusCode::malformed, name,
                      "size " + std::to_string(size) + " bytes is not a multiple of the 32-byte .splat record (truncated? " +
                          std::to_string(size % 32) + " bytes left over after record " + std::to_string(size / 32) + ")");
  const size_t n = size / 32;
  GaussianScene scene;
  scene.sh_degree = 0;
  scene.source_axes = scene.axes = AxisConvention::rdf;
  scene.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const uint8_t* rec = data + 32 * i;
    float f[6];
    std::memcpy(f, rec, sizeof f);
    for (int k = 0; k < 6; ++k) {
      if (!std::isfinite(f[k]))
        return make_error(StatusCode::malformed, name,
                          "record " + std::to_string(i) + (k < 3 ? ", position" : ", scale") + " component " +
                              std::to_string(k % 3) + " is " + (std::isnan(f[k]) ? "NaN" : "infinite"));
      if (k >= 3 && f[k] < 0)
        return make_error(StatusCode::malformed, name,
                          "record " + std::to_string(i) + ", scale component " + std::to_string(k - 3) + " is negative");
    }
    for (int c = 0; c < 3; ++c) {
      scene.positions[3 * i + c] = f[c];
      scene.log_scales[3 * i + c] = std::log(std::max(f[3 + c], 1e-30f));
      scene.sh[3 * i + c] = (static_cast<float>(rec[24 + c]) / 255.0f - 0.5f) / kShC0;
    }
    const float a = std::min(std::max(static_cast<float>(rec[27]) / 255.0f, kOpacityEpsF), 1.0f - kOpacityEpsF);
    scene.opacity_logits[i] = std::log(a / (1.0f - a));
    for (int c = 0; c < 4; ++c) scene.rotations[4 * i + c] = (static_cast<float>(rec[28 + c]) - 128.0f) / 128.0f;
  }
  out = std::move(scene);
  return Status();
}

}  // namespace exg::io
