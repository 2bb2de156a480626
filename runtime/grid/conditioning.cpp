#include "grid/conditioning.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <utility>

namespace exg {
namespace {

constexpr uint32_t kMaxResolution = 1024;
// Canonical space is [-1, 1)^3: coordinates beyond this are a units mistake
// (a mesh in centimetres, say), and rejecting them keeps every index cast safe.
constexpr double kMaxAbsCoordinate = 1000.0;
const char* const kAxis[3] = {"x", "y", "z"};

Status bad(const std::string& message) { return Status(StatusCode::invalid_argument, message); }

std::string grid_name(uint32_t r) { return std::to_string(r) + "^3"; }

std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Status check_resolution(uint32_t r) {
  if (r < 1 || r > kMaxResolution)
    return bad("coarse resolution " + std::to_string(r) + " is outside 1.." + std::to_string(kMaxResolution));
  return Status();
}

// Empty string when v is a usable coordinate, otherwise why not.
std::string coordinate_problem(double v) {
  if (std::isnan(v)) return "is NaN";
  if (std::isinf(v)) return "is infinite";
  if (std::fabs(v) > kMaxAbsCoordinate)
    return "= " + format_value(v) + " is outside +-1000 canonical units (fit the volume into [-1, 1)^3 first)";
  return std::string();
}

Status check_point(const float p[3], const std::string& what) {
  for (int a = 0; a < 3; ++a) {
    const std::string why = coordinate_problem(p[a]);
    if (!why.empty()) return bad(what + " " + kAxis[a] + " " + why);
  }
  return Status();
}

// Grid coordinate of a canonical coordinate: cell x covers [x, x+1) of it.
double grid_t(double v, uint32_t r) { return (v + 1.0) * 0.5 * r; }
double cell_lo(int64_t i, uint32_t r) { return -1.0 + 2.0 * static_cast<double>(i) / r; }
double cell_centre(int64_t i, uint32_t r) { return -1.0 + (2.0 * static_cast<double>(i) + 1.0) / r; }

// Clamps [lo, hi] to the grid; false when nothing is left.
bool clamp_range(int64_t& lo, int64_t& hi, uint32_t r) {
  lo = std::max<int64_t>(lo, 0);
  hi = std::min<int64_t>(hi, static_cast<int64_t>(r) - 1);
  return lo <= hi;
}

// Cells whose closed extent meets [a, b] (a <= b).
bool touched_cells(double a, double b, uint32_t r, int64_t& lo, int64_t& hi) {
  lo = static_cast<int64_t>(std::ceil(grid_t(a, r))) - 1;
  hi = static_cast<int64_t>(std::floor(grid_t(b, r)));
  return clamp_range(lo, hi, r);
}

// Cells whose centres lie in [a, b]: an estimate refined by the exact centre test,
// so the result matches a brute-force comparison bit for bit.
bool centre_cells(double a, double b, uint32_t r, int64_t& lo, int64_t& hi) {
  lo = static_cast<int64_t>(std::floor(grid_t(a, r) - 0.5));
  hi = static_cast<int64_t>(std::ceil(grid_t(b, r) - 0.5));
  if (!clamp_range(lo, hi, r)) return false;
  while (lo <= hi && cell_centre(lo, r) < a) ++lo;
  while (hi >= lo && cell_centre(hi, r) > b) --hi;
  return lo <= hi;
}

Status finish(std::vector<uint32_t>& keys, uint32_t r, VoxelSet& out) {
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  if (keys.empty()) return bad("the volume covers no cell of the " + grid_name(r) + " grid");
  out.resolution = r;
  out.keys = std::move(keys);
  out.features.clear();
  return Status();
}

uint32_t key(int64_t x, int64_t y, int64_t z, uint32_t r) {
  return VoxelSet::key_of(static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z), r);
}

struct V3 {
  double v[3];
  double operator[](int i) const { return v[i]; }
};
V3 sub(const V3& a, const V3& b) { return {{a[0] - b[0], a[1] - b[1], a[2] - b[2]}}; }
V3 cross(const V3& a, const V3& b) {
  return {{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]}};
}
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// Separating-axis test of a triangle against the closed cube centre c, half size h
// (Akenine-Moeller): the 3 box normals, the triangle normal, and the 9 cross
// products of triangle edges with box axes. Touching counts as overlap.
bool triangle_overlaps_cube(const V3& c, double h, const V3 tri[3]) {
  const V3 v[3] = {sub(tri[0], c), sub(tri[1], c), sub(tri[2], c)};
  for (int a = 0; a < 3; ++a) {
    if (std::min({v[0][a], v[1][a], v[2][a]}) > h || std::max({v[0][a], v[1][a], v[2][a]}) < -h) return false;
  }
  const V3 e[3] = {sub(v[1], v[0]), sub(v[2], v[1]), sub(v[0], v[2])};
  const V3 n = cross(e[0], e[1]);
  if (std::fabs(dot(n, v[0])) > h * (std::fabs(n[0]) + std::fabs(n[1]) + std::fabs(n[2]))) return false;
  for (const V3& edge : e) {
    for (int a = 0; a < 3; ++a) {
      V3 unit{{0, 0, 0}};
      unit.v[a] = 1;
      const V3 axis = cross(edge, unit);
      const double p0 = dot(axis, v[0]), p1 = dot(axis, v[1]), p2 = dot(axis, v[2]);
      const double rad = h * (std::fabs(axis[0]) + std::fabs(axis[1]) + std::fabs(axis[2]));
      if (std::min({p0, p1, p2}) > rad || std::max({p0, p1, p2}) < -rad) return false;
    }
  }
  return true;
}

