#include "streaming.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <set>

#include <excellgen/excellgen_vulkan.h>

#include "generation.h"

namespace host {

namespace {
// Whether the sorted (z, then y, then x) lattice list holds cell c.
bool contains_cell(const int32_t* cells, size_t count, const TileKey& c) {
  size_t lo = 0, hi = count;
  while (lo < hi) {
    const size_t mid = (lo + hi) / 2;
    const int32_t* m = cells + 3 * mid;
    const bool less = m[2] != c[2] ? m[2] < c[2] : m[1] != c[1] ? m[1] < c[1] : m[0] < c[0];
    if (less) lo = mid + 1;
    else hi = mid;
  }
  return lo < count && cells[3 * lo] == c[0] && cells[3 * lo + 1] == c[1] && cells[3 * lo + 2] == c[2];
}
}  // namespace

TileStream::~TileStream() { exg_tiled_volume_destroy(volume_); }

bool TileStream::open(exg_bundle* bundle, const level::Volume& v, const StreamOptions& options, std::string& error) {
  options_ = options;
  exg_bundle_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  if (exg_bundle_get_info(bundle, &info) != EXG_OK) return error = "cannot read the bundle's info", false;
  if (!(info.coarse_cell_metres > 0))
    return error = "\"scale\": \"exemplar\" needs a bundle that records its physical scale (bake it with --height-m or "
                   "--metres-per-unit)",
           false;
  exg_tiled_desc d;
  std::memset(&d, 0, sizeof d);
  d.struct_size = sizeof d;
  std::vector<float> world;  // a mesh volume's vertices in world space
  if (v.is_mesh) {
    for (size_t i = 0; i + 2 < v.local_positions.size(); i += 3) {
      float w[3];
      v.world.apply(&v.local_positions[i], w);
      world.insert(world.end(), w, w + 3);
    }
    d.shape = EXG_TILED_MESH;
    d.positions = world.data();
    d.vertex_count = world.size() / 3;
    d.indices = v.indices.data();
    d.index_count = v.indices.size();
    d.mesh_fill = EXG_MESH_SOLID;
  } else if (v.is_band) {
    d.shape = EXG_TILED_SURFACE_BAND;
    d.positions = v.ground_positions.data();
    d.vertex_count = v.ground_positions.size() / 3;
    d.indices = v.ground_indices.data();
    d.index_count = v.ground_indices.size();
    d.plan_min[0] = v.box_min[0], d.plan_min[1] = v.box_min[2];
    d.plan_max[0] = v.box_max[0], d.plan_max[1] = v.box_max[2];
    d.band_height = v.band_height;
  } else {
    d.shape = EXG_TILED_BOX;
    std::memcpy(d.box_min, v.box_min, sizeof d.box_min);
    std::memcpy(d.box_max, v.box_max, sizeof d.box_max);
  }
  d.seed = v.seed;
  d.search = options.exact ? EXG_SEARCH_EXACT : EXG_SEARCH_FAST;
  const exg_result r = exg_tiled_volume_create(ctx_, bundle, &d, &volume_);
  if (r != EXG_OK) {
    error = std::string("tiles: ") + exg_result_string(r) + (last_sdk_message.empty() ? "" : " (" + last_sdk_message + ")");
    return false;
  }
  const int32_t* tiles = nullptr;
  size_t count = 0;
  uint32_t tile_cells = 0;
  exg_tiled_volume_tiles(volume_, &tiles, &count, &tile_cells);
  cell_metres_ = static_cast<float>(info.coarse_cell_metres);
  tile_cells_ = tile_cells;
  tile_metres_ = cell_metres_ * static_cast<float>(tile_cells);
  // The level's saved brush edits, on top of the box, band or mesh; the net
  // change records only what they change (a hand-written file may list more).
  const int32_t* now = nullptr;
  size_t now_count = 0;
  if (!v.lattice_removed.empty() && cells(now, now_count))
    for (size_t i = 0; i + 2 < v.lattice_removed.size(); i += 3) {
      const TileKey c{v.lattice_removed[i], v.lattice_removed[i + 1], v.lattice_removed[i + 2]};
      if (contains_cell(now, now_count, c)) removed_.insert(c);
    }
  if (!apply_cells(EXG_CELLS_REMOVE, v.lattice_removed, error)) return error = "saved edits: " + error, false;
  if (!v.lattice_added.empty() && cells(now, now_count))
    for (size_t i = 0; i + 2 < v.lattice_added.size(); i += 3) {
      const TileKey c{v.lattice_added[i], v.lattice_added[i + 1], v.lattice_added[i + 2]};
      if (!contains_cell(now, now_count, c)) added_.insert(c), removed_.erase(c);
    }
  if (!apply_cells(EXG_CELLS_ADD, v.lattice_added, error)) return error = "saved edits: " + error, false;
  refresh_tiles();
  return true;
}

void TileStream::refresh_tiles() {
  const int32_t* tiles = nullptr;
  size_t count = 0;
  exg_tiled_volume_tiles(volume_, &tiles, &count, nullptr);
  centres_.clear();
  for (size_t i = 0; i < count; ++i) {
    const TileKey k{tiles[3 * i], tiles[3 * i + 1], tiles[3 * i + 2]};
    centres_[k] = {(static_cast<float>(k[0]) + 0.5f) * tile_metres_, (static_cast<float>(k[1]) + 0.5f) * tile_metres_,
                   (static_cast<float>(k[2]) + 0.5f) * tile_metres_};
  }
}

bool TileStream::apply_cells(exg_cell_edit mode, const std::vector<int32_t>& xyz, std::string& error) {
  if (xyz.empty()) return true;
  const int32_t* changed = nullptr;
  size_t count = 0;
  const exg_result r = exg_tiled_volume_edit_cells(volume_, mode, xyz.data(), xyz.size() / 3, &changed, &count);
  if (r != EXG_OK) return error = std::string(exg_result_string(r)) + (last_sdk_message.empty() ? "" : " (" + last_sdk_message + ")"), false;
  return true;
}

bool TileStream::cells(const int32_t*& xyz, size_t& count) const {
  return exg_tiled_volume_cells(volume_, &xyz, &count) == EXG_OK;
}

bool TileStream::has_cell(const TileKey& cell) const {
  const int32_t* xyz = nullptr;
  size_t count = 0;
  return cells(xyz, count) && contains_cell(xyz, count, cell);
}

bool TileStream::edit(const BrushStroke& stroke, TileSink& sink, TileEdit& report, std::string& error) {
  report = TileEdit();
  const int32_t* now = nullptr;
  size_t now_count = 0;
  if (!cells(now, now_count)) return error = "cannot read the volume's cells", false;
  auto present = [&](const TileKey& c) { return contains_cell(now, now_count, c); };
  const bool add = stroke.mode == BrushMode::add;
  const int32_t reach = static_cast<int32_t>(std::floor(std::fmax(0.0f, stroke.radius)));
  std::vector<TileKey> toggled;
  for (int32_t dz = -reach; dz <= reach; ++dz)
    for (int32_t dy = -reach; dy <= reach; ++dy)
      for (int32_t dx = -reach; dx <= reach; ++dx) {
        if (static_cast<float>(dx * dx + dy * dy + dz * dz) > stroke.radius * stroke.radius) continue;
        const TileKey c{stroke.centre[0] + dx, stroke.centre[1] + dy, stroke.centre[2] + dz};
        if (present(c) != add) toggled.push_back(c);
      }
  if (toggled.empty()) return true;
  std::vector<int32_t> xyz;
  for (const TileKey& c : toggled) xyz.insert(xyz.end(), c.begin(), c.end());
  const int32_t* changed = nullptr;
  size_t changed_count = 0;
  const exg_result r = exg_tiled_volume_edit_cells(volume_, add ? EXG_CELLS_ADD : EXG_CELLS_REMOVE, xyz.data(), toggled.size(),
                                                   &changed, &changed_count);
  if (r != EXG_OK) return error = std::string(exg_result_string(r)) + (last_sdk_message.empty() ? "" : " (" + last_sdk_message + ")"), false;
  // The net change against the box, band or mesh: a cell added back after a removal is no edit.
  for (const TileKey& c : toggled) {
    std::set<TileKey>& undo = add ? removed_ : added_;
    if (!undo.erase(c)) (add ? added_ : removed_).insert(c);
  }
  (add ? report.added : report.removed) = toggled.size();
  report.tiles_changed = changed_count;
  for (size_t i = 0; i < changed_count; ++i) {
    const auto h = held_.find({changed[3 * i], changed[3 * i + 1], changed[3 * i + 2]});
    if (h == held_.end()) continue;
    if (h->second.set) sink.hide(h->second.set);
    held_.erase(h);
    ++report.hidden;
  }
  refresh_tiles();
  return true;
}

std::vector<int32_t> TileStream::cells_added() const {
  std::vector<int32_t> out;
  for (const TileKey& c : added_) out.insert(out.end(), c.begin(), c.end());
  return out;
}

std::vector<int32_t> TileStream::cells_removed() const {
  std::vector<int32_t> out;
  for (const TileKey& c : removed_) out.insert(out.end(), c.begin(), c.end());
  return out;
}

double TileStream::estimate() const {
  return generated_ ? static_cast<double>(generated_splats_) / static_cast<double>(generated_) : 0.0;
}

std::vector<TileKey> TileStream::plan(const float focus[3]) const {
  struct Ranked {
    float d2;
    TileKey key;
  };
  std::vector<Ranked> near;
  const float r2 = options_.radius * options_.radius;
  for (const auto& [key, c] : centres_) {
    const float dx = c[0] - focus[0], dz = c[2] - focus[2];
    const float d2 = dx * dx + dz * dz;
    if (d2 <= r2) near.push_back({d2, key});
  }
  // Nearest first; equal distances in coordinate order, so the plan is the same on every run.
  std::sort(near.begin(), near.end(), [](const Ranked& a, const Ranked& b) { return a.d2 < b.d2 || (a.d2 == b.d2 && a.key < b.key); });
  std::vector<TileKey> out;
  const double guess = estimate();
  double total = 0;
  for (const Ranked& r : near) {
    const auto h = held_.find(r.key);
    const double n = h != held_.end() ? static_cast<double>(h->second.count) : guess;
    if (total + n > static_cast<double>(options_.splat_budget) && !out.empty()) break;
    total += n;
    out.push_back(r.key);
  }
  return out;
}

bool TileStream::next_missing(const std::vector<TileKey>& planned, const TileKey* busy, TileKey& out) const {
  for (const TileKey& k : planned)
    if (!held_.count(k) && !(busy && *busy == k)) return out = k, true;
  return false;
}

exg_result TileStream::generate(const TileKey& key, exg_splats** out, double& ms) {
  const auto t0 = std::chrono::steady_clock::now();
  exg_result r = exg_tiled_volume_generate_tile(volume_, key.data(), out);
  // The renderer's levels of detail here too (the generation thread), so showing the tile only uploads it.
  if (r == EXG_OK) r = exg_splats_build_lod(*out);
  if (r != EXG_OK && *out) exg_splats_destroy(*out), *out = nullptr;
  ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

bool TileStream::commit(const TileKey& key, exg_splats* splats, double ms, const std::vector<TileKey>& planned, TileSink& sink) {
  exg_splats_data d;
  std::memset(&d, 0, sizeof d);
  exg_splats_view(splats, &d);
  ++generated_;
  generated_splats_ += d.count;
  generation_ms_ += ms;
  tile_ms_.push_back(ms);
  const auto at = std::find(planned.begin(), planned.end(), key);
  bool fits = resident_splats() + d.count <= options_.splat_budget;
  // Held tiles planned after this one (farther) make room for it, farthest first.
  for (auto k = planned.end(); !fits && at != planned.end() && k != at + 1;) {
    const auto h = held_.find(*--k);
    if (h == held_.end()) continue;
    if (h->second.set) sink.hide(h->second.set);
    held_.erase(h);
    fits = resident_splats() + d.count <= options_.splat_budget;
  }
  bool shown = false;
  if (at != planned.end() && !held_.count(key)) {
    StreamedTile t;
    t.key = key;
    t.count = d.count;
    t.ms = ms;
    t.set = d.count && fits ? sink.show(splats) : 0;
    // Over the budget alone, or the renderer could not take it (its capacity):
    // held as empty, so it is not asked for again until it drops out of the plan.
    if (!t.set && d.count) t.count = 0, t.refused = true, ++refused_;
    held_[key] = t;
    shown = !t.refused;
  }
  exg_splats_destroy(splats);
  return shown;
}

size_t TileStream::evict(const std::vector<TileKey>& planned, TileSink& sink) {
  const std::set<TileKey> keep(planned.begin(), planned.end());
  size_t n = 0;
  for (auto it = held_.begin(); it != held_.end();) {
    if (keep.count(it->first)) {
      ++it;
      continue;
    }
    if (it->second.set) sink.hide(it->second.set);
    it = held_.erase(it);
    ++n;
  }
  return n;
}

std::vector<TileKey> TileStream::keep(const std::vector<TileKey>& planned) const {
  std::vector<TileKey> out = planned;
  for (const auto& [k, t] : held_) out.push_back(k);
  return out;
}

void TileStream::release_far(const std::vector<TileKey>& keep) {
  // The SDK keeps what generating `keep` needs (each tile's cone) and drops the rest.
  std::vector<int32_t> xyz;
  xyz.reserve(3 * keep.size());
  for (const TileKey& k : keep) xyz.insert(xyz.end(), k.begin(), k.end());
  exg_tiled_volume_release_except(volume_, xyz.data(), keep.size(), nullptr);
}

uint64_t TileStream::resident_splats() const {
  uint64_t n = 0;
  for (const auto& [k, t] : held_) n += t.count;
  return n;
}

void TileStream::hide_all(TileSink& sink) {
  for (auto& [k, t] : held_)
    if (t.set) sink.hide(t.set);
  held_.clear();
}

StepReport step(TileStream& stream, const float focus[3], unsigned max_new, TileSink& sink) {
  StepReport r;
  std::vector<TileKey> planned = stream.plan(focus);
  r.evicted = stream.evict(planned, sink);
  for (unsigned k = 0; k < max_new; ++k) {
    TileKey key;
    if (!stream.next_missing(planned, nullptr, key)) break;
    stream.release_far(stream.keep(planned));
    exg_splats* splats = nullptr;
    double ms = 0;
    const exg_result g = stream.generate(key, &splats, ms);
    if (g != EXG_OK) {
      r.error = std::string(exg_result_string(g)) + (last_sdk_message.empty() ? "" : " (" + last_sdk_message + ")");
      break;
    }
    ++r.generated;
    r.ms.push_back(ms);
    stream.commit(key, splats, ms, planned, sink);
    planned = stream.plan(focus);  // the estimate of a tile's splats has changed
    r.evicted += stream.evict(planned, sink);
  }
  TileKey key;
  r.complete = !stream.next_missing(planned, nullptr, key);
  return r;
}

}  // namespace host
