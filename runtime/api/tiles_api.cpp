// exg_tiled_volume_*: exemplar-scale volumes generated tile by tile
// (generate/tiles/tiled_generator.h) behind the C API.
#include <cmath>

#include "api/api_internal.h"
#include "api/sized_struct.h"
#include "generate/tiles/tile_state_codec.h"
#include "generate/tiles/tiled_generator.h"

struct exg_tiled_volume {
  exg_context* ctx = nullptr;
  const exg_bundle* bundle = nullptr;
  float cell_size = 0;
  exg::tiles::TiledGenerator generator;
  std::vector<int32_t> tiles_xyz;
  mutable std::vector<int32_t> cells_xyz;  // exg_tiled_volume_cells' answer: a copy of the generator's cells, made on request
  mutable bool cells_current = false;
  std::vector<int32_t> changed_xyz;    // the last edit's changed tiles
};

namespace {

// A tile's cache key: the digest of what its result depends on (its cone's
// windows and tile neighbourhoods), so an edit elsewhere leaves it valid.
exg::CacheKey tile_key(const exg_tiled_volume* v, const exg::tiles::CellCoord& t) {
  std::vector<int32_t> record;
  v->generator.dependency_record(t, record);
  const int32_t xyz[3] = {t.x, t.y, t.z};
  return exg::tile_cache_key(v->bundle->bundle, exg::digest_bytes(record.data(), record.size() * sizeof(int32_t)), xyz,
                             v->generator.margin(), v->cell_size, v->generator.config());
}

// Tile results kept in the context's generation cache (when it has one) for
// every tile the generator makes or needs: a tile generated once, by any run on
// the same lattice, is not generated again while its entry lasts.
exg::tiles::TileStateStore cache_state_store(exg_tiled_volume* v) {
  exg::tiles::TileStateStore s;
  s.load = [v](const exg::tiles::CellCoord& t, exg::tiles::TileResult& out) {
    if (!v->ctx->cache) return false;
    const exg::CacheKey sk = exg::tiles::tile_state_key(tile_key(v, t));
    exg::CacheBlob bytes;
    if (!v->ctx->cache->read(sk.name(), bytes)) return false;
    const exg::Status st = exg::tiles::decode_tile_state(sk, t, bytes.data(), bytes.size(), out);
    if (!st.ok())
      v->ctx->log(EXG_LOG_WARNING, EXG_MSG_CACHE_PROBLEM, "exg_tiled_volume_generate_tile: " + st.message() + "; generated again");
    return st.ok();
  };
  s.store = [v](const exg::tiles::TileResult& r) {
    if (!v->ctx->cache) return;
    const exg::CacheKey sk = exg::tiles::tile_state_key(tile_key(v, r.tile));
    const exg::Status st = v->ctx->cache->write(sk.name(), exg::tiles::encode_tile_state(sk, r));
    if (!st.ok()) v->ctx->log(EXG_LOG_WARNING, EXG_MSG_CACHE_PROBLEM, "exg_tiled_volume_generate_tile: " + st.message());
  };
  return s;
}

exg_result invalid(const exg_context* ctx, const std::string& m) {
  return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT, m);
}

