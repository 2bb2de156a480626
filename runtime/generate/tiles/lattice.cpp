#include "generate/tiles/lattice.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "grid/conditioning.h"

namespace exg::tiles {
namespace {

Status bad(const std::string& what) { return Status(StatusCode::invalid_argument, "exemplar-scale volume: " + what); }

bool finite3(const float v[3]) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

Status check_cell_size(float cell_size) {
  if (!(std::isfinite(cell_size) && cell_size > 0)) return bad("the cell size must be a positive number of metres");
  return Status();
}

// The lattice index of a coordinate, or an error when it lies beyond the lattice.
Status lattice_index(double v, int32_t& out) {
  const double f = std::floor(v);
  if (!(std::fabs(f) <= kMaxLatticeCoord)) return bad("the volume reaches beyond the lattice (" + std::to_string(v) + " cells from the origin)");
  out = static_cast<int32_t>(f);
  return Status();
}

}  // namespace

bool LatticeCells::contains(const CellCoord& c) const { return std::binary_search(cells_.begin(), cells_.end(), c); }

Status LatticeCells::assign(std::vector<CellCoord> cells) {
  for (const CellCoord& c : cells)
    if (std::abs(c.x) > kMaxLatticeCoord || std::abs(c.y) > kMaxLatticeCoord || std::abs(c.z) > kMaxLatticeCoord)
      return bad("a cell lies beyond +-" + std::to_string(kMaxLatticeCoord) + " on the lattice");
  std::sort(cells.begin(), cells.end());
  cells.erase(std::unique(cells.begin(), cells.end()), cells.end());
  cells_ = std::move(cells);
  return Status();
}

Status LatticeCells::assign_sorted(std::vector<CellCoord> cells) {
  for (size_t i = 0; i < cells.size(); ++i) {
    const CellCoord& c = cells[i];
    if (std::abs(c.x) > kMaxLatticeCoord || std::abs(c.y) > kMaxLatticeCoord || std::abs(c.z) > kMaxLatticeCoord)
      return bad("a cell lies beyond +-" + std::to_string(kMaxLatticeCoord) + " on the lattice");
    if (i > 0 && !(cells[i - 1] < c)) return bad("cells must be sorted by (z, y, x) and unique");
  }
  cells_ = std::move(cells);
  return Status();
}

void LatticeCells::cells_in(const CellCoord& lo, const CellCoord& hi, std::vector<CellCoord>& out) const {
  out.clear();
  // Cells are sorted by z, y, x: walk the z-y rows of the box.
  for (int32_t z = lo.z; z < hi.z; ++z)
    for (int32_t y = lo.y; y < hi.y; ++y) {
      auto it = std::lower_bound(cells_.begin(), cells_.end(), CellCoord{lo.x, y, z});
      for (; it != cells_.end() && it->z == z && it->y == y && it->x < hi.x; ++it) out.push_back(*it);
    }
}

Status lattice_from_box(const float lo[3], const float hi[3], float cell_size, LatticeCells& out, size_t max_cells) {
  EXG_RETURN_IF_ERROR(check_cell_size(cell_size));
  if (!finite3(lo) || !finite3(hi)) return bad("box corners must be finite");
  int32_t a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    if (!(hi[k] >= lo[k])) return bad("the box's upper corner must not lie below its lower corner");
    // Cells whose centre (i + 0.5) cs lies in [lo, hi]: i from ceil(lo / cs - 0.5) to floor(hi / cs - 0.5).
    EXG_RETURN_IF_ERROR(lattice_index(std::ceil(static_cast<double>(lo[k]) / cell_size - 0.5), a[k]));
    EXG_RETURN_IF_ERROR(lattice_index(static_cast<double>(hi[k]) / cell_size - 0.5, b[k]));
    if (b[k] < a[k]) return bad("the box holds no cell centre (it is thinner than a cell)");
  }
  const double count = (double(b[0]) - a[0] + 1) * (double(b[1]) - a[1] + 1) * (double(b[2]) - a[2] + 1);
  if (count > static_cast<double>(max_cells))
    return bad("the box holds " + (count < 1e18 ? std::to_string(static_cast<uint64_t>(count)) : std::string("over 10^18")) +
               " cells, more than the limit of " + std::to_string(max_cells));
  std::vector<CellCoord> cells;
  cells.reserve(static_cast<size_t>(count));
  for (int32_t z = a[2]; z <= b[2]; ++z)
    for (int32_t y = a[1]; y <= b[1]; ++y)
      for (int32_t x = a[0]; x <= b[0]; ++x) cells.push_back({x, y, z});
  return out.assign(std::move(cells));
}

