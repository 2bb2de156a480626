#include "edit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <set>

namespace host {

size_t apply_stroke(std::vector<uint32_t>& cells, const BrushStroke& s, uint32_t resolution) {
  // Cells as their linear index in the grid: the set keeps them unique and in
  // z, y, x order, so a saved level lists them as the SDK does.
  const uint64_t R = resolution;
  auto key = [R](uint64_t x, uint64_t y, uint64_t z) { return (z * R + y) * R + x; };
  std::set<uint64_t> set;
  for (size_t i = 0; i + 2 < cells.size(); i += 3) set.insert(key(cells[i], cells[i + 1], cells[i + 2]));
  const int32_t reach = static_cast<int32_t>(std::floor(std::fmax(0.0f, s.radius)));
  const float r2 = s.radius * s.radius;
  const int32_t n = static_cast<int32_t>(resolution);
  size_t changed = 0;
  for (int32_t dz = -reach; dz <= reach; ++dz)
    for (int32_t dy = -reach; dy <= reach; ++dy)
      for (int32_t dx = -reach; dx <= reach; ++dx) {
        if (static_cast<float>(dx * dx + dy * dy + dz * dz) > r2) continue;
        const int32_t x = s.centre[0] + dx, y = s.centre[1] + dy, z = s.centre[2] + dz;
        if (x < 0 || y < 0 || z < 0 || x >= n || y >= n || z >= n) continue;
        const uint64_t c = key(uint64_t(x), uint64_t(y), uint64_t(z));
        changed += s.mode == BrushMode::add ? set.insert(c).second : set.erase(c);
      }
  cells.clear();
  for (const uint64_t c : set) cells.insert(cells.end(), {uint32_t(c % R), uint32_t(c / R % R), uint32_t(c / (R * R))});
  return changed;
}

bool pick_cell(const exg_placement& p, uint32_t resolution, const std::vector<uint32_t>& cells, const float origin[3],
               const float direction[3], BrushMode mode, int32_t out[3]) {
  if (!(p.scale > 0) || resolution == 0) return false;
  // Into grid units: canonical c = R^T (x - t) / scale in [-1, 1], grid g = (c + 1) resolution / 2.
  const float k = 0.5f * static_cast<float>(resolution) / p.scale;
  float o[3], d[3];
  for (int a = 0; a < 3; ++a) {
    float oc = 0, dc = 0;
    for (int r = 0; r < 3; ++r) {
      oc += p.rotation[3 * r + a] * (origin[r] - p.translation[r]);
      dc += p.rotation[3 * r + a] * direction[r];
    }
    o[a] = oc * k + 0.5f * static_cast<float>(resolution);
    d[a] = dc * k;
  }
  // Where the ray enters the grid's box [0, resolution]^3 (slabs).
  const float n = static_cast<float>(resolution);
  float t0 = 0, t1 = 1e30f;
  for (int a = 0; a < 3; ++a) {
    if (std::fabs(d[a]) < 1e-12f) {
      if (o[a] < 0 || o[a] > n) return false;
      continue;
    }
    float ta = (0 - o[a]) / d[a], tb = (n - o[a]) / d[a];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::fmax(t0, ta), t1 = std::fmin(t1, tb);
  }
  if (t0 > t1) return false;
  std::set<std::array<uint32_t, 3>> occupied;
  for (size_t i = 0; i + 2 < cells.size(); i += 3) occupied.insert({cells[i], cells[i + 1], cells[i + 2]});
  // Cell by cell along the ray (Amanatides and Woo's traversal).
  int32_t c[3], step[3];
  float next[3], delta[3];
  const float tin = t0 + 1e-4f;
  for (int a = 0; a < 3; ++a) {
    const float x = o[a] + tin * d[a];
    c[a] = std::min(static_cast<int32_t>(resolution) - 1, std::max(0, static_cast<int32_t>(std::floor(x))));
    step[a] = d[a] > 0 ? 1 : -1;
    delta[a] = std::fabs(d[a]) > 1e-12f ? std::fabs(1.0f / d[a]) : 1e30f;
    const float edge = static_cast<float>(d[a] > 0 ? c[a] + 1 : c[a]);
    next[a] = std::fabs(d[a]) > 1e-12f ? (edge - o[a]) / d[a] : 1e30f;
  }
  int32_t before[3] = {-1, -1, -1};
  for (;;) {
    if (occupied.count({static_cast<uint32_t>(c[0]), static_cast<uint32_t>(c[1]), static_cast<uint32_t>(c[2])})) {
      if (mode == BrushMode::remove) return std::copy(c, c + 3, out), true;
      if (before[0] < 0) return false;  // the ray starts inside the volume: nothing to add before it
      return std::copy(before, before + 3, out), true;
    }
    std::copy(c, c + 3, before);
    const int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
    c[a] += step[a];
    next[a] += delta[a];
    if (c[a] < 0 || c[a] >= static_cast<int32_t>(resolution)) break;
  }
  if (mode == BrushMode::remove) return false;
  return std::copy(before, before + 3, out), true;  // no cell met: the last empty cell inside the grid
}

bool parse_edit(const std::string& text, std::string& volume, BrushStroke& stroke, std::string& error) {
  const size_t a = text.find(':'), b = a == std::string::npos ? a : text.find(':', a + 1);
  if (a == std::string::npos || b == std::string::npos || a == 0)
    return error = "--edit needs NAME:add|remove:x,y,z[:radius], not \"" + text + "\"", false;
  volume = text.substr(0, a);
  const std::string mode = text.substr(a + 1, b - a - 1);
  if (mode != "add" && mode != "remove") return error = "--edit: the brush is \"add\" or \"remove\", not \"" + mode + "\"", false;
  stroke.mode = mode == "add" ? BrushMode::add : BrushMode::remove;
  const std::string rest = text.substr(b + 1);
  const size_t c = rest.find(':');
  const std::string xyz = rest.substr(0, c);
  long v[3];
  const char* p = xyz.c_str();
  for (int i = 0; i < 3; ++i) {
    char* end = nullptr;
    v[i] = std::strtol(p, &end, 10);
    if (end == p || v[i] < 0 || v[i] > 65535 || (i < 2 ? *end != ',' : *end != '\0'))
      return error = "--edit: the cell must be x,y,z (whole numbers in 0..65535), not \"" + xyz + "\"", false;
    stroke.centre[i] = static_cast<int32_t>(v[i]);
    p = end + 1;
  }
  stroke.radius = 1;
  if (c != std::string::npos) {
    const std::string r = rest.substr(c + 1);
    char* end = nullptr;
    stroke.radius = std::strtof(r.c_str(), &end);
    if (r.empty() || *end != '\0' || !(stroke.radius >= 0 && stroke.radius <= 64))
      return error = "--edit: the radius must be a number of cells in 0..64, not \"" + r + "\"", false;
  }
  return true;
}

}  // namespace host