exg_result lattice_of(const exg_context* ctx, const exg_tiled_desc& d, float cell, exg::tiles::LatticeCells& out) {
  const char* fn = "exg_tiled_volume_create: ";
  const uint32_t shape = exg::api::enum_bits(d.shape);
  exg::Status st;
  if (shape == static_cast<uint32_t>(EXG_TILED_CELLS)) {
    if (d.cell_count == 0) return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, std::string(fn) + "no cells");
    if (!d.cells_xyz) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, std::string(fn) + "cells_xyz is NULL");
    if (d.cell_count > exg::tiles::kDefaultMaxLatticeCells)
      return invalid(ctx, std::string(fn) + std::to_string(d.cell_count) + " cells, more than the limit of " +
                              std::to_string(exg::tiles::kDefaultMaxLatticeCells));
    std::vector<exg::tiles::CellCoord> cells(d.cell_count);
    for (size_t i = 0; i < d.cell_count; ++i) cells[i] = {d.cells_xyz[3 * i], d.cells_xyz[3 * i + 1], d.cells_xyz[3 * i + 2]};
    st = out.assign(std::move(cells));
  } else if (shape == static_cast<uint32_t>(EXG_TILED_BOX)) {
    st = exg::tiles::lattice_from_box(d.box_min, d.box_max, cell, out);
  } else if (shape == static_cast<uint32_t>(EXG_TILED_SURFACE_BAND)) {
    if (!d.positions || !d.indices)
      return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, std::string(fn) + "positions and indices must not be NULL");
    if (d.vertex_count > (size_t{1} << 28) || d.index_count > (size_t{1} << 30))
      return invalid(ctx, std::string(fn) + "the ground mesh is larger than the limit (2^28 vertices, 2^30 indices)");
    const std::vector<float> positions(d.positions, d.positions + 3 * d.vertex_count);
    const std::vector<uint32_t> indices(d.indices, d.indices + d.index_count);
    st = exg::tiles::lattice_from_surface_band(positions, indices, d.plan_min, d.plan_max, d.band_height, cell, out);
  } else if (shape == static_cast<uint32_t>(EXG_TILED_MESH)) {
    if (!d.positions || !d.indices)
      return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, std::string(fn) + "positions and indices must not be NULL");
    if (d.vertex_count > (size_t{1} << 28) || d.index_count > (size_t{1} << 30))
      return invalid(ctx, std::string(fn) + "the mesh is larger than the limit (2^28 vertices, 2^30 indices)");
    const uint32_t fill = exg::api::enum_bits(d.mesh_fill);
    if (fill != static_cast<uint32_t>(EXG_MESH_SURFACE) && fill != static_cast<uint32_t>(EXG_MESH_SOLID))
      return invalid(ctx, std::string(fn) + "unknown mesh_fill " + std::to_string(fill));
    const std::vector<float> positions(d.positions, d.positions + 3 * d.vertex_count);
    const std::vector<uint32_t> indices(d.indices, d.indices + d.index_count);
    st = exg::tiles::lattice_from_mesh(positions, indices, fill == static_cast<uint32_t>(EXG_MESH_SOLID), cell, out);
  } else {
    return invalid(ctx, std::string(fn) + "unknown shape " + std::to_string(shape));
  }
  if (!st.ok()) return invalid(ctx, std::string(fn) + st.message());
  return EXG_OK;
}

// A tile read from the generation cache, as a result block.
exg_result cached_tile(exg_tiled_volume* v, const exg::GaussianScene& scene, exg_splats** out) {
  exg_splats* splats = nullptr;
  const exg_result made = exg::api::make_splats(v->ctx, scene, "exg_tiled_volume_generate_tile", &splats);
  if (made != EXG_OK) return made;
  splats->stats.from_cache = 1;
  splats->voxel_size = v->cell_size / static_cast<float>(v->generator.fine_per_cell());
  v->ctx->log(EXG_LOG_INFO, EXG_MSG_GENERATED,
              "exg_tiled_volume_generate_tile: " + std::to_string(scene.size()) + " splats from the generation cache");
  *out = splats;
  return EXG_OK;
}

bool tile_of(const int32_t xyz[3], exg::tiles::CellCoord& t) {
  if (!xyz) return false;
  t = {xyz[0], xyz[1], xyz[2]};
  return true;
}

}  // namespace

extern "C" {

exg_result exg_tiled_volume_create(exg_context* ctx, const exg_bundle* bundle, const exg_tiled_desc* desc,
                                   exg_tiled_volume** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!bundle || !desc || !out)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_create: bundle, desc and out must not be NULL");
  *out = nullptr;
  if (!exg::api::accepted_size<exg_tiled_desc>(desc->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                     exg::api::size_message<exg_tiled_desc>("exg_tiled_volume_create", "desc", "exg_tiled_desc", desc->struct_size));
  const exg_tiled_desc d = exg::api::widen(*desc);
  if (!bundle->trained)
    return ctx->fail(EXG_ERROR_UNTRAINED_BUNDLE, EXG_MSG_BUNDLE_UNTRAINED,
                     "exg_tiled_volume_create: the bundle holds no trained network weights (bake it with training)");
  float cell = d.cell_size;
  if (cell == 0) cell = static_cast<float>(bundle->bundle.metadata().coarse_cell_metres());
  if (!(cell > 0) || !std::isfinite(cell))
    return invalid(ctx, d.cell_size == 0 ? "exg_tiled_volume_create: the bundle does not record its physical scale (bake it "
                                           "with --height-m or --metres-per-unit) and cell_size is 0"
                                         : "exg_tiled_volume_create: cell_size must be a positive finite number of metres");
  // The generation parameters through exg_generate's own translation.
  exg_generate_desc g{};
  g.struct_size = sizeof(g);
  g.seed = d.seed;
  g.search = d.search;
  g.flags = d.flags;
  exg::GenerationConfig config;
  const exg_result tr = exg::api::translate_generate_desc(ctx, g, config, "exg_tiled_volume_create");
  if (tr != EXG_OK) return tr;
  try {
    exg::tiles::LatticeCells cells;
    const exg_result lr = lattice_of(ctx, d, cell, cells);
    if (lr != EXG_OK) return lr;
    exg_tiled_volume* v = ctx->make<exg_tiled_volume>();
    if (!v) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_tiled_volume_create: the host allocator returned NULL");
    exg::tiles::TileParams tp;
    tp.margin = d.margin;
    const exg::Status st = v->generator.init(bundle->prepared, cells, config, tp);
    if (!st.ok()) {
      ctx->destroy(v);
      return invalid(ctx, "exg_tiled_volume_create: " + st.message());
    }
    v->ctx = ctx;
    v->bundle = bundle;
    v->cell_size = cell;
    v->generator.set_state_store(cache_state_store(v));
    for (const exg::tiles::CellCoord& t : v->generator.tiles()) v->tiles_xyz.insert(v->tiles_xyz.end(), {t.x, t.y, t.z});
    *out = v;
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_tiled_volume_create: out of memory");
  }
}

void exg_tiled_volume_destroy(exg_tiled_volume* v) {
  if (v) v->ctx->destroy(v);
}

exg_result exg_tiled_volume_tiles(const exg_tiled_volume* v, const int32_t** tiles_xyz, size_t* count, uint32_t* tile_cells) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  if (!tiles_xyz || !count)
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_tiles: tiles_xyz and count must not be NULL");
  *tiles_xyz = v->tiles_xyz.data();
  *count = v->tiles_xyz.size() / 3;
  if (tile_cells) *tile_cells = v->generator.tile_cells();
  return EXG_OK;
}