Status lattice_from_surface_band(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                 const float plan_lo[2], const float plan_hi[2], float band_height, float cell_size,
                                 LatticeCells& out, size_t max_cells) {
  EXG_RETURN_IF_ERROR(check_cell_size(cell_size));
  if (!(std::isfinite(band_height) && band_height >= 0)) return bad("the band height must be a finite number of metres >= 0");
  if (positions.size() % 3 != 0) return bad("positions must come in threes");
  if (indices.size() % 3 != 0) return bad("indices must come in threes (triangles)");
  for (float p : positions)
    if (!std::isfinite(p)) return bad("mesh positions must be finite");
  const size_t vertices = positions.size() / 3;
  for (uint32_t i : indices)
    if (i >= vertices) return bad("a triangle index is past the last vertex");
  if (!(std::isfinite(plan_lo[0]) && std::isfinite(plan_lo[1]) && std::isfinite(plan_hi[0]) && std::isfinite(plan_hi[1])) ||
      !(plan_hi[0] >= plan_lo[0] && plan_hi[1] >= plan_lo[1]))
    return bad("the plan rectangle must be finite with its upper corner not below its lower one");
  // Columns whose centres lie in the plan rectangle.
  int32_t x0, x1, z0, z1;
  EXG_RETURN_IF_ERROR(lattice_index(std::ceil(static_cast<double>(plan_lo[0]) / cell_size - 0.5), x0));
  EXG_RETURN_IF_ERROR(lattice_index(static_cast<double>(plan_hi[0]) / cell_size - 0.5, x1));
  EXG_RETURN_IF_ERROR(lattice_index(std::ceil(static_cast<double>(plan_lo[1]) / cell_size - 0.5), z0));
  EXG_RETURN_IF_ERROR(lattice_index(static_cast<double>(plan_hi[1]) / cell_size - 0.5, z1));
  if (x1 < x0 || z1 < z0) return bad("the plan rectangle holds no column centre");
  const size_t nx = static_cast<size_t>(x1 - x0 + 1), nz = static_cast<size_t>(z1 - z0 + 1);
  if (static_cast<double>(nx) * static_cast<double>(nz) > static_cast<double>(max_cells))
    return bad("the plan rectangle holds " + std::to_string(nx * nz) + " columns, more than the limit of " +
               std::to_string(max_cells) + " cells");
  std::vector<float> top(nx * nz, -INFINITY);
  const double cs = cell_size;
  // Column visits are bounded too: a mesh of many huge overlapping triangles must not take unbounded time.
  const double visit_budget = 64.0 * static_cast<double>(max_cells) + 1e6;
  double visits = 0;
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    const float* p[3] = {&positions[3 * static_cast<size_t>(indices[t])], &positions[3 * static_cast<size_t>(indices[t + 1])],
                         &positions[3 * static_cast<size_t>(indices[t + 2])]};
    // The triangle's plan (x, z) and its signed area: vertical triangles have none and hold no column.
    const double ax = p[0][0], az = p[0][2], bx = p[1][0], bz = p[1][2], cx = p[2][0], cz = p[2][2];
    const double area = (bx - ax) * (cz - az) - (cx - ax) * (bz - az);
    if (std::fabs(area) < 1e-12) continue;
    const double lox = std::min({ax, bx, cx}), hix = std::max({ax, bx, cx});
    const double loz = std::min({az, bz, cz}), hiz = std::max({az, bz, cz});
    // Clamped in double before the conversion (far vertices would overflow an integer).
    auto clamp_to = [](double v, int32_t lo_, int32_t hi_) {
      return static_cast<int64_t>(std::min<double>(hi_ + 1.0, std::max<double>(lo_ - 1.0, v)));
    };
    const int64_t i0 = std::max<int64_t>(x0, clamp_to(std::ceil(lox / cs - 0.5), x0, x1));
    const int64_t i1 = std::min<int64_t>(x1, clamp_to(std::floor(hix / cs - 0.5), x0, x1));
    const int64_t k0 = std::max<int64_t>(z0, clamp_to(std::ceil(loz / cs - 0.5), z0, z1));
    const int64_t k1 = std::min<int64_t>(z1, clamp_to(std::floor(hiz / cs - 0.5), z0, z1));
    if (i1 >= i0 && k1 >= k0) visits += static_cast<double>(i1 - i0 + 1) * static_cast<double>(k1 - k0 + 1);
    if (visits > visit_budget)
      return bad("the mesh's triangles cover the plan rectangle more than 64 times over (limit of " +
                 std::to_string(max_cells) + " cells)");
    for (int64_t k = k0; k <= k1; ++k)
      for (int64_t i = i0; i <= i1; ++i) {
        const double px = (static_cast<double>(i) + 0.5) * cs, pz = (static_cast<double>(k) + 0.5) * cs;
        // Barycentric weights of the column centre; edges count as inside (closed triangles).
        const double w1 = ((px - ax) * (cz - az) - (cx - ax) * (pz - az)) / area;
        const double w2 = ((bx - ax) * (pz - az) - (px - ax) * (bz - az)) / area;
        const double w0 = 1.0 - w1 - w2;
        const double eps = -1e-9;
        if (w0 < eps || w1 < eps || w2 < eps) continue;
        const float h = static_cast<float>(w0 * p[0][1] + w1 * p[1][1] + w2 * p[2][1]);
        float& slot = top[static_cast<size_t>(k - z0) * nx + static_cast<size_t>(i - x0)];
        slot = std::max(slot, h);
      }
  }
  std::vector<CellCoord> cells;
  for (size_t k = 0; k < nz; ++k)
    for (size_t i = 0; i < nx; ++i) {
      const float h = top[k * nx + i];
      if (h == -INFINITY) continue;
      int32_t y0, y1;
      EXG_RETURN_IF_ERROR(lattice_index(static_cast<double>(h) / cs, y0));
      EXG_RETURN_IF_ERROR(lattice_index((static_cast<double>(h) + band_height) / cs, y1));
      if (cells.size() + static_cast<size_t>(y1 - y0 + 1) > max_cells)
        return bad("the band holds more than the limit of " + std::to_string(max_cells) + " cells");
      for (int32_t y = y0; y <= y1; ++y)
        cells.push_back({x0 + static_cast<int32_t>(i), y, z0 + static_cast<int32_t>(k)});
    }
  if (cells.empty()) return bad("the mesh covers no column of the plan rectangle from above");
  return out.assign(std::move(cells));
}

