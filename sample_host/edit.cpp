#include "edit.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <functional>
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

namespace {
// Cell by cell along o + t d (cell units) from t0 (Amanatides and Woo's
// traversal), inside [lo, hi) per axis, at most max_steps cells: the first
// occupied cell (remove) or the empty one before it (add; with add_at_exit,
// the last empty cell when the ray leaves the box without meeting one).
bool march(const float o[3], const float d[3], float t0, const int32_t lo[3], const int32_t hi[3], size_t max_steps,
           const std::function<bool(const int32_t*)>& occupied, BrushMode mode, bool add_at_exit, int32_t out[3]) {
  int32_t c[3], step[3];
  float next[3], delta[3];
  const float tin = t0 + 1e-4f;
  for (int a = 0; a < 3; ++a) {
    const float x = o[a] + tin * d[a];
    c[a] = std::min(hi[a] - 1, std::max(lo[a], static_cast<int32_t>(std::floor(x))));
    step[a] = d[a] > 0 ? 1 : -1;
    delta[a] = std::fabs(d[a]) > 1e-12f ? std::fabs(1.0f / d[a]) : 1e30f;
    const float edge = static_cast<float>(d[a] > 0 ? c[a] + 1 : c[a]);
    next[a] = std::fabs(d[a]) > 1e-12f ? (edge - o[a]) / d[a] : 1e30f;
  }
  bool have_before = false;
  int32_t before[3] = {0, 0, 0};
  for (size_t k = 0; k < max_steps; ++k) {
    if (occupied(c)) {
      if (mode == BrushMode::remove) return std::copy(c, c + 3, out), true;
      if (!have_before) return false;  // the ray starts inside the volume: nothing to add before it
      return std::copy(before, before + 3, out), true;
    }
    std::copy(c, c + 3, before);
    have_before = true;
    const int a = next[0] < next[1] ? (next[0] < next[2] ? 0 : 2) : (next[1] < next[2] ? 1 : 2);
    c[a] += step[a];
    next[a] += delta[a];
    if (c[a] < lo[a] || c[a] >= hi[a]) break;
  }
  if (mode == BrushMode::remove || !add_at_exit) return false;
  return std::copy(before, before + 3, out), true;
}
}  // namespace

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
  const int32_t lo[3] = {0, 0, 0}, R = static_cast<int32_t>(resolution), hi[3] = {R, R, R};
  return march(o, d, t0, lo, hi, 3 * resolution + 3,
               [&](const int32_t* c) { return occupied.count({uint32_t(c[0]), uint32_t(c[1]), uint32_t(c[2])}) > 0; }, mode,
               true, out);
}

bool pick_lattice_cell(float cell_metres, const std::function<bool(const int32_t*)>& occupied, const float origin[3],
                       const float direction[3], BrushMode mode, size_t max_cells, int32_t out[3]) {
  if (!(cell_metres > 0)) return false;
  float o[3], d[3];
  for (int a = 0; a < 3; ++a) o[a] = origin[a] / cell_metres, d[a] = direction[a];
  const int32_t lo[3] = {-4194304, -4194304, -4194304}, hi[3] = {4194305, 4194305, 4194305};
  for (int a = 0; a < 3; ++a)
    if (!(o[a] > float(lo[a]) && o[a] < float(hi[a]))) return false;  // beyond the lattice (or not a number)
  return march(o, d, 0, lo, hi, max_cells, occupied, mode, false, out);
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
    if (end == p || v[i] < -4194304 || v[i] > 4194304 || (i < 2 ? *end != ',' : *end != '\0'))
      return error = "--edit: the cell must be x,y,z (whole numbers within +-4194304), not \"" + xyz + "\"", false;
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