exg_result exg_tiled_volume_generate_tile(exg_tiled_volume* v, const int32_t tile_xyz[3], exg_splats** out) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  exg::tiles::CellCoord t;
  if (!out || !tile_of(tile_xyz, t))
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_generate_tile: tile_xyz and out must not be NULL");
  *out = nullptr;
  if (!v->generator.has_tile(t))
    return invalid(v->ctx, "exg_tiled_volume_generate_tile: tile (" + std::to_string(t.x) + ", " + std::to_string(t.y) + ", " +
                               std::to_string(t.z) + ") holds no cell of the volume");
  try {
    // Through the context's generation cache when it has one: a hit skips the
    // tile and the cone below it (they are generated if a later tile needs them).
    exg::CacheKey key;
    std::string problem;
    if (v->ctx->cache) {
      key = tile_key(v, t);
      exg::CacheBlob bytes;
      if (v->ctx->cache->read(key.name(), bytes)) {
        exg::GaussianScene scene;
        const exg::Status st = exg::decode_cache_entry(key, bytes.data(), bytes.size(), scene);
        if (st.ok()) {
          // Its generator state too, when stored: the tiles that continue it need it.
          exg::tiles::TileResult state;
          if (!v->generator.find(t) && cache_state_store(v).load(t, state)) {
            const exg::Status adopted = v->generator.adopt(std::move(state));
            if (!adopted.ok()) v->ctx->log(EXG_LOG_WARNING, EXG_MSG_CACHE_PROBLEM, "exg_tiled_volume_generate_tile: " + adopted.message());
          }
          return cached_tile(v, scene, out);
        }
        problem = st.message() + "; regenerated";
      }
    }
    const uint64_t before = v->generator.generated_count();
    exg::Status st = v->generator.generate_tile(t, v->ctx->parallel);
    exg::GaussianScene scene;
    if (st.ok()) st = v->generator.assemble_tile(t, v->cell_size, scene);
    if (!st.ok()) return v->ctx->fail(exg::api::result_of(st.code()), EXG_MSG_GENERATION_FAILED, "exg_tiled_volume_generate_tile: " + st.message());
    if (v->ctx->cache) {
      // (The generator stored the state of every tile it generated for this one.)
      const exg::Status stored = v->ctx->cache->write(key.name(), exg::encode_cache_entry(key, scene));
      if (!stored.ok()) problem += (problem.empty() ? "" : "; ") + stored.message();
    }
    if (!problem.empty()) v->ctx->log(EXG_LOG_WARNING, EXG_MSG_CACHE_PROBLEM, "exg_tiled_volume_generate_tile: " + problem);
    exg_splats* splats = nullptr;
    const exg_result made = exg::api::make_splats(v->ctx, scene, "exg_tiled_volume_generate_tile", &splats);
    if (made != EXG_OK) return made;
    const exg::tiles::TileResult* r = v->generator.find(t);
    splats->stats.total_ms = r->ms;
    splats->stats.voxels = static_cast<uint32_t>(r->core.voxels.size());
    // A fine voxel: the coarse cell over the fine/coarse ratio.
    splats->voxel_size = v->cell_size / static_cast<float>(v->generator.fine_per_cell());
    v->ctx->log(EXG_LOG_INFO, EXG_MSG_GENERATED,
                "exg_tiled_volume_generate_tile: " + std::to_string(scene.size()) + " splats, " +
                    std::to_string(v->generator.generated_count() - before) + " tiles generated for it");
    *out = splats;
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return v->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_tiled_volume_generate_tile: out of memory");
  } catch (...) {
    return v->ctx->fail(EXG_ERROR_INTERNAL, EXG_MSG_GENERATION_FAILED, "exg_tiled_volume_generate_tile: internal error");
  }
}

