// `excellgen generate`: the runtime's whole generation (GCA -> patch
// consistency -> assembly -> placement) for one volume, written as a scene file;
// with --cache DIR, through the generation cache (generate/generation_cache.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include <sys/stat.h>

#include "bake/bank_quality.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/volume_spec.h"
#include "generate/generation_cache.h"
#include "generate/scene_generator.h"
#include "io/scene_io.h"
#include "util/thread_pool.h"

namespace exg::cli {

int cmd_generate(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv,
                         {"volume", "seed", "out", "threads", "render", "steps", "mode-steps", "patch-iterations",
                          "vote-iterations", "translate", "yaw", "scale", "budget-mb", "source-balance", "cache"},
                         {"stats", "exact", "fast", "strict-vote"});
  if (!st.ok()) return fail("generate", st.message());
  if (args.positional().size() != 1) return fail("generate", "expected one BUNDLE argument");
  if (!args.has("out")) return fail("generate", "missing --out scene.ply");
  if (args.has("exact") && args.has("fast")) return fail("generate", "--exact and --fast exclude each other");
  long seed, threads, steps, mode_steps, iterations, votes, budget_mb;
  for (const Status& s : {args.get_int("seed", 0, 0x7FFFFFFF, 1, seed), args.get_int("threads", 0, 256, 0, threads),
                          args.get_int("steps", 0, 64, 7, steps), args.get_int("mode-steps", 0, 64, 1, mode_steps),
                          args.get_int("patch-iterations", 1, 64, 7, iterations),
                          args.get_int("vote-iterations", 0, 64, 5, votes),
                          args.get_int("budget-mb", 0, 1 << 20, 0, budget_mb)})
    if (!s.ok()) return fail("generate", s.message());
  SceneGenerateParams params;
  params.gca.seed = static_cast<uint64_t>(seed);
  params.gca.stochastic_steps = static_cast<uint32_t>(steps);
  params.gca.mode_steps = static_cast<uint32_t>(mode_steps);
  params.patch.iterations = static_cast<uint32_t>(iterations);
  params.patch.vote_iterations = static_cast<uint32_t>(votes);
  params.patch.mode = args.has("fast") ? patch::SearchMode::fast : patch::SearchMode::exact;
  params.patch.fast.seed = static_cast<uint64_t>(seed);
  params.keep_coverage = !args.has("strict-vote");
  params.memory_budget_bytes = static_cast<size_t>(budget_mb) << 20;
  std::vector<float> balance;
  st = args.get_floats("source-balance", 1, balance);
  if (!st.ok()) return fail("generate", st.message());
  if (!balance.empty()) {
    if (!(balance[0] >= 0 && balance[0] <= 1000))
      return fail("generate", "--source-balance must be in [0, 1000] (0: plain nearest neighbour)");
    params.balance_sources = balance[0] > 0;
    params.patch.source_balance = balance[0];
  }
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
  st = out.size() > 4 && out.compare(out.size() - 4, 4, ".spz") == 0 ? io::write_spz_file(scene, out)
                                                                       : io::write_ply_file(scene, out);
  if (!st.ok()) return fail("generate", st.message());
  std::printf("wrote: %s (%zu splats)\n", out.c_str(), scene.size());
  if (args.has("stats")) {
    std::printf("load_ms: %.1f\n", std::chrono::duration<double, std::milli>(t1 - t0).count());
    std::printf("threads: %d\n", pool.threads());
    std::printf("search: %s\n", params.patch.mode == patch::SearchMode::fast ? "fast" : "exact");
    std::printf("conditioning_cells: %u\n", stats.conditioning_cells);
    std::printf("gca_voxels: %u\n", stats.gca_voxels);
    std::printf("voxels: %u\n", stats.voxels);
    std::printf("splats: %zu\n", stats.splats);
    std::printf("coherence: %.4f\n", stats.coherence);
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
