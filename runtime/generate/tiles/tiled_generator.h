// Tiled generation of an exemplar-scale volume (sdk/docs/method.md, "Tiles").
//
// The volume's lattice (lattice.h) is cut into tiles of T = the bundle's coarse
// resolution cells a side, so a tile's core is exactly the bundle's canonical
// cube and its fine voxels keep the exemplar's size. A tile is generated in a
// window of its core plus `margin` cells on every side, so the GCA sees the
// conditioning across the border and the density does not drop there. Tiles
// come in 8 colours (the parity of their coordinates); a tile is generated
// after its lower-colour neighbours and continues their content:
//   - its GCA runs with their own GCA trajectories clamped, step by step, in
//     the layer of their cores next to it (gca::FrozenTrajectory);
//   - it owns a band of their cores next to it (ownership.h), which its patch
//     consistency starts from their content and regenerates, with the rest of
//     their cores (and what their own lower neighbours own) frozen
//     (patch::FrozenVoxels).
//
// A tile's result depends only on the conditioning, the configuration, its
// coordinate (its seed is mixed from the volume's seed and the coordinate)
// and its lower-colour neighbours' results, themselves defined the same way:
// the output is the same in any load order and with any thread count.
// generate_tile() generates a tile's missing dependencies first (a bounded
// cone: at most 7 colours below it), so a streaming host can ask for any
// tile; release() drops a result (it is regenerated, identically, when needed).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "generate/generation_config.h"
#include "generate/scene_generator.h"
#include "generate/tiles/lattice.h"
#include "generate/tiles/ownership.h"
#include "grid/voxel_set.h"
#include "scene/gaussian_scene.h"

namespace exg::tiles {

struct TileParams {
  // Cells of conditioning and generation around the core on every side; 0: the
  // default, a quarter of the tile (4 cells = 16 fine voxels for a 16-cell tile:
  // more than the patch radius times the vote iterations, 2 x 5 fine voxels,
  // the farthest an effect of the border can travel into the core).
  uint32_t margin = 0;
};

// Voxels of one tile core's cube: keys local to the core of `tile` (resolution T x ratio).
struct CoreVoxels {
  CellCoord tile;
  VoxelSet voxels;               // exemplar features (of the sources)
  std::vector<uint32_t> source;  // per voxel: its exemplar source voxel
  std::vector<float> distance;   // per voxel: its final patch distance
};

struct TileResult {
  CellCoord tile;
  CoreVoxels core;                 // what its patch consistency left in its core (bands a higher neighbour owns included)
  std::vector<CoreVoxels> claimed; // the bands it owns in lower neighbours' cores, one piece per neighbour
  // The GCA's state at every step in the core's outer band (`band` deep along
  // every face), core-local cells: what higher-colour neighbours grow next to.
  std::vector<gca::StateCells> trajectory;
  double ms = 0;                 // generating this tile alone (its dependencies not counted)
  uint32_t window_voxels = 0;    // voxels patch consistency worked on in the window
};

// Where tile results made earlier are kept between generators (the generation
// cache): load fills a result for a tile, or says there is none (false);
// store is given every tile this generator generates.
struct TileStateStore {
  std::function<bool(const CellCoord& tile, TileResult& out)> load;
  std::function<void(const TileResult& result)> store;
};

class TiledGenerator {
 public:
  // `exemplar` must outlive the generator. The configuration's placement is
  // not used (tiles are placed by their coordinates).
  Status init(const PreparedExemplar& exemplar, const LatticeCells& cells, const GenerationConfig& config,
              const TileParams& params = TileParams());