// Marks the cells a triangle overlaps. Only cells near its plane are tested: per
// column along the normal's dominant axis, the plane's range over the column.
void surface_cells(const V3 tri[3], const V3& n, uint32_t r, std::vector<uint32_t>& keys) {
  int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    const double mn = std::min({tri[0][a], tri[1][a], tri[2][a]});
    const double mx = std::max({tri[0][a], tri[1][a], tri[2][a]});
    if (!touched_cells(mn, mx, r, lo[a], hi[a])) return;
  }
  int k = 0;
  for (int a = 1; a < 3; ++a)
    if (std::fabs(n[a]) > std::fabs(n[k])) k = a;
  const int i = (k + 1) % 3, j = (k + 2) % 3;
  const double d = dot(n, tri[0]);
  const double kmin = std::min({tri[0][k], tri[1][k], tri[2][k]});
  const double kmax = std::max({tri[0][k], tri[1][k], tri[2][k]});
  const double h = 1.0 / r;
  const double eps = 1e-9;  // rounding slack; the exact test decides
  int64_t c[3];
  for (c[i] = lo[i]; c[i] <= hi[i]; ++c[i]) {
    for (c[j] = lo[j]; c[j] <= hi[j]; ++c[j]) {
      double pmin = HUGE_VAL, pmax = -HUGE_VAL;
      for (int corner = 0; corner < 4; ++corner) {
        const double pi = cell_lo(c[i] + (corner & 1), r), pj = cell_lo(c[j] + (corner >> 1), r);
        const double pk = (d - n[i] * pi - n[j] * pj) / n[k];
        pmin = std::min(pmin, pk);
        pmax = std::max(pmax, pk);
      }
      pmin = std::max(pmin, kmin) - eps;
      pmax = std::min(pmax, kmax) + eps;
      int64_t klo, khi;
      if (pmin > pmax || !touched_cells(pmin, pmax, r, klo, khi)) continue;
      for (c[k] = std::max(klo, lo[k]); c[k] <= std::min(khi, hi[k]); ++c[k]) {
        const V3 centre{{cell_centre(c[0], r), cell_centre(c[1], r), cell_centre(c[2], r)}};
        if (triangle_overlaps_cube(centre, h, tri)) keys.push_back(key(c[0], c[1], c[2], r));
      }
    }
  }
}

