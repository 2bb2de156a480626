#include "generate/tiles/tiled_generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <set>
#include <string>

#include "core/random.h"
#include "generate/assemble/transform_scene.h"

namespace exg::tiles {
namespace {

Status bad(const std::string& what) { return Status(StatusCode::invalid_argument, "tiled generation: " + what); }

std::string name(const CellCoord& t) {
  return "(" + std::to_string(t.x) + ", " + std::to_string(t.y) + ", " + std::to_string(t.z) + ")";
}

// A dense cube of side n (window-local), index x + n (y + n z).
struct Cube {
  int32_t n = 0;
  size_t index(int32_t x, int32_t y, int32_t z) const {
    return static_cast<size_t>(x) + static_cast<size_t>(n) * (static_cast<size_t>(y) + static_cast<size_t>(n) * static_cast<size_t>(z));
  }
  bool inside(int32_t x, int32_t y, int32_t z) const { return x >= 0 && y >= 0 && z >= 0 && x < n && y < n && z < n; }
  size_t size() const { return static_cast<size_t>(n) * static_cast<size_t>(n) * static_cast<size_t>(n); }
};

// One voxel on its way into a window set: window key, features, source and distance.
struct Placed {
  uint32_t key;
  const float* features;
  uint32_t source;
  float distance;
};

void sort_placed(std::vector<Placed>& v) {
  std::sort(v.begin(), v.end(), [](const Placed& a, const Placed& b) { return a.key < b.key; });
}

VoxelSet voxel_set_of(const std::vector<Placed>& v, uint32_t resolution) {
  VoxelSet s;
  s.resolution = resolution;
  s.keys.reserve(v.size());
  s.features.reserve(8 * v.size());
  for (const Placed& p : v) {
    s.keys.push_back(p.key);
    s.features.insert(s.features.end(), p.features, p.features + 8);
  }
  return s;
}

// (x, y, z) cells sorted by z, then y, then x (the GCA's state order).
void sort_state(gca::StateCells& st) {
  std::vector<size_t> order(st.voxels.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    const auto& p = st.voxels[a];
    const auto& q = st.voxels[b];
    return p[2] != q[2] ? p[2] < q[2] : p[1] != q[1] ? p[1] < q[1] : p[0] < q[0];
  });
  gca::StateCells sorted;
  sorted.voxels.reserve(order.size());
  sorted.features.reserve(8 * order.size());
  for (size_t i : order) {
    sorted.voxels.push_back(st.voxels[i]);
    sorted.features.insert(sorted.features.end(), &st.features[8 * i], &st.features[8 * i + 8]);
  }
  st = std::move(sorted);
}

// The tiles reachable from `seeds` through neighbour steps (the 26 around a
// tile) that `follow(from, to)` allows; seeds that `follow(seed, seed)` refuses
// are not included. Used with the colour rule downward (what a tile needs) and
// upward (what continues a tile).
template <class Follow>
std::set<CellCoord> closure_of(const std::vector<CellCoord>& seeds, Follow follow) {
  std::set<CellCoord> reached;
  std::vector<CellCoord> todo;
  for (const CellCoord& t : seeds)
    if (follow(t, t) && reached.insert(t).second) todo.push_back(t);
  while (!todo.empty()) {
    const CellCoord t = todo.back();
    todo.pop_back();
    for (int32_t dz = -1; dz <= 1; ++dz)
      for (int32_t dy = -1; dy <= 1; ++dy)
        for (int32_t dx = -1; dx <= 1; ++dx) {
          const CellCoord n{t.x + dx, t.y + dy, t.z + dz};
          if ((dx | dy | dz) != 0 && follow(t, n) && reached.insert(n).second) todo.push_back(n);
        }
  }
  return reached;
}

}  // namespace

