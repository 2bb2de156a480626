// `excellgen tiles`: an exemplar-scale volume (the fine voxel keeps the
// capture's physical size) of any extent, generated in tiles
// (generate/tiles/tiled_generator.h) and written as one scene in the volume's
// frame (metres, y up). Reports every tile as it is made, the time per tile and,
// with --seams, how the content at tile borders compares with inside tiles.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numeric>

#include "cli/args.h"
#include "cli/commands.h"
#include "cli/generation_args.h"
#include "eval/tile_seams.h"
#include "generate/tiles/tiled_generator.h"
#include "io/gltf_mesh.h"
#include "io/scene_io.h"
#include "util/thread_pool.h"

namespace exg::cli {
namespace {

// --box x0,y0,z0,x1,y1,z1 (metres), --band MESH.glb,HEIGHT_M[,x0,z0,x1,z1] (metres; default: the mesh's plan)
// or --mesh MESH.glb (the cells it overlaps or encloses, metres).
Status volume_cells(const Args& args, float cell, tiles::LatticeCells& out) {
  if (int(args.has("box")) + int(args.has("band")) + int(args.has("mesh")) != 1)
    return Status(StatusCode::invalid_argument, "give one of --box, --band or --mesh");
  if (args.has("mesh")) {
    std::vector<float> positions;
    std::vector<uint32_t> indices;
    EXG_RETURN_IF_ERROR(load_gltf_triangles(args.get("mesh"), positions, indices));
    return tiles::lattice_from_mesh(positions, indices, true, cell, out);
  }
  if (args.has("box")) {
    std::vector<float> v;
    EXG_RETURN_IF_ERROR(args.get_floats("box", 6, v));
    return tiles::lattice_from_box(&v[0], &v[3], cell, out);
  }
  const std::string spec = args.get("band");
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t comma; (comma = spec.find(',', start)) != std::string::npos; start = comma + 1) parts.push_back(spec.substr(start, comma - start));
  parts.push_back(spec.substr(start));
  if (parts.size() != 2 && parts.size() != 6)
    return Status(StatusCode::invalid_argument, "--band must be MESH.glb,HEIGHT_M or MESH.glb,HEIGHT_M,x0,z0,x1,z1");
  std::vector<float> numbers;
  for (size_t i = 1; i < parts.size(); ++i) {
    char* end = nullptr;
    const float f = std::strtof(parts[i].c_str(), &end);
    if (parts[i].empty() || *end != '\0' || !std::isfinite(f))
      return Status(StatusCode::invalid_argument, "--band: '" + parts[i] + "' is not a number");
    numbers.push_back(f);
  }
  std::vector<float> positions;
  std::vector<uint32_t> indices;
  EXG_RETURN_IF_ERROR(load_gltf_triangles(parts[0], positions, indices));
  float lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  if (numbers.size() == 5) {
    lo[0] = numbers[1], lo[1] = numbers[2], hi[0] = numbers[3], hi[1] = numbers[4];
  } else {
    for (size_t i = 0; i < positions.size(); i += 3) {
      lo[0] = std::min(lo[0], positions[i]), hi[0] = std::max(hi[0], positions[i]);
      lo[1] = std::min(lo[1], positions[i + 2]), hi[1] = std::max(hi[1], positions[i + 2]);
    }
  }
  return tiles::lattice_from_surface_band(positions, indices, lo, hi, numbers[0], cell, out);
}

}  // namespace