// Ray from each cell centre along +x (the y-z origin nudged by a fixed, tiny,
// irrational-looking offset so rays miss shared edges and vertices of meshes
// built on nice coordinates). Records (row, x of the crossing) per triangle.
struct Crossing {
  uint64_t row;
  double x;
  bool operator<(const Crossing& o) const { return row != o.row ? row < o.row : x < o.x; }
};

void ray_crossings(const V3 tri[3], uint32_t r, double jy, double jz, std::vector<Crossing>& out) {
  const double ymin = std::min({tri[0][1], tri[1][1], tri[2][1]}) - jy;
  const double ymax = std::max({tri[0][1], tri[1][1], tri[2][1]}) - jy;
  const double zmin = std::min({tri[0][2], tri[1][2], tri[2][2]}) - jz;
  const double zmax = std::max({tri[0][2], tri[1][2], tri[2][2]}) - jz;
  int64_t ylo, yhi, zlo, zhi;
  if (!centre_cells(ymin, ymax, r, ylo, yhi) || !centre_cells(zmin, zmax, r, zlo, zhi)) return;
  const double area = (tri[1][1] - tri[0][1]) * (tri[2][2] - tri[0][2]) - (tri[1][2] - tri[0][2]) * (tri[2][1] - tri[0][1]);
  if (area == 0) return;  // parallel to the ray
  for (int64_t z = zlo; z <= zhi; ++z) {
    for (int64_t y = ylo; y <= yhi; ++y) {
      const double py = cell_centre(y, r) + jy, pz = cell_centre(z, r) + jz;
      double w[3];
      for (int e = 0; e < 3; ++e) {
        const V3& a = tri[(e + 1) % 3];
        const V3& b = tri[(e + 2) % 3];
        w[e] = (b[1] - a[1]) * (pz - a[2]) - (b[2] - a[2]) * (py - a[1]);
      }
      const bool inside = (w[0] >= 0 && w[1] >= 0 && w[2] >= 0) || (w[0] <= 0 && w[1] <= 0 && w[2] <= 0);
      if (!inside) continue;
      const double x = (w[0] * tri[0][0] + w[1] * tri[1][0] + w[2] * tri[2][0]) / (w[0] + w[1] + w[2]);
      out.push_back({static_cast<uint64_t>(y) + static_cast<uint64_t>(r) * static_cast<uint64_t>(z), x});
    }
  }
}

// Cells whose centre has an odd number of crossings on its +x side.
void inside_cells(std::vector<Crossing>& crossings, uint32_t r, std::vector<uint32_t>& keys) {
  std::sort(crossings.begin(), crossings.end());
  for (size_t begin = 0; begin < crossings.size();) {
    size_t end = begin;
    while (end < crossings.size() && crossings[end].row == crossings[begin].row) ++end;
    const int64_t y = static_cast<int64_t>(crossings[begin].row % r), z = static_cast<int64_t>(crossings[begin].row / r);
    size_t left = begin;  // crossings at or left of the current centre
    for (int64_t x = 0; x < static_cast<int64_t>(r); ++x) {
      const double cx = cell_centre(x, r);
      while (left < end && crossings[left].x <= cx) ++left;
      if ((end - left) % 2 == 1) keys.push_back(key(x, y, z, r));
    }
    begin = end;
  }
}

// Bilinear height at canonical (x, z); samples span [-1, 1] on each axis.
struct HeightField {
  const std::vector<float>& h;
  uint32_t sx, sz;