Status TiledGenerator::init(const PreparedExemplar& exemplar, const LatticeCells& cells, const GenerationConfig& config,
                            const TileParams& params) {
  if (exemplar.fine_resolution() == 0) return bad("the exemplar is not prepared");
  if (cells.size() == 0) return bad("the volume has no cells");
  EXG_RETURN_IF_ERROR(validate_generation_config(config));
  const uint32_t tile = exemplar.coarse_resolution();
  const uint32_t margin = params.margin == 0 ? std::max(1u, tile / 4) : params.margin;
  // The owners of a window's positions must be the tile's 26 neighbours (ownership.h).
  if (margin >= tile) return bad("the margin (" + std::to_string(margin) + " cells) must be less than the tile (" + std::to_string(tile) + ")");
  exemplar_ = &exemplar;
  cells_ = cells;
  config_ = config;
  tile_ = tile;
  margin_ = margin;
  ratio_ = exemplar.fine_resolution() / exemplar.coarse_resolution();
  band_ = ratio_;
  tiles_.clear();
  results_.clear();
  generated_ = 0;
  for (const CellCoord& c : cells_.cells()) tiles_.push_back(tile_of(c));
  std::sort(tiles_.begin(), tiles_.end());
  tiles_.erase(std::unique(tiles_.begin(), tiles_.end()), tiles_.end());
  return Status();
}

bool TiledGenerator::has_tile(const CellCoord& t) const { return std::binary_search(tiles_.begin(), tiles_.end(), t); }

CellCoord TiledGenerator::tile_of(const CellCoord& c) const {
  const int32_t T = static_cast<int32_t>(tile_);
  return {floor_div(c.x, T), floor_div(c.y, T), floor_div(c.z, T)};
}

OwnerLookup TiledGenerator::owners_around(const CellCoord& t) const {
  return OwnerLookup(t, static_cast<int32_t>(tile_ * ratio_), static_cast<int32_t>(band_),
                     [this](const CellCoord& n) { return has_tile(n); });
}

uint64_t TiledGenerator::tile_seed(const CellCoord& t) const {
  // The volume seed and the coordinate through the mixer; within 1..2^31-1 like every seed.
  uint64_t h = mix64(config_.seed ^ kGoldenGamma);
  for (int32_t v : {t.x, t.y, t.z}) h = mix64(h ^ static_cast<uint32_t>(v));
  return 1 + h % 2147483646u;
}

const TileResult* TiledGenerator::find(const CellCoord& t) const {
  const auto it = results_.find(t);
  return it == results_.end() ? nullptr : &it->second;
}

void TiledGenerator::dependency_record(const CellCoord& t, std::vector<int32_t>& out) const {
  out.clear();
  const std::set<CellCoord> cone = closure_of({t}, [this](const CellCoord& from, const CellCoord& to) {
    return has_tile(to) && (from == to || colour(to) < colour(from));
  });
  const int32_t T = static_cast<int32_t>(tile_), M = static_cast<int32_t>(margin_);
  std::vector<CellCoord> in_window;
  for (const CellCoord& c : cone) {
    out.insert(out.end(), {c.x, c.y, c.z});
    uint32_t present = 0;
    int bit = 0;
    for (int32_t dz = -1; dz <= 1; ++dz)
      for (int32_t dy = -1; dy <= 1; ++dy)
        for (int32_t dx = -1; dx <= 1; ++dx) present |= uint32_t(has_tile({c.x + dx, c.y + dy, c.z + dz})) << bit++;
    out.push_back(static_cast<int32_t>(present));
    cells_.cells_in({c.x * T - M, c.y * T - M, c.z * T - M}, {c.x * T + T + M, c.y * T + T + M, c.z * T + T + M}, in_window);
    out.push_back(static_cast<int32_t>(in_window.size()));
    for (const CellCoord& w : in_window) out.insert(out.end(), {w.x, w.y, w.z});
  }
}

Status TiledGenerator::adopt(TileResult result) {
  if (!has_tile(result.tile)) return bad("tile " + name(result.tile) + " holds no cell of the volume");
  if (result.core.tile != result.tile) return bad("the adopted result's core is another tile's");
  if (!results_.count(result.tile)) results_.emplace(result.tile, std::move(result));
  return Status();
}

void TiledGenerator::release(const CellCoord& t) { results_.erase(t); }

size_t TiledGenerator::release_except(const std::vector<CellCoord>& keep) {
  // The cone below each kept tile, by the same rule generate_tile follows.
  const std::set<CellCoord> needed = closure_of(keep, [this](const CellCoord& from, const CellCoord& to) {
    return has_tile(to) && (from == to || colour(to) < colour(from));
  });
  size_t released = 0;
  for (auto it = results_.begin(); it != results_.end();)
    if (needed.count(it->first)) {
      ++it;
    } else {
      it = results_.erase(it);
      ++released;
    }
  return released;
}

