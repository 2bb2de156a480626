// Per frame, before the sort: which sets the view can see (bounding sphere
// against the frustum's planes) and which level each draws (the pixel rule with
// hysteresis, then the splat budget, farthest sets first).
#include <algorithm>
#include <cmath>
#include <numeric>

#include "render/vulkan/splat_renderer_impl.h"

namespace exg {
namespace {

constexpr float kMarginPixels = 4;   // the screen-space dilation reaches about 2 pixels beyond 3 sigma
constexpr float kHysteresis = 1.25f;  // a coarser level waits until its cell is this much below the limit

struct Placed {
  float centre[3];  // camera space
  float radius;     // world units
  float scale;      // largest axis scale of the placement
};

Placed place(const SplatSet& s, const Camera& cam) {
  Placed p{};
  const float* m = s.model;
  float w[3];
  for (int r = 0; r < 3; ++r) w[r] = m[r * 4] * s.centre[0] + m[r * 4 + 1] * s.centre[1] + m[r * 4 + 2] * s.centre[2] + m[r * 4 + 3];
  for (int r = 0; r < 3; ++r) p.centre[r] = cam.R[r * 3] * w[0] + cam.R[r * 3 + 1] * w[1] + cam.R[r * 3 + 2] * w[2] + cam.t[r];
  float scale = 0;
  for (int c = 0; c < 3; ++c) scale = std::max(scale, std::sqrt(m[c] * m[c] + m[4 + c] * m[4 + c] + m[8 + c] * m[8 + c]));
  p.scale = scale;
  p.radius = s.radius * scale;
  return p;
}

// The sphere reaches into the frustum (conservative: planes through the eye at
// the image's edges widened by the margin, and the near cull plane).
bool in_frustum(const Placed& p, const Camera& cam) {
  const float* c = p.centre;
  if (c[2] + p.radius <= kNearZ) return false;
  const float left = -kMarginPixels - cam.cx, right = float(cam.width) + kMarginPixels - cam.cx;
  const float top = -kMarginPixels - cam.cy, bottom = float(cam.height) + kMarginPixels - cam.cy;
  // pixel x >= left  <=>  fx x - left z >= 0; outside when the signed distance < -radius.
  const float planes[4][3] = {{cam.fx, 0, -left}, {-cam.fx, 0, right}, {0, cam.fy, -top}, {0, -cam.fy, bottom}};
  for (const auto& n : planes) {
    const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if ((n[0] * c[0] + n[1] * c[1] + n[2] * c[2]) / len < -p.radius) return false;
  }
  return true;
}

// Pixels a level's cell spans at the set's nearest depth.
float cell_pixels(const SplatLevel& l, const Placed& p, const Camera& cam) {
  const float z = std::max(p.centre[2] - p.radius, kNearZ);
  return std::max(cam.fx, cam.fy) * l.cell * p.scale / z;
}

uint32_t coarsest_within(const SplatSet& s, const Placed& p, const Camera& cam, float limit) {
  uint32_t best = 0;
  for (uint32_t k = 1; k < s.levels.size(); ++k)
    if (cell_pixels(s.levels[k], p, cam) <= limit) best = k;
  return best;
}

}  // namespace

bool VulkanSplatRenderer::Impl::select_levels(const SplatView& v) {
  const Camera& cam = v.camera;
  std::vector<uint32_t>& next = selection_next;
  std::vector<float>& depth = set_depths;
  next.assign(sets.size(), 0u);
  depth.assign(sets.size(), 0.0f);
  uint64_t drawn = 0;
  for (size_t i = 0; i < sets.size(); ++i) {
    SplatSet& s = sets[i];
    const Placed p = place(s, cam);
    s.visible = s.radius >= 0 && in_frustum(p, cam);
    depth[i] = p.centre[2];
    if (!(v.lod_pixels > 0) || s.levels.size() < 2) {
      s.quality_level = 0;
    } else if (s.visible) {
      uint32_t& q = s.quality_level;
      q = std::min<uint32_t>(q, uint32_t(s.levels.size() - 1));
      if (q > 0 && cell_pixels(s.levels[q], p, cam) > v.lod_pixels)
        q = coarsest_within(s, p, cam, v.lod_pixels);  // finer at once: quality first
      else
        q = std::max(q, coarsest_within(s, p, cam, v.lod_pixels / kHysteresis));
    }
    s.drawn_level = s.quality_level;
    if (s.visible) drawn += s.levels[s.drawn_level].count;
  }
  stats.over_budget = false;
  if (v.splat_budget > 0 && drawn > v.splat_budget) {
    far_first.resize(sets.size());
    std::iota(far_first.begin(), far_first.end(), 0u);
    std::stable_sort(far_first.begin(), far_first.end(), [&](uint32_t a, uint32_t b) { return depth[a] > depth[b]; });
    for (uint32_t i : far_first) {
      SplatSet& s = sets[i];
      if (!s.visible) continue;
      while (drawn > v.splat_budget && s.drawn_level + 1 < s.levels.size()) {
        drawn -= s.levels[s.drawn_level].count;
        ++s.drawn_level;
        drawn += s.levels[s.drawn_level].count;
      }
      if (s.drawn_level != s.quality_level) ++stats.sets_coarsened;
      if (drawn <= v.splat_budget) break;
    }
    stats.over_budget = drawn > v.splat_budget;
  }
  for (size_t i = 0; i < sets.size(); ++i) {
    const SplatSet& s = sets[i];
    next[i] = s.visible ? s.drawn_level : ~0u;
    if (s.visible) {
      ++stats.sets_drawn;
      ++stats.sets_at_level[std::min<uint32_t>(s.drawn_level, 3)];
    } else {
      ++stats.sets_culled;
    }
  }
  stats.selected = drawn;
  const bool changed = next != selection;
  selection.swap(next);
  return changed;
}

}  // namespace exg