  double sample_pos(uint32_t i, uint32_t n) const { return n < 2 ? 0.0 : -1.0 + 2.0 * i / (n - 1); }
  static void locate(double v, uint32_t n, uint32_t& i0, uint32_t& i1, double& f) {
    if (n < 2) {
      i0 = i1 = 0;
      f = 0;
      return;
    }
    const double u = std::clamp((v + 1.0) * 0.5 * (n - 1), 0.0, static_cast<double>(n - 1));
    i0 = std::min(static_cast<uint32_t>(u), n - 2);
    i1 = i0 + 1;
    f = u - i0;
  }
  double at(double x, double z) const {
    uint32_t x0, x1, z0, z1;
    double fx, fz;
    locate(x, sx, x0, x1, fx);
    locate(z, sz, z0, z1, fz);
    auto s = [&](uint32_t i, uint32_t k) { return static_cast<double>(h[static_cast<size_t>(k) * sx + i]); };
    return (1 - fz) * ((1 - fx) * s(x0, z0) + fx * s(x1, z0)) + fz * ((1 - fx) * s(x0, z1) + fx * s(x1, z1));
  }
  // Where a bilinear patch can take its extremes over [a, b] along an axis: the
  // ends and the sample lines strictly inside.
  void breakpoints(double a, double b, uint32_t n, std::vector<double>& out) const {
    out.assign({a, b});
    if (n < 2) return;
    const double scale = 0.5 * (n - 1);
    const int64_t first = std::max<int64_t>(0, static_cast<int64_t>(std::floor((a + 1.0) * scale)));
    const int64_t last = std::min<int64_t>(n - 1, static_cast<int64_t>(std::ceil((b + 1.0) * scale)));
    for (int64_t i = first; i <= last; ++i) {
      const double p = sample_pos(static_cast<uint32_t>(i), n);
      if (p > a && p < b) out.push_back(p);
    }
  }
};

}  // namespace

Status conditioning_from_box(const float lo[3], const float hi[3], uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  EXG_RETURN_IF_ERROR(check_point(lo, "box corner lo"));
  EXG_RETURN_IF_ERROR(check_point(hi, "box corner hi"));
  int64_t a[3], b[3];
  bool any = true;
  for (int i = 0; i < 3; ++i) {
    if (!(lo[i] < hi[i])) return bad(std::string("box is empty (lo >= hi on axis ") + kAxis[i] + ")");
    any = centre_cells(lo[i], hi[i], r, a[i], b[i]) && any;
  }
  std::vector<uint32_t> keys;
  if (any) {
    for (int64_t z = a[2]; z <= b[2]; ++z)
      for (int64_t y = a[1]; y <= b[1]; ++y)
        for (int64_t x = a[0]; x <= b[0]; ++x) keys.push_back(key(x, y, z, r));
  }
  return finish(keys, r, out);
}

Status conditioning_from_oriented_box(const float center[3], const float half_extents[3],
                                      const float rotation_row_major[9], uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  EXG_RETURN_IF_ERROR(check_point(center, "box centre"));
  EXG_RETURN_IF_ERROR(check_point(half_extents, "box half extent"));
  for (int i = 0; i < 3; ++i)
    if (!(half_extents[i] > 0)) return bad(std::string("box is empty (half extent <= 0 on axis ") + kAxis[i] + ")");
  double m[9];
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(rotation_row_major[i]))
      return bad("box rotation entry " + std::to_string(i) + " is not finite");
    m[i] = rotation_row_major[i];
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double d = m[i] * m[j] + m[3 + i] * m[3 + j] + m[6 + i] * m[6 + j];  // column i . column j
      if (std::fabs(d - (i == j ? 1.0 : 0.0)) > 1e-3) return bad("box rotation is not orthonormal");
    }
  }
  // World-space bounds of the box, then the exact local-frame test per centre.
  int64_t a[3], b[3];
  bool any = true;
  for (int i = 0; i < 3; ++i) {
    double ext = 0;
    for (int j = 0; j < 3; ++j) ext += std::fabs(m[3 * i + j]) * half_extents[j];
    any = centre_cells(center[i] - ext, center[i] + ext, r, a[i], b[i]) && any;
  }
  std::vector<uint32_t> keys;
  for (int64_t z = a[2]; any && z <= b[2]; ++z) {
    for (int64_t y = a[1]; y <= b[1]; ++y) {
      for (int64_t x = a[0]; x <= b[0]; ++x) {
        const double d[3] = {cell_centre(x, r) - center[0], cell_centre(y, r) - center[1], cell_centre(z, r) - center[2]};
        bool in = true;
        for (int j = 0; j < 3 && in; ++j)
          in = std::fabs(m[j] * d[0] + m[3 + j] * d[1] + m[6 + j] * d[2]) <= half_extents[j];
        if (in) keys.push_back(key(x, y, z, r));
      }
    }
  }
  return finish(keys, r, out);
}