Status TiledGenerator::edit_cells(const std::vector<CellCoord>& cells, bool add, std::vector<CellCoord>& changed) {
  changed.clear();
  if (exemplar_ == nullptr) return bad("not initialised");
  LatticeCells edit;
  EXG_RETURN_IF_ERROR(edit.assign(cells));
  std::vector<CellCoord> toggled;  // cells whose membership the edit flips
  for (const CellCoord& c : edit.cells())
    if (cells_.contains(c) != add) toggled.push_back(c);
  if (toggled.empty()) return Status();
  std::vector<CellCoord> next;
  if (add)
    std::set_union(cells_.cells().begin(), cells_.cells().end(), toggled.begin(), toggled.end(), std::back_inserter(next));
  else
    std::set_difference(cells_.cells().begin(), cells_.cells().end(), toggled.begin(), toggled.end(), std::back_inserter(next));
  if (next.empty()) return bad("the edit would remove the volume's last cell");
  LatticeCells next_cells;
  EXG_RETURN_IF_ERROR(next_cells.assign_sorted(std::move(next)));  // a merge of two sorted sets
  // Only the tiles of toggled cells can appear or disappear.
  const int32_t T = static_cast<int32_t>(tile_), M = static_cast<int32_t>(margin_);
  std::set<CellCoord> tile_set(tiles_.begin(), tiles_.end()), touched;
  for (const CellCoord& c : toggled) touched.insert(tile_of(c));
  std::vector<CellCoord> in_tile;
  for (const CellCoord& t : touched) {
    next_cells.cells_in({t.x * T, t.y * T, t.z * T}, {t.x * T + T, t.y * T + T, t.z * T + T}, in_tile);
    if (in_tile.empty()) tile_set.erase(t);
    else tile_set.insert(t);
  }
  std::vector<CellCoord> next_tiles(tile_set.begin(), tile_set.end());

  // Seeds: the tiles whose window (core and margin) holds a toggled cell; a
  // tile that appears or disappears changes its neighbours' owners and lower
  // neighbours, so it seeds them all.
  std::set<CellCoord> seeds;
  for (const CellCoord& c : toggled)
    for (int32_t z = floor_div(c.z - M, T); z <= floor_div(c.z + M, T); ++z)
      for (int32_t y = floor_div(c.y - M, T); y <= floor_div(c.y + M, T); ++y)
        for (int32_t x = floor_div(c.x - M, T); x <= floor_div(c.x + M, T); ++x) seeds.insert({x, y, z});
  std::vector<CellCoord> flipped;
  std::set_symmetric_difference(tiles_.begin(), tiles_.end(), next_tiles.begin(), next_tiles.end(), std::back_inserter(flipped));
  for (const CellCoord& t : flipped)
    for (int32_t dz = -1; dz <= 1; ++dz)
      for (int32_t dy = -1; dy <= 1; ++dy)
        for (int32_t dx = -1; dx <= 1; ++dx) seeds.insert({t.x + dx, t.y + dy, t.z + dz});
  // Upward: a tile continues its lower-colour neighbours, so whatever continues
  // a changed tile changes too (at most 7 colours up).
  auto in_next = [&](const CellCoord& t) { return std::binary_search(next_tiles.begin(), next_tiles.end(), t); };
  const std::set<CellCoord> closure = closure_of(std::vector<CellCoord>(seeds.begin(), seeds.end()),
                                                 [&](const CellCoord& from, const CellCoord& to) {
                                                   if (from == to) return in_next(to) || has_tile(to);
                                                   return in_next(to) && colour(to) > colour(from);
                                                 });
  for (const CellCoord& t : closure) results_.erase(t);
  changed.assign(closure.begin(), closure.end());
  cells_ = std::move(next_cells);
  tiles_ = std::move(next_tiles);
  return Status();
}

Status TiledGenerator::generate_tile(const CellCoord& t, const Parallel& par) {
  if (exemplar_ == nullptr) return bad("not initialised");
  if (!has_tile(t)) return bad("tile " + name(t) + " holds no cell of the volume");
  if (results_.count(t)) return Status();
  if (store_.load) {
    TileResult kept;
    if (store_.load(t, kept) && kept.tile == t && adopt(std::move(kept)).ok()) return Status();
  }
  const uint32_t c = colour(t);
  for (int32_t dz = -1; dz <= 1; ++dz)
    for (int32_t dy = -1; dy <= 1; ++dy)
      for (int32_t dx = -1; dx <= 1; ++dx) {
        const CellCoord n{t.x + dx, t.y + dy, t.z + dz};
        if (colour(n) < c && has_tile(n)) EXG_RETURN_IF_ERROR(generate_tile(n, par));
      }
  EXG_RETURN_IF_ERROR(generate_one(t, par));
  if (store_.store) store_.store(results_.at(t));
  return Status();
}

