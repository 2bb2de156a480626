// `excellgen generate`: the runtime's whole generation (GCA -> patch
// consistency -> assembly -> placement) for one volume, written as a scene file;
// with --cache DIR, through the generation cache (generate/generation_cache.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>

#include <sys/stat.h>

#include "bake/bank_quality.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/generation_args.h"
#include "cli/volume_spec.h"
#include "generate/generation_cache.h"
#include "generate/scene_generator.h"
#include "io/scene_io.h"
#include "util/thread_pool.h"

namespace exg::cli {

int cmd_generate(int argc, char** argv) {
  Args args;
  std::set<std::string> valued = {"volume", "out", "threads", "render", "translate", "yaw", "scale", "cache"};
  std::set<std::string> flags = {"stats"};
  add_generation_options(valued, flags, true);
  Status st = args.parse(argc, argv, valued, flags);
  if (!st.ok()) return fail("generate", st.message());
  if (args.positional().size() != 1) return fail("generate", "expected one BUNDLE argument");
  if (!args.has("out")) return fail("generate", "missing --out scene.ply");
  GenerationConfig params;
  st = bind_generation_args(args, true, params);
  if (!st.ok()) return fail("generate", st.message());
  long threads;
  st = args.get_int("threads", 0, 256, 0, threads);
  if (!st.ok()) return fail("generate", st.message());
  std::vector<float> translate, yaw, scale;
  for (const Status& s : {args.get_floats("translate", 3, translate), args.get_floats("yaw", 1, yaw),
                          args.get_floats("scale", 1, scale)})
    if (!s.ok()) return fail("generate", s.message());
  if (!translate.empty()) std::copy_n(translate.data(), 3, params.placement.t);
  if (!yaw.empty()) {
    const float up[3] = {0, 1, 0};
    params.placement.R = axis_angle(up, yaw[0] * 3.14159265f / 180.0f);
  }
  if (!scale.empty()) params.placement.scale = scale[0];

  const auto t0 = std::chrono::steady_clock::now();
  Bundle bundle;
  st = Bundle::load_file(args.positional()[0], BundleLoadOptions(), bundle);
  if (!st.ok()) return fail("generate", st.message());
  ThreadPool pool(static_cast<int>(threads));
  // Prepared on demand: a cache hit needs no preparation.
  PreparedExemplar exemplar;
  auto prepare = [&](const PreparedExemplar*& p) -> Status {
    p = &exemplar;
    if (exemplar.fine_resolution() != 0) return Status();
    const Status ps = exemplar.prepare(bundle, pool.parallel());
    return ps.ok() ? ps : Status(ps.code(), args.positional()[0] + ": " + ps.message());
  };
  VoxelSet cond;
  bool is_exemplar = false;
  st = parse_volume(args.get("volume", "exemplar"), bundle, cond, is_exemplar);
  if (!st.ok()) return fail("generate", st.message());
  const auto t1 = std::chrono::steady_clock::now();

  GaussianScene scene;
  SceneGenerateStats stats;
  if (args.has("cache")) {
    const std::string dir = args.get("cache");
    ::mkdir(dir.c_str(), 0755);
    struct stat folder;
    if (::stat(dir.c_str(), &folder) != 0 || !S_ISDIR(folder.st_mode))
      return fail("generate", "--cache " + dir + ": not a folder and cannot be made");
    CacheOutcome outcome;
    st = generate_scene_cached(bundle, prepare, cond, params, pool.parallel(), FolderCacheStore(dir), scene, &stats,
                               outcome);
    if (!outcome.problem.empty()) std::fprintf(stderr, "generate: cache: %s\n", outcome.problem.c_str());
    if (st.ok())
      std::printf("cache: %s (%s/%s.exgc)\n", outcome.hit ? "hit" : "miss, stored", dir.c_str(),
                  generation_cache_key(bundle, cond, params).name().c_str());
  } else {
    const PreparedExemplar* ex = nullptr;
    st = prepare(ex);
    if (st.ok()) st = generate_scene(*ex, cond, params, pool.parallel(), scene, &stats);
  }
  if (!st.ok()) return fail("generate", st.message());
  const std::string out = args.get("out");
  st = io::write_scene_by_extension(scene, out);
  if (!st.ok()) return fail("generate", st.message());
  std::printf("wrote: %s (%zu splats)\n", out.c_str(), scene.size());
  if (args.has("stats")) {
    std::printf("load_ms: %.1f\n", std::chrono::duration<double, std::milli>(t1 - t0).count());
    std::printf("threads: %d\n", pool.threads());
    std::printf("search: %s\n", params.search == patch::SearchMode::fast ? "fast" : "exact");
    std::printf("conditioning_cells: %u\n", stats.conditioning_cells);
    std::printf("gca_voxels: %u\n", stats.gca_voxels);
    std::printf("voxels: %u\n", stats.voxels);
    std::printf("splats: %zu\n", stats.splats);
    std::printf("coherence: %.4f\n", stats.coherence);
    if (stats.voxel_digest != 0) std::printf("voxel_digest: %016llx\n", static_cast<unsigned long long>(stats.voxel_digest));
    std::printf("gca_ms: %.1f\n", stats.gca_ms);
    std::printf("patch_ms: %.1f (source balancing %.1f)\n", stats.patch_ms, stats.balance_ms);
    std::printf("assemble_ms: %.1f\n", stats.assemble_ms);
    std::printf("total_ms: %.1f\n", stats.total_ms);
  }
  if (args.has("render")) {
    st = render_view_png(scene, 1, 1280, 720, pool.parallel(), args.get("render"));
    if (!st.ok()) return fail("generate", st.message());
    std::printf("wrote: %s\n", args.get("render").c_str());
  }
  return 0;
}

}  // namespace exg::cli