Status conditioning_from_points(const std::vector<float>& positions, uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  if (positions.size() % 3 != 0)
    return bad("points need 3 coordinates each (" + std::to_string(positions.size()) + " values given)");
  std::vector<uint32_t> keys;
  for (size_t i = 0; i < positions.size(); i += 3) {
    uint32_t c[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      const float v = positions[i + static_cast<size_t>(a)];
      const std::string why = std::isfinite(v) && std::fabs(v) <= kMaxAbsCoordinate ? std::string() : coordinate_problem(v);
      if (!why.empty()) return bad("point " + std::to_string(i / 3) + " " + kAxis[a] + " " + why);
      // As the bake's voxel_index: floor((x + 1) / 2 * R) in float, x in [-1, 1).
      if (!(v >= -1.0f && v < 1.0f)) {
        inside = false;
        continue;
      }
      const float t = (v + 1.0f) * 0.5f * static_cast<float>(r);
      c[a] = std::min(static_cast<uint32_t>(std::floor(t)), r - 1);
    }
    if (inside) keys.push_back(VoxelSet::key_of(c[0], c[1], c[2], r));
  }
  return finish(keys, r, out);
}

Status conditioning_from_cells(const std::vector<uint32_t>& cell_xyz, uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  if (cell_xyz.size() % 3 != 0)
    return bad("cell list has " + std::to_string(cell_xyz.size()) + " coordinates, not a multiple of 3");
  std::vector<uint32_t> keys;
  keys.reserve(cell_xyz.size() / 3);
  for (size_t c = 0; c < cell_xyz.size() / 3; ++c) {
    const uint32_t* p = &cell_xyz[3 * c];
    if (p[0] >= r || p[1] >= r || p[2] >= r)
      return bad("cell " + std::to_string(c) + " (" + std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                 std::to_string(p[2]) + ") is outside the " + grid_name(r) + " grid");
    keys.push_back(VoxelSet::key_of(p[0], p[1], p[2], r));
  }
  return finish(keys, r, out);
}

Status conditioning_from_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices, MeshFill fill,
                              uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  if (positions.size() % 3 != 0)
    return bad("mesh positions hold " + std::to_string(positions.size()) + " floats, not a multiple of 3");
  if (indices.size() % 3 != 0)
    return bad("mesh indices hold " + std::to_string(indices.size()) + " values, not a multiple of 3");
  if (indices.empty()) return bad("mesh has no triangles");
  const size_t vertices = positions.size() / 3;
  for (size_t v = 0; v < vertices; ++v)
    EXG_RETURN_IF_ERROR(check_point(&positions[3 * v], "mesh vertex " + std::to_string(v)));
  const size_t triangles = indices.size() / 3;
  for (size_t t = 0; t < triangles; ++t) {
    for (int c = 0; c < 3; ++c) {
      if (indices[3 * t + c] >= vertices)
        return bad("index " + std::to_string(indices[3 * t + c]) + " of triangle " + std::to_string(t) +
                   " is out of range (" + std::to_string(vertices) + " vertices)");
    }
  }
  std::vector<uint32_t> keys;
  std::vector<Crossing> crossings;
  // Fixed sub-cell nudges (about 1e-5 of a cell): a centre whose parity they
  // change lies that close to the surface, so the surface pass marks it anyway.
  const double jy = 0.61803398875e-5 * 2.0 / r, jz = 0.41421356237e-5 * 2.0 / r;
  size_t used = 0;
  for (size_t t = 0; t < triangles; ++t) {
    V3 tri[3];
    for (int c = 0; c < 3; ++c) {
      const float* p = &positions[3 * static_cast<size_t>(indices[3 * t + c])];
      tri[c] = {{p[0], p[1], p[2]}};
    }
    const V3 n = cross(sub(tri[1], tri[0]), sub(tri[2], tri[0]));
    if (n[0] == 0 && n[1] == 0 && n[2] == 0) continue;  // zero area
    ++used;
    surface_cells(tri, n, r, keys);
    if (fill == MeshFill::solid) ray_crossings(tri, r, jy, jz, crossings);
  }
  if (used == 0) return bad("all " + std::to_string(triangles) + " triangles of the mesh are degenerate (zero area)");
  if (fill == MeshFill::solid) inside_cells(crossings, r, keys);
  return finish(keys, r, out);
}

