// Streaming an exemplar-scale volume ("scale": "exemplar") around the camera:
// its tiles (exg_tiled_volume) are held nearest the point the camera looks at
// first, within a radius and a splat budget; tiles that drop out are released
// (the SDK regenerates them identically when they come back). The phases are
// split so a host can generate on a worker thread and show on its render
// thread: plan (cheap), next_missing, generate (the slow part, one tiled volume
// on one thread at a time), commit, and evict.
#pragma once

#include <excellgen/excellgen.h>

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "edit.h"
#include "level.h"

namespace host {

struct StreamOptions {
  float radius = 4.0f;               // metres in plan around the focus; farther tiles are not held
  uint64_t splat_budget = 1000000;   // most splats the held tiles of one volume hold together
  bool exact = false;                // the search; the sample host streams with the fast one
  bool enabled = true;               // false: exemplar-scale volumes are not streamed (--no-generate)
};

using TileKey = std::array<int32_t, 3>;

// What a brush stroke on an exemplar-scale volume did.
struct TileEdit {
  size_t added = 0, removed = 0;  // lattice cells the stroke changed
  size_t tiles_changed = 0;       // tiles whose splats change (the SDK released them)
  size_t hidden = 0;              // of those, shown ones taken down: the plan asks for them again
};

struct StreamedTile {
  TileKey key{};
  size_t count = 0;    // splats
  double ms = 0;       // its generation (with the dependencies it needed)
  uint32_t set = 0;    // the host's renderer set (0: none)
  bool refused = false;  // the host's renderer did not take it
};

// What a host does with a tile's splats: show() returns its renderer set id
// (the splats may be destroyed after it returns), hide() removes it.
struct TileSink {
  std::function<uint32_t(const exg_splats*)> show;
  std::function<void(uint32_t set)> hide;
};

class TileStream {
 public:
  explicit TileStream(exg_context* ctx) : ctx_(ctx) {}
  ~TileStream();
  TileStream(const TileStream&) = delete;
  TileStream& operator=(const TileStream&) = delete;

  // The volume's lattice and tile list; false with the reason (a bundle without
  // a physical scale, an empty band...).
  bool open(exg_bundle* bundle, const level::Volume& volume, const StreamOptions& options, std::string& error);
  size_t tile_count() const { return centres_.size(); }
  float tile_metres() const { return tile_metres_; }
  const StreamOptions& options() const { return options_; }

  // The tiles to hold for a focus, nearest first: within the radius (plan
  // distance of the tile's centre), cut where the held counts (and, for tiles
  // not generated yet, the mean of those generated so far) pass the budget.
  std::vector<TileKey> plan(const float focus[3]) const;
  // The first planned tile neither held nor in `busy`; false when all are held.
  bool next_missing(const std::vector<TileKey>& planned, const TileKey* busy, TileKey& out) const;
  // Generates one tile and its renderer levels of detail (thread: the one
  // using this stream's tiled volume; showing it then only uploads).
  // The SDK keeps what the tile's higher neighbours continue; release_far()
  // drops that again.
  exg_result generate(const TileKey& key, exg_splats** out, double& ms);
  // Takes a generated tile: shown when it is still planned and fits, else dropped.
  // Destroys the splats either way.
  bool commit(const TileKey& key, exg_splats* splats, double ms, const std::vector<TileKey>& planned, TileSink& sink);
  // Hides and forgets held tiles that are not planned; returns how many.
  size_t evict(const std::vector<TileKey>& planned, TileSink& sink);
  // The planned tiles and the held ones: what release_far() keeps.
  std::vector<TileKey> keep(const std::vector<TileKey>& planned) const;
  // Releases the SDK's results of tiles outside the cone `keep` needs (the
  // lower-colour neighbours it continues, recursively), so memory stays
  // bounded as the camera moves. Same thread as generate().
  void release_far(const std::vector<TileKey>& keep);

  // A brush stroke on the lattice: the cells within the radius of the centre
  // cell (lattice coordinates) added or removed; shown tiles it changes are
  // taken down (generate them again through plan / next_missing). Same thread
  // as generate(). false with the reason when the SDK refuses it (nothing changes).
  bool edit(const BrushStroke& stroke, TileSink& sink, TileEdit& report, std::string& error);
  // The lattice cells edits added to and removed from the volume's box, band or
  // mesh (the level's "cells_added" / "cells_removed"), 3 per cell, disjoint.
  std::vector<int32_t> cells_added() const;
  std::vector<int32_t> cells_removed() const;
  // The volume's current lattice cells (3 per cell, sorted by z, y, x).
  bool cells(const int32_t*& xyz, size_t& count) const;
  bool has_cell(const TileKey& cell) const;
  float cell_metres() const { return cell_metres_; }
  uint32_t tile_cells() const { return tile_cells_; }  // lattice cells along a tile's side

  const std::map<TileKey, StreamedTile>& held() const { return held_; }
  uint64_t resident_splats() const;
  uint64_t generated() const { return generated_; }  // tiles committed or dropped so far
  double generation_ms() const { return generation_ms_; }
  const std::vector<double>& tile_ms() const { return tile_ms_; }
  uint64_t refused() const { return refused_; }  // tiles the renderer did not take
  void hide_all(TileSink& sink);

 private:
  double estimate() const;  // splats a tile not generated yet is expected to hold
  void refresh_tiles();     // centres_ from the SDK's tile list
  bool apply_cells(exg_cell_edit mode, const std::vector<int32_t>& xyz, std::string& error);

  exg_context* ctx_;
  exg_tiled_volume* volume_ = nullptr;
  StreamOptions options_;
  float tile_metres_ = 0, cell_metres_ = 0;
  uint32_t tile_cells_ = 0;
  std::set<TileKey> added_, removed_;  // the edits' net change of the lattice
  std::map<TileKey, std::array<float, 3>> centres_;  // world centre of each tile with cells
  std::map<TileKey, StreamedTile> held_;
  uint64_t generated_ = 0, generated_splats_ = 0, refused_ = 0;
  double generation_ms_ = 0;
  std::vector<double> tile_ms_;
};

// One synchronous streaming step (headless hosts): plan for the focus, evict,
// then generate up to max_new missing tiles nearest first.
struct StepReport {
  unsigned generated = 0;
  size_t evicted = 0;
  std::vector<double> ms;  // per generated tile
  bool complete = false;   // every planned tile is held
  std::string error;
};
StepReport step(TileStream& stream, const float focus[3], unsigned max_new, TileSink& sink);

}  // namespace host