int cmd_tiles(int argc, char** argv) {
  Args args;
  std::set<std::string> valued = {"box", "band", "mesh", "out", "threads", "metres-per-unit", "order", "margin", "limit-tiles"};
  std::set<std::string> flags = {"stats", "seams"};
  add_generation_options(valued, flags, true);
  Status st = args.parse(argc, argv, valued, flags);
  if (!st.ok()) return fail("tiles", st.message());
  if (args.positional().size() != 1) return fail("tiles", "expected one BUNDLE argument");
  if (!args.has("out")) return fail("tiles", "missing --out field.ply");
  GenerationConfig config;
  st = bind_generation_args(args, true, config);
  long threads, margin, limit;
  if (st.ok()) st = args.get_int("threads", 0, 256, 0, threads);
  if (st.ok()) st = args.get_int("margin", 0, 1024, 0, margin);
  if (st.ok()) st = args.get_int("limit-tiles", 0, 1 << 30, 0, limit);
  const std::string order = args.get("order", "forward");
  if (st.ok() && order != "forward" && order != "reverse" && order != "interleaved")
    st = Status(StatusCode::invalid_argument, "--order must be forward, reverse or interleaved");
  if (!st.ok()) return fail("tiles", st.message());

  Bundle bundle;
  st = Bundle::load_file(args.positional()[0], BundleLoadOptions(), bundle);
  if (!st.ok()) return fail("tiles", st.message());
  double metres_per_unit = bundle.metadata().metres_per_unit;
  std::vector<float> mpu;
  st = args.get_floats("metres-per-unit", 1, mpu);
  if (!st.ok()) return fail("tiles", st.message());
  if (!mpu.empty()) {
    if (!(mpu[0] > 0) || !std::isfinite(mpu[0])) return fail("tiles", "--metres-per-unit must be a positive number");
    metres_per_unit = mpu[0];
  }
  if (!(metres_per_unit > 0))
    return fail("tiles", args.positional()[0] + " does not record its physical scale: bake it with --height-m H (or "
                "--metres-per-unit U), or give --metres-per-unit here");
  const double cell = metres_per_unit * bundle.metadata().region_size / bundle.metadata().coarse_resolution;
  tiles::LatticeCells cells;
  st = volume_cells(args, static_cast<float>(cell), cells);
  if (!st.ok()) return fail("tiles", st.message());

  ThreadPool pool(static_cast<int>(threads));
  PreparedExemplar exemplar;
  st = exemplar.prepare(bundle, pool.parallel());
  if (!st.ok()) return fail("tiles", args.positional()[0] + ": " + st.message());
  tiles::TiledGenerator gen;
  tiles::TileParams tp;
  tp.margin = static_cast<uint32_t>(margin);
  st = gen.init(exemplar, cells, config, tp);
  if (!st.ok()) return fail("tiles", st.message());
  std::vector<tiles::CellCoord> wanted = gen.tiles();
  if (limit > 0 && wanted.size() > static_cast<size_t>(limit)) wanted.resize(static_cast<size_t>(limit));
  if (order == "reverse") std::reverse(wanted.begin(), wanted.end());
  if (order == "interleaved") {  // odd positions first, then even: a different dependency walk
    std::vector<tiles::CellCoord> odd, even;
    for (size_t i = 0; i < wanted.size(); ++i) (i % 2 ? odd : even).push_back(wanted[i]);
    wanted = odd;
    wanted.insert(wanted.end(), even.begin(), even.end());
  }
  std::printf("volume: %zu cells of %.4g m, %zu tiles of %u cells (%.3g m), margin %u cells, %d threads\n", cells.size(),
              cell, gen.tiles().size(), gen.tile_cells(), gen.tile_cells() * cell, gen.margin(), pool.threads());
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t i = 0; i < wanted.size(); ++i) {
    const uint64_t before = gen.generated_count();
    st = gen.generate_tile(wanted[i], pool.parallel());
    if (!st.ok()) return fail("tiles", st.message());
    const tiles::TileResult* r = gen.find(wanted[i]);
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = static_cast<double>(gen.generated_count()) / std::max(elapsed, 1e-9);
    std::printf("tile %zu/%zu (%d, %d, %d): %zu voxels, %.0f ms%s; %.2f tiles/s, %.0f s left\n", i + 1, wanted.size(),
                wanted[i].x, wanted[i].y, wanted[i].z, r->core.voxels.size(), r->ms,
                gen.generated_count() - before > 1 ? " (with its dependencies)" : "", rate,
                static_cast<double>(std::max<int64_t>(0, static_cast<int64_t>(wanted.size()) - static_cast<int64_t>(gen.held()))) / rate);
    std::fflush(stdout);
  }
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  // Every held tile in tile order: one scene and one digest.
  GaussianScene scene;
  uint64_t digest = 0;
  std::vector<double> per_tile;
  for (const tiles::CellCoord& t : gen.tiles()) {
    const tiles::TileResult* r = gen.find(t);
    if (r == nullptr) continue;
    per_tile.push_back(r->ms);
    digest = digest * 0x100000001B3ull ^ voxel_digest(r->core.voxels);
    for (uint32_t s : r->core.source) digest = digest * 31 + s;
    for (const tiles::CoreVoxels& piece : r->claimed) {
      digest = digest * 0x100000001B3ull ^ voxel_digest(piece.voxels);
      for (uint32_t s : piece.source) digest = digest * 31 + s;
    }
    GaussianScene part;
    st = gen.assemble_tile(t, static_cast<float>(cell), part);
    if (!st.ok()) return fail("tiles", st.message());
    scene.append(part);
  }
  const std::string out = args.get("out");
  st = io::write_scene_by_extension(scene, out);
  if (!st.ok()) return fail("tiles", st.message());
  std::printf("wrote: %s (%zu splats, %zu tiles)\n", out.c_str(), scene.size(), per_tile.size());
  std::printf("tiles_digest: %016llx\n", static_cast<unsigned long long>(digest));
  if (args.has("stats") && !per_tile.empty()) {
    std::vector<double> sorted = per_tile;
    std::sort(sorted.begin(), sorted.end());
    std::printf("tile_ms: median %.1f, mean %.1f, max %.1f (%zu tiles, %.0f ms in all)\n", sorted[sorted.size() / 2],
                std::accumulate(sorted.begin(), sorted.end(), 0.0) / static_cast<double>(sorted.size()), sorted.back(),
                sorted.size(), total_ms);
  }
  if (args.has("seams")) {
    TileSeamReport rep;
    st = measure_tile_seams(exemplar, gen, cells, config.feature_weight, 2, pool.parallel(), rep);
    if (!st.ok()) return fail("tiles", st.message());
    auto rel = [](double a, double b) { return b != 0 ? (a - b) / b : 0.0; };
    for (const auto& [label, c] : {std::pair<const char*, const SeamClass&>{"border", rep.border}, {"seam", rep.seam}}) {
      std::printf("%s_density: %.4f, inside %.4f (%+.1f%%; %llu and %llu fine cells)\n", label, c.density,
                  rep.inside.density, 100 * rel(c.density, rep.inside.density), static_cast<unsigned long long>(c.cells),
                  static_cast<unsigned long long>(rep.inside.cells));
      std::printf("%s_coherence: %.4f, inside %.4f (%+.1f%%; %llu and %llu voxels)\n", label, c.coherence,
                  rep.inside.coherence, 100 * rel(c.coherence, rep.inside.coherence), static_cast<unsigned long long>(c.voxels),
                  static_cast<unsigned long long>(rep.inside.voxels));
    }
    for (const auto& [label, p] : {std::pair<const char*, const SeamProfile&>{"later", rep.later}, {"earlier", rep.earlier}}) {
      std::printf("profile_%s (coherence / density by fine voxels from the face):", label);
      for (int i = 0; i < kSeamProfileLayers; ++i) std::printf(" %d: %.3f / %.3f", i, p.coherence[i], p.density[i]);
      std::printf("\n");
    }
  }
  return 0;
}

}  // namespace exg::cli
