// A tiled volume's desc over explicit lattice cells, as the C API tests use it:
// centimetre cells (no physical scale needed in the bundle), the fast search.
#pragma once

#include <excellgen/excellgen.h>

#include <cstring>
#include <vector>

namespace exg::test {

// The lattice cells of the box [x0, x1) x [y0, y1) x [z0, z1), 3 ints a cell, sorted by z, y, x.
inline std::vector<int32_t> box_cells(int32_t x0, int32_t x1, int32_t y0, int32_t y1, int32_t z0, int32_t z1) {
  std::vector<int32_t> cells;
  for (int32_t z = z0; z < z1; ++z)
    for (int32_t y = y0; y < y1; ++y)
      for (int32_t x = x0; x < x1; ++x) cells.insert(cells.end(), {x, y, z});
  return cells;
}

// `cells` (3 ints a cell) must outlive the desc.
inline exg_tiled_desc tiled_cells_desc(const std::vector<int32_t>& cells, uint64_t seed) {
  exg_tiled_desc td;
  std::memset(&td, 0, sizeof td);
  td.struct_size = sizeof td;
  td.shape = EXG_TILED_CELLS;
  td.cells_xyz = cells.data();
  td.cell_count = cells.size() / 3;
  td.cell_size = 0.01f;
  td.search = EXG_SEARCH_FAST;
  td.seed = seed;
  return td;
}

}  // namespace exg::test
