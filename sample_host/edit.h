// Editing a volume's conditioning by hand (the designer's loop): a brush adds
// or removes the coarse cells of the bundle's grid within a radius of a cell,
// the volume regenerates, and the edited cells are saved into the level
// (extras.excellgen.cells, which level.h reads back in place of the mesh or box).
#pragma once

#include <excellgen/excellgen.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "level.h"

namespace host {

enum class BrushMode { add, remove };

struct BrushStroke {
  BrushMode mode = BrushMode::add;
  int32_t centre[3] = {0, 0, 0};  // a cell of the grid
  float radius = 1;               // cells (Euclidean, between cell centres)
};

// Applies a stroke to `cells` (3 per cell): adds the grid's cells within the
// radius that are missing, or removes those present. Returns the cells changed;
// the result is sorted (z, then y, then x), so equal sets are equal bytes.
size_t apply_stroke(std::vector<uint32_t>& cells, const BrushStroke& stroke, uint32_t resolution);

// The cell a world ray meets in a volume's grid (placed by `placement`): the
// first occupied cell along it (remove), or the empty cell before it (add; the
// last empty cell inside the grid when the ray meets none). false: it misses the grid.
bool pick_cell(const exg_placement& placement, uint32_t resolution, const std::vector<uint32_t>& cells,
               const float origin[3], const float direction[3], BrushMode mode, int32_t out[3]);

// The same on an exemplar-scale volume's lattice (cell (x, y, z) spans
// [x, x + 1) * cell_metres in world axes): the first cell `occupied` says is
// held along the ray from `origin`, or the empty one before it; false when the
// ray meets none within max_cells cells (nothing is added far away).
bool pick_lattice_cell(float cell_metres, const std::function<bool(const int32_t*)>& occupied, const float origin[3],
                       const float direction[3], BrushMode mode, size_t max_cells, int32_t out[3]);

// "NAME:add|remove:x,y,z[:radius]" (the headless --edit option); coordinates
// are whole numbers within +-4194304 (negative ones are lattice cells of
// exemplar-scale volumes; a bundle's grid refuses them where they are used).
bool parse_edit(const std::string& text, std::string& volume, BrushStroke& stroke, std::string& error);

// An exemplar-scale volume's edits: lattice cells added to and removed from its box, band or mesh.
struct LatticeEdits {
  std::vector<int32_t> added, removed;  // 3 per cell
};

// Writes the level at `in_path` to `out_path` (atomically: a temporary file,
// then a rename) with each edited node's extras.excellgen.cells set (`cells`)
// or, for exemplar-scale volumes, its cells_added and cells_removed
// (`lattice`); nodes by index (level::Volume::node). .glb or .gltf by
// out_path's extension; buffers embedded.
bool save_level_cells(const std::string& in_path, const std::string& out_path,
                      const std::map<int, std::vector<uint32_t>>& cells, const std::map<int, LatticeEdits>& lattice,
                      std::string& error);

}  // namespace host
