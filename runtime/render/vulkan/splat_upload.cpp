// Sets: GaussianScene -> input records in upload memory (or a staging buffer
// that record_preprocess copies into device memory), split into chunks that
// each fit one storage-buffer binding.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "lod/merge_levels.h"
#include "scene/covariance.h"
#include "render/vulkan/splat_renderer_impl.h"
#include "splat_bindings.h"

namespace exg {

bool parse_placement(const float* m, float model[12], float inverse[12], const char** reason) {
  for (int i = 0; i < 16; ++i)
    if (!std::isfinite(m[i])) {
      *reason = "placement matrix is not finite";
      return false;
    }
  if (m[12] != 0.0f || m[13] != 0.0f || m[14] != 0.0f || m[15] != 1.0f) {
    *reason = "placement matrix's last row must be 0 0 0 1 (row-major affine)";
    return false;
  }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) model[r * 4 + c] = m[r * 4 + c];
  // Inverse of the linear part by cofactors, in double.
  auto a = [&](int r, int c) { return static_cast<double>(m[r * 4 + c]); };
  const double c00 = a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1), c01 = a(1, 2) * a(2, 0) - a(1, 0) * a(2, 2),
               c02 = a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0);
  const double det = a(0, 0) * c00 + a(0, 1) * c01 + a(0, 2) * c02;
  double norm = 0;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) norm = std::max(norm, std::fabs(a(r, c)));
  if (!(std::fabs(det) > 1e-12 * norm * norm * norm) || !std::isfinite(det)) {
    *reason = "placement matrix is singular";
    return false;
  }
  const double inv[9] = {c00 / det, (a(0, 2) * a(2, 1) - a(0, 1) * a(2, 2)) / det, (a(0, 1) * a(1, 2) - a(0, 2) * a(1, 1)) / det,
                         c01 / det, (a(0, 0) * a(2, 2) - a(0, 2) * a(2, 0)) / det, (a(0, 2) * a(1, 0) - a(0, 0) * a(1, 2)) / det,
                         c02 / det, (a(0, 1) * a(2, 0) - a(0, 0) * a(2, 1)) / det, (a(0, 0) * a(1, 1) - a(0, 1) * a(1, 0)) / det};
  for (int r = 0; r < 3; ++r) {
    double t = 0;
    for (int c = 0; c < 3; ++c) {
      inverse[r * 4 + c] = static_cast<float>(inv[r * 3 + c]);
      t -= inv[r * 3 + c] * a(c, 3);
    }
    inverse[r * 4 + 3] = static_cast<float>(t);
  }
  return true;
}

namespace {

// Object-space sphere around every splat's 3-sigma ellipsoid: centres' box
// centre, then the farthest centre plus that splat's largest 3 sigma.
void bounding_sphere(const GaussianScene& scene, SplatSet& set) {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  const std::vector<float>& p = set.levels[0].positions;  // NaN where the splat is culled
  for (size_t i = 0; i < set.levels[0].count; ++i)
    for (int a = 0; a < 3; ++a)
      if (std::isfinite(p[3 * i + a])) lo[a] = std::min(lo[a], double(p[3 * i + a])), hi[a] = std::max(hi[a], double(p[3 * i + a]));
  set.radius = -1;
  if (!(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2])) return;
  double c[3], r = 0;
  for (int a = 0; a < 3; ++a) c[a] = 0.5 * (lo[a] + hi[a]);
  for (size_t i = 0; i < set.levels[0].count; ++i) {
    if (!std::isfinite(p[3 * i])) continue;
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += (p[3 * i + a] - c[a]) * (p[3 * i + a] - c[a]);
    const float* ls = &scene.log_scales[3 * i];
    r = std::max(r, std::sqrt(d2) + 3.0 * std::exp(double(std::max({ls[0], ls[1], ls[2]}))));
  }
  if (!std::isfinite(r)) r = 3.4e38;  // a huge splat: never culled
  for (int a = 0; a < 3; ++a) set.centre[a] = float(c[a]);
  set.radius = float(r * (1.0 + 1e-5));  // float rounding of the centre
}

}  // namespace