exg_result exg_tiled_volume_release_tile(exg_tiled_volume* v, const int32_t tile_xyz[3]) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  exg::tiles::CellCoord t;
  if (!tile_of(tile_xyz, t))
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_release_tile: tile_xyz is NULL");
  v->generator.release(t);
  return EXG_OK;
}

exg_result exg_tiled_volume_edit_cells(exg_tiled_volume* v, exg_cell_edit edit, const int32_t* cells_xyz, size_t count,
                                       const int32_t** changed_tiles, size_t* changed_count) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  const char* fn = "exg_tiled_volume_edit_cells: ";
  if ((!cells_xyz && count > 0) || !changed_tiles || !changed_count)
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, std::string(fn) + "cells_xyz, changed_tiles and changed_count must not be NULL");
  const uint32_t mode = exg::api::enum_bits(edit);
  if (mode != static_cast<uint32_t>(EXG_CELLS_ADD) && mode != static_cast<uint32_t>(EXG_CELLS_REMOVE))
    return invalid(v->ctx, std::string(fn) + "unknown edit " + std::to_string(mode) + " (EXG_CELLS_ADD or EXG_CELLS_REMOVE)");
  const bool add = mode == static_cast<uint32_t>(EXG_CELLS_ADD);
  if (count > exg::tiles::kDefaultMaxLatticeCells || (add && v->generator.cells().size() + count > exg::tiles::kDefaultMaxLatticeCells))
    return invalid(v->ctx, std::string(fn) + "the volume would pass the limit of " + std::to_string(exg::tiles::kDefaultMaxLatticeCells) + " cells");
  try {
    std::vector<exg::tiles::CellCoord> cells(count);
    for (size_t i = 0; i < count; ++i) cells[i] = {cells_xyz[3 * i], cells_xyz[3 * i + 1], cells_xyz[3 * i + 2]};
    std::vector<exg::tiles::CellCoord> changed;
    const exg::Status st = v->generator.edit_cells(cells, add, changed);
    if (!st.ok()) return invalid(v->ctx, std::string(fn) + st.message());
    v->changed_xyz.clear();
    for (const exg::tiles::CellCoord& t : changed) v->changed_xyz.insert(v->changed_xyz.end(), {t.x, t.y, t.z});
    if (!changed.empty()) {
      v->tiles_xyz.clear();
      for (const exg::tiles::CellCoord& t : v->generator.tiles()) v->tiles_xyz.insert(v->tiles_xyz.end(), {t.x, t.y, t.z});
      v->cells_current = false;
    }
    *changed_tiles = v->changed_xyz.data();
    *changed_count = changed.size();
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return v->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, std::string(fn) + "out of memory");
  }
}

exg_result exg_tiled_volume_cells(const exg_tiled_volume* v, const int32_t** cells_xyz, size_t* count) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  if (!cells_xyz || !count)
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_cells: cells_xyz and count must not be NULL");
  try {
    if (!v->cells_current) {
      v->cells_xyz.clear();
      v->cells_xyz.reserve(3 * v->generator.cells().size());
      for (const exg::tiles::CellCoord& c : v->generator.cells().cells()) v->cells_xyz.insert(v->cells_xyz.end(), {c.x, c.y, c.z});
      v->cells_current = true;
    }
  } catch (const std::bad_alloc&) {
    return v->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_tiled_volume_cells: out of memory");
  }
  *cells_xyz = v->cells_xyz.data();
  *count = v->cells_xyz.size() / 3;
  return EXG_OK;
}

exg_result exg_tiled_volume_release_except(exg_tiled_volume* v, const int32_t* tiles_xyz, size_t count, size_t* released) {
  if (!v) return EXG_ERROR_NULL_POINTER;
  if (!tiles_xyz && count > 0)
    return v->ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_tiled_volume_release_except: tiles_xyz is NULL");
  try {
    std::vector<exg::tiles::CellCoord> keep(count);
    for (size_t i = 0; i < count; ++i) tile_of(tiles_xyz + 3 * i, keep[i]);
    const size_t n = v->generator.release_except(keep);
    if (released) *released = n;
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return v->ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_tiled_volume_release_except: out of memory");
  }
}

}  // extern "C"
