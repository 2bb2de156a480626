#include "voxelize/hierarchy.h"

#include <algorithm>
#include <cmath>

namespace exg {

int voxel_index(float x, uint32_t resolution) {
  if (!(x >= -1.0f && x < 1.0f)) return -1;
  const float t = (x + 1.0f) * 0.5f * static_cast<float>(resolution);
  const int i = static_cast<int>(std::floor(t));
  return std::min(i, static_cast<int>(resolution) - 1);  // rounding at x just below 1
}

namespace {

struct Entry {
  uint32_t key;
  uint32_t gaussian;
  float opacity;
};

// Keeps, per key, the entry with the highest opacity (ties: lowest Gaussian index).
VoxelGrid reduce(std::vector<Entry>& entries, uint32_t resolution) {
  std::sort(entries.begin(), entries.end(), [](const Entry& a, const Entry& b) {
    if (a.key != b.key) return a.key < b.key;
    if (a.opacity != b.opacity) return a.opacity > b.opacity;
    return a.gaussian < b.gaussian;
  });
  VoxelGrid g;
  g.resolution = resolution;
  for (size_t i = 0; i < entries.size(); ++i) {
    if (i > 0 && entries[i].key == entries[i - 1].key) continue;
    g.keys.push_back(entries[i].key);
    g.representative.push_back(entries[i].gaussian);
  }
  return g;
}

}  // namespace

Status build_hierarchy(const GaussianScene& s, float tau, const std::vector<uint32_t>& resolutions,
                       std::vector<VoxelGrid>& levels) {
  levels.clear();
  if (resolutions.empty() || resolutions[0] == 0 || resolutions[0] > 1024)
    return Status(StatusCode::invalid_argument, "finest resolution must be in 1..1024");
  for (size_t l = 1; l < resolutions.size(); ++l)
    if (resolutions[l] * 2 != resolutions[l - 1])
      return Status(StatusCode::invalid_argument, "each voxel level must halve the previous resolution");
  const uint32_t R = resolutions[0];
  std::vector<Entry> entries;
  for (size_t i = 0; i < s.size(); ++i) {
    const float o = sigmoid(s.opacity_logits[i]);
    if (!(o > tau)) continue;
    const int x = voxel_index(s.positions[3 * i], R), y = voxel_index(s.positions[3 * i + 1], R),
              z = voxel_index(s.positions[3 * i + 2], R);
    if (x < 0 || y < 0 || z < 0) continue;
    entries.push_back({static_cast<uint32_t>(x) + R * (static_cast<uint32_t>(y) + R * static_cast<uint32_t>(z)),
                       static_cast<uint32_t>(i), o});
  }
  if (entries.empty())
    return Status(StatusCode::invalid_argument,
                  "no Gaussian with opacity above " + std::to_string(tau) + " lies inside the region");
  levels.push_back(reduce(entries, R));
  for (size_t l = 1; l < resolutions.size(); ++l) {
    const VoxelGrid& child = levels.back();
    const uint32_t cr = child.resolution, pr = resolutions[l];
    std::vector<Entry> up(child.keys.size());
    for (size_t v = 0; v < child.keys.size(); ++v) {
      const uint32_t k = child.keys[v];
      const uint32_t x = k % cr, y = (k / cr) % cr, z = k / (cr * cr);
      const uint32_t g = child.representative[v];
      up[v] = {x / 2 + pr * (y / 2 + pr * (z / 2)), g, sigmoid(s.opacity_logits[g])};
    }
    levels.push_back(reduce(up, pr));
  }
  return Status();
}

}  // namespace exg