Status conditioning_from_height_field(const std::vector<float>& heights, uint32_t samples_x, uint32_t samples_z,
                                      uint32_t thickness, uint32_t coarse_resolution, VoxelSet& out) {
  const uint32_t r = coarse_resolution;
  EXG_RETURN_IF_ERROR(check_resolution(r));
  if (samples_x == 0 || samples_z == 0) return bad("height field has no samples (samples_x or samples_z is 0)");
  const uint64_t expected = static_cast<uint64_t>(samples_x) * samples_z;
  if (heights.size() != expected)
    return bad("height field has " + std::to_string(heights.size()) + " values, expected " +
               std::to_string(samples_x) + " x " + std::to_string(samples_z) + " = " + std::to_string(expected));
  for (size_t s = 0; s < heights.size(); ++s) {
    const std::string why = coordinate_problem(heights[s]);
    if (!why.empty())
      return bad("height sample (" + std::to_string(s % samples_x) + ", " + std::to_string(s / samples_x) + ") " + why);
  }
  const HeightField field{heights, samples_x, samples_z};
  std::vector<uint32_t> keys;
  std::vector<double> xs, zs;
  for (int64_t cz = 0; cz < static_cast<int64_t>(r); ++cz) {
    field.breakpoints(cell_lo(cz, r), cell_lo(cz + 1, r), samples_z, zs);
    for (int64_t cx = 0; cx < static_cast<int64_t>(r); ++cx) {
      field.breakpoints(cell_lo(cx, r), cell_lo(cx + 1, r), samples_x, xs);
      double hmin = kMaxAbsCoordinate, hmax = -kMaxAbsCoordinate;
      for (double z : zs) {
        for (double x : xs) {
          const double h = field.at(x, z);
          hmin = std::min(hmin, h);
          hmax = std::max(hmax, h);
        }
      }
      // Half-open cells along y: the cell holding each height, then `thickness` below.
      int64_t ylo = static_cast<int64_t>(std::floor(grid_t(hmin, r))) - static_cast<int64_t>(thickness);
      int64_t yhi = static_cast<int64_t>(std::floor(grid_t(hmax, r)));
      if (!clamp_range(ylo, yhi, r)) continue;
      for (int64_t y = ylo; y <= yhi; ++y) keys.push_back(key(cx, y, cz, r));
    }
  }
  return finish(keys, r, out);
}

void fit_positions_to_canonical(std::vector<float>& positions, float margin) {
  double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (size_t i = 0; i + 2 < positions.size(); i += 3) {
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(positions[i + a])) continue;
      lo[a] = std::min(lo[a], static_cast<double>(positions[i + a]));
      hi[a] = std::max(hi[a], static_cast<double>(positions[i + a]));
    }
  }
  if (!(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2])) return;  // no finite points
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const double half = std::max(0.0, 1.0 - static_cast<double>(margin));
  const double scale = extent > 0 ? 2.0 * half / extent : 1.0;
  for (size_t i = 0; i + 2 < positions.size(); i += 3) {
    for (int a = 0; a < 3; ++a) {
      const double centre = 0.5 * (lo[a] + hi[a]);
      positions[i + a] = static_cast<float>((positions[i + a] - centre) * scale);
    }
  }
}

}  // namespace exg