  uint32_t tile_cells() const { return tile_; }
  const LatticeCells& cells() const { return cells_; }
  const GenerationConfig& config() const { return config_; }
  uint32_t band() const { return band_; }  // fine voxels: the GCA layer and the owned band (one conditioning cell)
  uint32_t margin() const { return margin_; }
  uint32_t fine_per_cell() const { return ratio_; }
  // Tiles holding at least one conditioning cell in their core, sorted.
  const std::vector<CellCoord>& tiles() const { return tiles_; }
  bool has_tile(const CellCoord& t) const;
  // The tile holding a lattice cell.
  CellCoord tile_of(const CellCoord& cell) const;
  static uint32_t colour(const CellCoord& t) { return tile_colour(t); }
  // The seed a tile's generation uses.
  uint64_t tile_seed(const CellCoord& t) const;

  // Generates the tile (and the dependencies it needs that are not held);
  // a held tile is left as it is. invalid_argument for a tile not in tiles().
  Status generate_tile(const CellCoord& t, const Parallel& par);
  // Every tile, colour by colour.
  Status generate_all(const Parallel& par);
  const TileResult* find(const CellCoord& t) const;
  // Takes a tile's result made earlier by a generator on the same exemplar,
  // lattice and parameters (read back from the generation cache): it then
  // serves the tiles that continue it as if generated here. A held tile is
  // kept; invalid_argument for a tile not in tiles().
  Status adopt(TileResult result);
  // With a store, a tile that is not held is first looked for there (a
  // dependency too), and each generated tile is stored. The store keys what
  // it keeps by the current lattice (an edit makes other keys).
  void set_state_store(TileStateStore store) { store_ = std::move(store); }
  void release(const CellCoord& t);
  // Releases every held tile that generating `keep` does not need (the tiles
  // themselves and the cones below them); returns how many were released.
  size_t release_except(const std::vector<CellCoord>& keep);
  size_t held() const { return results_.size(); }
  // Adds (`add`) or removes lattice cells. Every tile whose result this changes
  // is released: the tiles whose windows hold a changed cell, the neighbours of
  // a tile that appears or disappears, and everything that continues those;
  // `changed` lists them (sorted; tiles that lost their last cell included).
  // Results of the other tiles stay valid: generating them again gives the same
  // bytes as a generator built on the edited cells. invalid_argument (nothing
  // changed) for a cell beyond kMaxLatticeCoord or an edit that empties the volume.
  Status edit_cells(const std::vector<CellCoord>& cells, bool add, std::vector<CellCoord>& changed);
  // Tiles generated so far (dependencies included), for reports.
  uint64_t generated_count() const { return generated_; }

  // The final content of a core: each position from the tile that owns it
  // (the core's own tile and the higher-colour neighbours that own its bands
  // must be held). invalid_argument naming the missing tile otherwise.
  Status final_core(const CellCoord& t, CoreVoxels& out) const;
  // The Gaussians of what a held tile owns (its core less the bands higher
  // neighbours own, plus the bands it owns in lower neighbours' cores) in the
  // volume's frame, lattice cell (x, y, z) spanning [x, x + 1) * cell_size
  // metres: the union over all tiles is the field, each splat once.
  Status assemble_tile(const CellCoord& t, float cell_size, GaussianScene& out) const;
  OwnerLookup owners_around(const CellCoord& t) const;
  // Everything a tile's result depends on beside the exemplar and parameters,
  // as integers: for each tile of its cone (itself and what it continues,
  // recursively), its coordinate, which of its 27 neighbourhood tiles exist
  // (owners and lower neighbours follow from them) and the cells of its window.
  // Equal records give equal results: a cache key that survives edits elsewhere.
  void dependency_record(const CellCoord& t, std::vector<int32_t>& out) const;

 private:
  Status generate_one(const CellCoord& t, const Parallel& par);

  const PreparedExemplar* exemplar_ = nullptr;
  LatticeCells cells_;
  GenerationConfig config_;
  uint32_t tile_ = 0, margin_ = 0, ratio_ = 0, band_ = 0;
  std::vector<CellCoord> tiles_;
  std::map<CellCoord, TileResult> results_;
  SceneWorkspace workspace_;
  TileStateStore store_;
  uint64_t generated_ = 0;
};

}  // namespace exg::tiles
