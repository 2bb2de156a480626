// Exemplar-scale volumes (sdk/docs/method.md, "Tiles"): a volume whose fine voxel
// keeps the exemplar's physical size has no bounded grid. Its conditioning is a
// set of coarse cells on an unbounded integer lattice in the volume's own frame
// (metres): cell (x, y, z) covers [x, x + 1) * cell_size along each axis. The
// lattice is split into tiles of the bundle's coarse resolution in cells, each
// generated in the bundle's canonical cube (tiled_generator.h).
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"

namespace exg::tiles {

struct CellCoord {
  int32_t x = 0, y = 0, z = 0;
  bool operator==(const CellCoord& o) const { return x == o.x && y == o.y && z == o.z; }
  bool operator!=(const CellCoord& o) const { return !(*this == o); }
  // z, then y, then x: the order cells and tiles are kept in.
  bool operator<(const CellCoord& o) const {
    if (z != o.z) return z < o.z;
    if (y != o.y) return y < o.y;
    return x < o.x;
  }
};

// Cells are kept within +-kMaxLatticeCoord so that fine coordinates (4-8x) and
// tile windows never overflow 32 bits; a volume that needs more is a units mistake.
constexpr int32_t kMaxLatticeCoord = 1 << 22;

// A sorted set of unique lattice cells.
class LatticeCells {
 public:
  const std::vector<CellCoord>& cells() const { return cells_; }
  size_t size() const { return cells_.size(); }
  bool contains(const CellCoord& c) const;
  // Replaces the set; duplicates are merged. invalid_argument when a cell lies beyond kMaxLatticeCoord.
  Status assign(std::vector<CellCoord> cells);
  // The same for cells already sorted and unique (an edit's merge): no sort.
  Status assign_sorted(std::vector<CellCoord> cells);
  // The cells inside [lo, hi) (per axis, lattice units), in order.
  void cells_in(const CellCoord& lo, const CellCoord& hi, std::vector<CellCoord>& out) const;

 private:
  std::vector<CellCoord> cells_;
};

// Builders, in the volume's frame (metres, y up), for a lattice of `cell_size`
// metres: invalid_argument naming the problem for a non-finite or non-positive
// size, non-finite coordinates, an empty result or more than `max_cells` cells.
constexpr size_t kDefaultMaxLatticeCells = 1u << 24;

// Cells whose centres lie inside the box [lo, hi].
Status lattice_from_box(const float lo[3], const float hi[3], float cell_size, LatticeCells& out,
                        size_t max_cells = kDefaultMaxLatticeCells);

// A ground-cover band: for every lattice column (x, z) whose centre the mesh
// covers from above, the top surface's height h there (the highest triangle
// crossing the column's vertical line), and the cells from the one holding h up
// to the one holding h + band_height. `positions` 3 floats per vertex, 3
// indices per triangle; only the part inside the plan rectangle [plan_lo,
// plan_hi] (x, z) is used.
Status lattice_from_surface_band(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                                 const float plan_lo[2], const float plan_hi[2], float band_height, float cell_size,
                                 LatticeCells& out, size_t max_cells = kDefaultMaxLatticeCells);

// A closed mesh's cells, in the volume's frame: the cells its triangles overlap
// and, with `solid`, those whose centres it encloses (the canonical grid's mesh
// voxeliser, grid/conditioning.h, on a grid laid over the lattice). The mesh
// may span at most 1024 cells along each axis.
Status lattice_from_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices, bool solid,
                         float cell_size, LatticeCells& out, size_t max_cells = kDefaultMaxLatticeCells);

}  // namespace exg::tiles