Status TiledGenerator::generate_all(const Parallel& par) {
  for (uint32_t c = 0; c < 8; ++c)
    for (const CellCoord& t : tiles_)
      if (colour(t) == c) EXG_RETURN_IF_ERROR(generate_tile(t, par));
  return Status();
}

Status TiledGenerator::generate_one(const CellCoord& t, const Parallel& par) {
  const auto t0 = std::chrono::steady_clock::now();
  const PreparedExemplar& ex = *exemplar_;
  const int32_t T = static_cast<int32_t>(tile_), M = static_cast<int32_t>(margin_), r = static_cast<int32_t>(ratio_);
  const int32_t B = static_cast<int32_t>(band_);
  const int32_t W = T + 2 * M, Wf = W * r, Tf = T * r, Mf = M * r;  // window in cells and fine voxels
  const Cube cube{Wf};
  const uint32_t c_t = colour(t);
  const float* ef = ex.patches().voxels().features.data();

  // The window's conditioning, in window-local cells.
  const CellCoord lo{t.x * T - M, t.y * T - M, t.z * T - M}, hi{lo.x + W, lo.y + W, lo.z + W};
  std::vector<CellCoord> in_window;
  cells_.cells_in(lo, hi, in_window);
  VoxelSet cond;
  cond.resolution = static_cast<uint32_t>(W);
  for (const CellCoord& cc : in_window)
    cond.keys.push_back(VoxelSet::key_of(static_cast<uint32_t>(cc.x - lo.x), static_cast<uint32_t>(cc.y - lo.y),
                                         static_cast<uint32_t>(cc.z - lo.z), cond.resolution));
  std::sort(cond.keys.begin(), cond.keys.end());

  // Owners of the window's positions: 0..124 codes the offset from t, 255 none.
  const OwnerLookup owners = owners_around(t);
  std::vector<uint8_t> owner(cube.size(), 255);
  auto code_of = [](int32_t dx, int32_t dy, int32_t dz) { return static_cast<uint8_t>((dx + 1) + 3 * (dy + 1) + 9 * (dz + 1)); };
  for (int32_t z = 0; z < Wf; ++z)
    for (int32_t y = 0; y < Wf; ++y)
      for (int32_t x = 0; x < Wf; ++x) {
        const int32_t p[3] = {x - Mf, y - Mf, z - Mf};
        CellCoord o;
        if (owners.owner(p, o)) owner[cube.index(x, y, z)] = code_of(o.x - t.x, o.y - t.y, o.z - t.z);
      }
  auto colour_of_code = [&](uint8_t code) {
    return colour({t.x + code % 3 - 1, t.y + (code / 3) % 3 - 1, t.z + code / 9 - 1});
  };
  const uint8_t self = code_of(0, 0, 0);

  // Lower-colour neighbours (all held: generate_tile made them first).
  struct Neighbour {
    int32_t d[3];
    const TileResult* result;
  };
  std::vector<Neighbour> lower;
  for (int32_t dz = -1; dz <= 1; ++dz)
    for (int32_t dy = -1; dy <= 1; ++dy)
      for (int32_t dx = -1; dx <= 1; ++dx) {
        const CellCoord n{t.x + dx, t.y + dy, t.z + dz};
        if (colour(n) >= c_t || !has_tile(n)) continue;
        const TileResult* nr = find(n);
        if (nr == nullptr) return Status(StatusCode::internal, "tiled generation: a dependency of " + name(t) + " is missing");
        lower.push_back({{dx, dy, dz}, nr});
      }
  // A piece of some core (its tile given by offset from t) into window coordinates.
  auto place = [&](const CoreVoxels& piece, size_t i, int32_t w[3]) {
    uint32_t v[3];
    VoxelSet::coords_of(piece.voxels.keys[i], piece.voxels.resolution, v);
    w[0] = (piece.tile.x - t.x) * Tf + Mf + static_cast<int32_t>(v[0]);
    w[1] = (piece.tile.y - t.y) * Tf + Mf + static_cast<int32_t>(v[1]);
    w[2] = (piece.tile.z - t.z) * Tf + Mf + static_cast<int32_t>(v[2]);
    return cube.inside(w[0], w[1], w[2]);
  };

  // Frozen: positions a lower-colour tile owns, with that tile's content.
  patch::FrozenVoxels frozen;
  frozen.region.assign(cube.size(), 0);
  for (size_t i = 0; i < cube.size(); ++i)
    if (owner[i] != 255 && colour_of_code(owner[i]) < c_t) frozen.region[i] = 1;
  std::vector<Placed> frozen_voxels, start_band;
  for (const Neighbour& n : lower) {
    const uint8_t code = code_of(n.d[0], n.d[1], n.d[2]);
    auto take = [&](const CoreVoxels& piece) {
      for (size_t i = 0; i < piece.voxels.size(); ++i) {
        int32_t w[3];
        if (!place(piece, i, w)) continue;
        const size_t at = cube.index(w[0], w[1], w[2]);
        const Placed pl{static_cast<uint32_t>(at), &piece.voxels.features[8 * i], piece.source[i], piece.distance[i]};
        if (owner[at] == code) frozen_voxels.push_back(pl);
        // The band this tile owns in n's core starts from n's content there.
        if (owner[at] == self && piece.tile.x == t.x + n.d[0] && piece.tile.y == t.y + n.d[1] && piece.tile.z == t.z + n.d[2])
          start_band.push_back(pl);
      }
    };
    take(n.result->core);
    for (const CoreVoxels& piece : n.result->claimed) take(piece);
  }
  sort_placed(frozen_voxels);
  frozen.voxels = voxel_set_of(frozen_voxels, static_cast<uint32_t>(Wf));

  // The GCA grows next to the lower neighbours' own trajectories, clamped in
  // the layer of their cores within `band` of this core.
  GenerationConfig c = config_;
  c.seed = tile_seed(t);
  gca::GenerateParams gp = gca_stage(c);
  const uint32_t steps = gp.stochastic_steps + gp.mode_steps;
  auto distance_to_core = [&](int32_t x, int32_t y, int32_t z) {  // Chebyshev distance to this core (0 inside)
    int32_t d = 0;
    for (int32_t v : {x, y, z}) d = std::max(d, std::max(Mf - v, v - (Mf + Tf - 1)));
    return d;
  };
  auto near_core = [&](int32_t x, int32_t y, int32_t z) { return distance_to_core(x, y, z) <= B; };
  // How far a vote reaches from the voxels it may grow next to (its envelope, below).
  const int32_t reach = static_cast<int32_t>(std::ceil(std::sqrt(c.geometry_limit_sq)));
  gca::FrozenTrajectory gca_frozen;
  // The neighbours' own GCA output out to `reach` beyond the clamped layer: the vote envelope there.
  std::vector<Placed> neighbour_gca;
  std::vector<uint8_t> envelope_region;
  if (!lower.empty()) {
    gca_frozen.region.assign(cube.size(), 0);
    gca_frozen.steps.resize(steps + 1);
    for (const Neighbour& n : lower) {
      const int32_t o[3] = {n.d[0] * Tf + Mf, n.d[1] * Tf + Mf, n.d[2] * Tf + Mf};
      for (int32_t z = std::max(0, o[2]); z < std::min(Wf, o[2] + Tf); ++z)
        for (int32_t y = std::max(0, o[1]); y < std::min(Wf, o[1] + Tf); ++y)
          for (int32_t x = std::max(0, o[0]); x < std::min(Wf, o[0] + Tf); ++x)
            if (near_core(x, y, z)) gca_frozen.region[cube.index(x, y, z)] = 1;
      if (!n.result->trajectory.empty()) {
        if (envelope_region.empty()) envelope_region.assign(cube.size(), 0);
        const gca::StateCells& last = n.result->trajectory.back();
        for (int32_t z = std::max(0, o[2]); z < std::min(Wf, o[2] + Tf); ++z)
          for (int32_t y = std::max(0, o[1]); y < std::min(Wf, o[1] + Tf); ++y)
            for (int32_t x = std::max(0, o[0]); x < std::min(Wf, o[0] + Tf); ++x)
              if (distance_to_core(x, y, z) <= B + reach) envelope_region[cube.index(x, y, z)] = 1;
        for (size_t i = 0; i < last.voxels.size(); ++i) {
          const int32_t x = last.voxels[i][0] + o[0], y = last.voxels[i][1] + o[1], z = last.voxels[i][2] + o[2];
          if (!cube.inside(x, y, z) || !envelope_region[cube.index(x, y, z)]) continue;
          neighbour_gca.push_back({static_cast<uint32_t>(cube.index(x, y, z)), &last.features[8 * i], 0, 0});
        }
      }
      for (size_t k = 0; k < n.result->trajectory.size() && k <= steps; ++k) {
        const gca::StateCells& from = n.result->trajectory[k];
        gca::StateCells& to = gca_frozen.steps[k];
        for (size_t i = 0; i < from.voxels.size(); ++i) {
          const int32_t x = from.voxels[i][0] + o[0], y = from.voxels[i][1] + o[1], z = from.voxels[i][2] + o[2];
          if (!cube.inside(x, y, z) || !gca_frozen.region[cube.index(x, y, z)]) continue;
          to.voxels.push_back({x, y, z});
          to.features.insert(to.features.end(), &from.features[8 * i], &from.features[8 * i + 8]);
        }
      }
    }
    // Their trajectory for the first half of the steps (states like those it was
    // trained on), their finished content in that layer for the second half,
    // when the automaton settles its shape next to what will stay there.
    for (gca::StateCells& st : gca_frozen.steps) sort_state(st);
    // (Each neighbour's own core content: the layer's corners may be owned by a third tile.)
    gca::StateCells finished;
    for (const Neighbour& n : lower) {
      const CoreVoxels& core = n.result->core;
      for (size_t i = 0; i < core.voxels.size(); ++i) {
        int32_t w[3];
        if (!place(core, i, w) || !gca_frozen.region[cube.index(w[0], w[1], w[2])]) continue;
        finished.voxels.push_back({w[0], w[1], w[2]});
        finished.features.insert(finished.features.end(), &core.voxels.features[8 * i], &core.voxels.features[8 * i + 8]);
      }
    }
    sort_state(finished);
    for (size_t k = (steps + 1) / 2; k <= steps; ++k) gca_frozen.steps[k] = finished;
    gp.frozen = &gca_frozen;
  }
  gca::TrajectoryRecorder recorder;  // this core's outer band, for the tiles after it
  recorder.region.assign(cube.size(), 0);
  for (int32_t z = Mf; z < Mf + Tf; ++z)
    for (int32_t y = Mf; y < Mf + Tf; ++y)
      for (int32_t x = Mf; x < Mf + Tf; ++x)
        if (std::min({x - Mf, y - Mf, z - Mf, Mf + Tf - 1 - x, Mf + Tf - 1 - y, Mf + Tf - 1 - z}) < B + reach)
          recorder.region[cube.index(x, y, z)] = 1;
  gp.record = &recorder;
  VoxelSet gca_out;
  EXG_RETURN_IF_ERROR(gca::generate(ex.weights(), cond, static_cast<uint32_t>(Wf), gp, par, gca_out, nullptr, &workspace_.gca));

  // Patch consistency starts from the GCA's output with the owned bands set to
  // the neighbours' content there.
  // The vote envelope: this GCA's output, and next to the neighbours' cores their own GCA output, so a
  // band grows no further than their first pass did (not from their finished, frozen voxels either).
  VoxelSet gca_raw;
  {
    std::vector<Placed> env = neighbour_gca;
    for (size_t i = 0; i < gca_out.size(); ++i)
      if (envelope_region.empty() || !envelope_region[gca_out.keys[i]]) env.push_back({gca_out.keys[i], &gca_out.features[8 * i], 0, 0});
    sort_placed(env);
    gca_raw = voxel_set_of(env, static_cast<uint32_t>(Wf));
  }
  if (!start_band.empty()) {
    std::vector<uint8_t> is_band(cube.size(), 0);
    for (size_t i = 0; i < cube.size(); ++i)
      if (owner[i] == self) {
        uint32_t v[3];
        VoxelSet::coords_of(static_cast<uint32_t>(i), static_cast<uint32_t>(Wf), v);
        const bool in_core = static_cast<int32_t>(v[0]) >= Mf && static_cast<int32_t>(v[0]) < Mf + Tf &&
                             static_cast<int32_t>(v[1]) >= Mf && static_cast<int32_t>(v[1]) < Mf + Tf &&
                             static_cast<int32_t>(v[2]) >= Mf && static_cast<int32_t>(v[2]) < Mf + Tf;
        if (!in_core) is_band[i] = 1;
      }
    std::vector<Placed> merged;
    for (size_t i = 0; i < gca_out.size(); ++i)
      if (!is_band[gca_out.keys[i]]) merged.push_back({gca_out.keys[i], &gca_out.features[8 * i], 0, 0});
    merged.insert(merged.end(), start_band.begin(), start_band.end());
    sort_placed(merged);
    gca_out = voxel_set_of(merged, static_cast<uint32_t>(Wf));
  }

  TileResult res;
  res.tile = t;
  res.core.tile = t;
  res.core.voxels.resolution = static_cast<uint32_t>(Tf);
  res.trajectory = std::move(recorder.steps);
  for (gca::StateCells& st : res.trajectory)  // window-local -> core-local (order kept)
    for (auto& v : st.voxels) v = {v[0] - Mf, v[1] - Mf, v[2] - Mf};
  if (gca_out.size() > 0) {
    patch::PatchParams pp = patch_stage(c, ratio_);
    if (!lower.empty()) pp.frozen = &frozen;
    // The owned bands start from finished content; a vote may grow them only as
    // far as their first generation could (from the neighbours' own GCA output),
    // else a second pass over finished content makes the bands denser.
    if (!lower.empty()) pp.vote_envelope = &gca_raw;
    VoxelSet voxels;
    std::vector<uint32_t> source;
    patch::PatchStats ps;
    EXG_RETURN_IF_ERROR(patch::patch_consistency(ex.patches(), gca_out, pp, par, voxels, source, &ps, &workspace_.patch));
    res.window_voxels = static_cast<uint32_t>(voxels.size());
    // The core (everything), and the positions owned outside it, per lower neighbour's core.
    std::vector<CoreVoxels> claimed(27);
    for (size_t i = 0; i < voxels.size(); ++i) {
      uint32_t v[3];
      VoxelSet::coords_of(voxels.keys[i], voxels.resolution, v);
      const int32_t w[3] = {static_cast<int32_t>(v[0]), static_cast<int32_t>(v[1]), static_cast<int32_t>(v[2])};
      int32_t d[3], l[3];
      for (int a = 0; a < 3; ++a) {
        d[a] = floor_div(w[a] - Mf, Tf);
        l[a] = w[a] - Mf - d[a] * Tf;
      }
      CoreVoxels* to = nullptr;
      if ((d[0] | d[1] | d[2]) == 0) to = &res.core;
      else if (owner[voxels.keys[i]] == self) to = &claimed[static_cast<size_t>(code_of(d[0], d[1], d[2]))];
      if (to == nullptr) continue;
      if (to->voxels.resolution == 0) {
        to->tile = {t.x + d[0], t.y + d[1], t.z + d[2]};
        to->voxels.resolution = static_cast<uint32_t>(Tf);
      }
      // Window keys ascend in (z, y, x); so do the core-local keys of one piece.
      to->voxels.keys.push_back(VoxelSet::key_of(static_cast<uint32_t>(l[0]), static_cast<uint32_t>(l[1]),
                                                 static_cast<uint32_t>(l[2]), static_cast<uint32_t>(Tf)));
      to->voxels.features.insert(to->voxels.features.end(), ef + 8 * static_cast<size_t>(source[i]),
                                 ef + 8 * static_cast<size_t>(source[i]) + 8);
      to->source.push_back(source[i]);
      to->distance.push_back(ps.voxel_distance[i]);
    }
    for (CoreVoxels& piece : claimed)
      if (piece.voxels.size() > 0) res.claimed.push_back(std::move(piece));
  }
  res.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  results_[t] = std::move(res);
  ++generated_;
  return Status();
}