Status VulkanSplatRenderer::Impl::upload_set(const GaussianScene& scene, const SplatSetDesc& d, SplatSet& set) {
  const std::string bad = scene.check_consistent();
  if (!bad.empty()) return make_error(StatusCode::invalid_argument, "vulkan renderer", "scene: " + bad);
  if (scene.sh_degree < 0 || scene.sh_degree > 3)
    return make_error(StatusCode::invalid_argument, "vulkan renderer", "scene SH degree outside 0..3");
  if (d.placement != nullptr) {
    const char* reason = "";
    if (!parse_placement(d.placement, set.model, set.inverse, &reason))
      return make_error(StatusCode::invalid_argument, "vulkan renderer", reason);
  }
  if (!(d.lod_cell >= 0) || !std::isfinite(d.lod_cell))
    return make_error(StatusCode::invalid_argument, "vulkan renderer", "lod_cell must be finite and not negative");
  std::vector<LodLevel> built;
  if (d.levels == nullptr && d.lod_cell > 0 && d.lod_levels > 0)
    EXG_RETURN_IF_ERROR(build_lod_levels(scene, d.lod_cell, d.lod_levels, built, desc.parallel, d.lod_pixels));
  const std::vector<LodLevel>& coarse = d.levels != nullptr ? *d.levels : built;
  uint64_t n = scene.size();
  for (const LodLevel& c : coarse) n += c.scene.size();
  if (static_cast<uint64_t>(total) + n > max_total_splats_limit())
    return make_error(StatusCode::out_of_memory, "vulkan renderer",
                      "set of " + std::to_string(n) + " splats (all levels of detail) refused: with the " +
                          std::to_string(total) + " already added it exceeds the " +
                          std::to_string(max_total_splats_limit()) +
                          " splats all sets may hold together (max_splats, or maxStorageBufferRange / " +
                          std::to_string(EXG_PROJECTED_BYTES) + " bytes of projected data a splat)");
  set.sh_degree = scene.sh_degree;
  set.stride = static_cast<uint32_t>(EXG_SPLAT_HEADER_FLOATS + 3 * scene.sh_coeffs());
  set.antialiased = d.antialiased;
  EXG_RETURN_IF_ERROR(upload_level(scene, 0.0f, set));
  for (const LodLevel& c : coarse) {
    const Status st = upload_level(c.scene, c.cell, set);
    if (!st.ok()) {
      release_set(set);
      return st;
    }
  }
  bounding_sphere(scene, set);
  return Status::ok_status();
}
Status VulkanSplatRenderer::Impl::upload_level(const GaussianScene& scene, float cell, SplatSet& set) {
  set.levels.emplace_back();
  SplatLevel& level = set.levels.back();
  const size_t n = scene.size();
  level.cell = cell;
  level.count = static_cast<uint32_t>(n);
  level.positions.assign(scene.positions.begin(), scene.positions.end());
  const uint64_t per_chunk = chunk_limit(set.stride);
  const size_t K3 = static_cast<size_t>(3 * scene.sh_coeffs());
  for (size_t first = 0; first < n; first += per_chunk) {
    SplatChunk chunk;
    chunk.first = static_cast<uint32_t>(first);
    chunk.count = static_cast<uint32_t>(std::min<uint64_t>(per_chunk, n - first));
    const VkDeviceSize bytes = static_cast<VkDeviceSize>(chunk.count) * set.stride * sizeof(float);
    Status st = staged_upload ? create_buffer(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                                              MemoryUse::device, chunk.data)
                              : create_buffer(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::upload, chunk.data);
    if (st.ok() && staged_upload)
      st = create_buffer(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, MemoryUse::upload, chunk.staging);
    if (!st.ok()) {
      level.chunks.push_back(chunk);  // released with the rest
      release_set(set);
      return st;
    }
    float* out = static_cast<float*>((staged_upload ? chunk.staging : chunk.data).mapped);
    for (uint32_t k = 0; k < chunk.count; ++k, out += set.stride) {
      const size_t i = first + k;
      float sigma[6];
      const bool ok = gaussian_covariance3d(&scene.log_scales[3 * i], &scene.rotations[4 * i], sigma);
      // A NaN position is culled by the sort and by the preprocess alike.
      for (int c = 0; c < 3; ++c) out[c] = ok ? scene.positions[3 * i + c] : std::numeric_limits<float>::quiet_NaN();
      if (!ok) std::memcpy(&level.positions[3 * i], out, 3 * sizeof(float));
      out[3] = sigmoid(scene.opacity_logits[i]);
      for (int c = 0; c < 6; ++c) out[4 + c] = ok ? sigma[c] : 0.0f;
      std::memcpy(out + EXG_SPLAT_HEADER_FLOATS, &scene.sh[i * K3], K3 * sizeof(float));
    }
    level.chunks.push_back(chunk);
  }
  return Status::ok_status();
}

}  // namespace exg