Status lattice_from_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices, bool solid,
                         float cell_size, LatticeCells& out, size_t max_cells) {
  EXG_RETURN_IF_ERROR(check_cell_size(cell_size));
  if (positions.empty() || positions.size() % 3 != 0) return bad("the mesh needs positions, 3 floats a vertex");
  for (float p : positions)
    if (!std::isfinite(p)) return bad("mesh positions must be finite");
  // A cubic grid of n cells a side whose first cell is lattice cell `origin`.
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  for (size_t i = 0; i < positions.size(); ++i) {
    const double c = static_cast<double>(positions[i]) / cell_size;
    lo[i % 3] = std::min(lo[i % 3], c), hi[i % 3] = std::max(hi[i % 3], c);
  }
  int32_t origin[3];
  int64_t span = 1;
  for (int a = 0; a < 3; ++a) {
    int32_t top = 0;
    EXG_RETURN_IF_ERROR(lattice_index(lo[a], origin[a]));
    EXG_RETURN_IF_ERROR(lattice_index(hi[a], top));
    span = std::max<int64_t>(span, int64_t(top) - origin[a] + 1);
  }
  // One cell of room past the far faces, so faces on a cell boundary stay inside the grid.
  const int64_t n = span + 1;
  if (n > 1024) return bad("the mesh spans " + std::to_string(span) + " cells, more than 1023 along an axis (split it)");
  // Bounded work before voxelising: a solid fills at most its bounds; a
  // triangle is tested against the cells of its own bounds.
  double bounds = 1, tested = 0;
  for (int a = 0; a < 3; ++a) bounds *= std::floor(hi[a]) - std::floor(lo[a]) + 1;
  if (solid && bounds > static_cast<double>(max_cells))
    return bad("the mesh's bounds hold " + std::to_string(static_cast<uint64_t>(bounds)) + " cells, more than the limit of " +
               std::to_string(max_cells));
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    double box = 1;
    for (int a = 0; a < 3; ++a) {
      double l = 1e300, h = -1e300;
      for (int c = 0; c < 3; ++c) {
        const uint32_t v = indices[t + static_cast<size_t>(c)];
        if (v >= positions.size() / 3) return bad("a triangle index is past the last vertex");
        const double x = static_cast<double>(positions[3 * v + static_cast<size_t>(a)]) / cell_size;
        l = std::min(l, x), h = std::max(h, x);
      }
      box *= std::floor(h) - std::floor(l) + 1;
    }
    tested += box;
  }
  if (tested > 64.0 * static_cast<double>(max_cells))
    return bad("the mesh's triangles cover " + std::to_string(static_cast<uint64_t>(tested)) + " cells of bounds, more than " +
               std::to_string(64 * max_cells) + " (64 times the cell limit)");
  std::vector<float> canonical(positions.size());
  for (size_t i = 0; i < positions.size(); ++i) {
    const double cells = static_cast<double>(positions[i]) / cell_size - origin[i % 3];
    canonical[i] = static_cast<float>(cells / static_cast<double>(n) * 2.0 - 1.0);
  }
  VoxelSet grid;
  const Status st = conditioning_from_mesh(canonical, indices, solid ? MeshFill::solid : MeshFill::surface,
                                           static_cast<uint32_t>(n), grid);
  if (!st.ok()) return bad(st.message());
  if (grid.keys.size() > max_cells)
    return bad("the mesh holds " + std::to_string(grid.keys.size()) + " cells, more than the limit of " + std::to_string(max_cells));
  std::vector<CellCoord> cells;
  cells.reserve(grid.keys.size());
  const uint32_t r = static_cast<uint32_t>(n);
  for (uint32_t k : grid.keys)
    cells.push_back({origin[0] + static_cast<int32_t>(k % r), origin[1] + static_cast<int32_t>((k / r) % r),
                     origin[2] + static_cast<int32_t>(k / (r * r))});
  return out.assign(std::move(cells));
}

}  // namespace exg::tiles