Status TiledGenerator::final_core(const CellCoord& t, CoreVoxels& out) const {
  const TileResult* own = find(t);
  if (own == nullptr) return Status(StatusCode::invalid_argument, "tiled generation: tile " + name(t) + " is not generated");
  const OwnerLookup owners = owners_around(t);
  const int32_t Tf = static_cast<int32_t>(tile_ * ratio_);
  std::vector<Placed> all;
  auto owned_by = [&](const CoreVoxels& piece, size_t i, const CellCoord& by) {
    uint32_t v[3];
    VoxelSet::coords_of(piece.voxels.keys[i], piece.voxels.resolution, v);
    const int32_t p[3] = {static_cast<int32_t>(v[0]), static_cast<int32_t>(v[1]), static_cast<int32_t>(v[2])};
    CellCoord o;
    return owners.owner(p, o) && o == by;
  };
  for (size_t i = 0; i < own->core.voxels.size(); ++i)
    if (owned_by(own->core, i, t))
      all.push_back({own->core.voxels.keys[i], &own->core.voxels.features[8 * i], own->core.source[i], own->core.distance[i]});
  // The bands higher-colour neighbours own in this core.
  for (int32_t dz = -1; dz <= 1; ++dz)
    for (int32_t dy = -1; dy <= 1; ++dy)
      for (int32_t dx = -1; dx <= 1; ++dx) {
        const CellCoord n{t.x + dx, t.y + dy, t.z + dz};
        if (colour(n) <= colour(t) || !has_tile(n)) continue;
        const TileResult* nr = find(n);
        if (nr == nullptr)
          return Status(StatusCode::invalid_argument,
                        "tiled generation: the final content of " + name(t) + " needs tile " + name(n) + ", not generated");
        for (const CoreVoxels& piece : nr->claimed)
          if (piece.tile == t)
            for (size_t i = 0; i < piece.voxels.size(); ++i)
              if (owned_by(piece, i, n))
                all.push_back({piece.voxels.keys[i], &piece.voxels.features[8 * i], piece.source[i], piece.distance[i]});
      }
  sort_placed(all);
  out = CoreVoxels();
  out.tile = t;
  out.voxels = voxel_set_of(all, static_cast<uint32_t>(Tf));
  for (const Placed& p : all) out.source.push_back(p.source), out.distance.push_back(p.distance);
  return Status();
}

Status TiledGenerator::assemble_tile(const CellCoord& t, float cell_size, GaussianScene& out) const {
  const TileResult* r = find(t);
  if (r == nullptr) return bad("tile " + name(t) + " is not generated");
  if (!(cell_size > 0)) return bad("the cell size must be positive");
  if (tile_ * ratio_ != exemplar_->fine_resolution())
    return Status(StatusCode::internal, "tiled generation: a tile's core is not the exemplar's cube");
  const OwnerLookup owners = owners_around(t);
  out = GaussianScene();
  // Each piece in its own core's cube: canonical [-1, 1)^3 is that core, T cells of cell_size from its corner.
  auto add_piece = [&](const CoreVoxels& piece) -> Status {
    CoreVoxels kept;
    kept.voxels.resolution = piece.voxels.resolution;
    const int32_t Tf = static_cast<int32_t>(piece.voxels.resolution);
    for (size_t i = 0; i < piece.voxels.size(); ++i) {
      uint32_t v[3];
      VoxelSet::coords_of(piece.voxels.keys[i], piece.voxels.resolution, v);
      const int32_t p[3] = {(piece.tile.x - t.x) * Tf + static_cast<int32_t>(v[0]), (piece.tile.y - t.y) * Tf + static_cast<int32_t>(v[1]),
                            (piece.tile.z - t.z) * Tf + static_cast<int32_t>(v[2])};
      CellCoord o;
      if (!owners.owner(p, o) || o != t) continue;
      kept.voxels.keys.push_back(piece.voxels.keys[i]);
      kept.voxels.features.insert(kept.voxels.features.end(), &piece.voxels.features[8 * i], &piece.voxels.features[8 * i + 8]);
      kept.source.push_back(piece.source[i]);
    }
    if (kept.voxels.size() == 0) return Status();
    GaussianScene part;
    EXG_RETURN_IF_ERROR(assemble_gaussians(exemplar_->bundle(), kept.voxels, kept.source, config_.max_scale_voxels, part));
    const double side = static_cast<double>(tile_) * cell_size;
    Similarity xf;
    xf.scale = static_cast<float>(side / 2);
    xf.t[0] = static_cast<float>((piece.tile.x + 0.5) * side);
    xf.t[1] = static_cast<float>((piece.tile.y + 0.5) * side);
    xf.t[2] = static_cast<float>((piece.tile.z + 0.5) * side);
    transform_scene(xf, part);
    out.append(part);
    return Status();
  };
  EXG_RETURN_IF_ERROR(add_piece(r->core));
  for (const CoreVoxels& piece : r->claimed) EXG_RETURN_IF_ERROR(add_piece(piece));
  return Status();
}

}  // namespace exg::tiles
