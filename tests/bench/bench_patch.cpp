// Patch consistency benchmark: the 7 iterations, exact and fast (with the coarse
// context term, as generation runs them; EXG_BENCH_NO_CONTEXT=1: without), on the plant
// (its GCA output from a trained bundle) and on a dense 18k-voxel lawn, 2 threads;
// per iteration time, the share of pairs the exact search scored, and for fast
// mode its exact share and mean excess over the exact distances.
//   build/bin/bench_patch [BUNDLE]   (default out/plant.exgb from the quick start)
#include <cstdio>
#include <cstdlib>
#include <string>

#include "reference/diagnostics/fast_exact_gap.h"
#include "generate/gca/bundle_weights.h"
#include "generate/scene_generator.h"
#include "support/bench_timer.h"
#include "support/voxel_fixtures.h"
#include "util/thread_pool.h"

using namespace exg;

namespace {

void run(const char* name, const VoxelSet& exemplar, const VoxelSet& generated, ThreadPool& pool) {
  patch::ExemplarPatches ex;
  // As generation runs it: the coarse context term over 4^3 cells (64 fine / 16 coarse);
  // EXG_BENCH_NO_CONTEXT=1 measures the fine distance alone.
  const uint32_t context_cell = std::getenv("EXG_BENCH_NO_CONTEXT") != nullptr ? 0 : 4;
  if (!ex.build(exemplar, pool.parallel(), context_cell).ok()) return;
  std::printf("%s: exemplar %zu voxels, generated %zu voxels, coarse context %s\n", name, exemplar.size(), generated.size(),
              context_cell ? "on" : "off");
  std::printf("| mode | ms (7 it.) | per iteration ms | scored pairs | mean distance | exact share | mean excess |\n|---|---|---|---|---|---|---|\n");
  const bool skip_exact = std::getenv("EXG_BENCH_FAST_ONLY") != nullptr;
  for (patch::SearchMode mode : {patch::SearchMode::exact, patch::SearchMode::fast}) {
    if (skip_exact && mode == patch::SearchMode::exact) continue;
    patch::PatchParams p;
    p.context_cell = context_cell;
    p.mode = mode;
    if (const char* r = std::getenv("EXG_FAST_ROUNDS")) p.fast.rounds = static_cast<uint32_t>(std::atoi(r));
    if (const char* r = std::getenv("EXG_FAST_COLD_ROUNDS")) p.fast.cold_rounds = static_cast<uint32_t>(std::atoi(r));
    if (const char* r = std::getenv("EXG_FAST_RANDOM")) p.fast.random_global = static_cast<uint32_t>(std::atoi(r));
    VoxelSet out;
    std::vector<uint32_t> source;
    patch::PatchStats st;
    patch::PatchWorkspace ws;
    const double ms = test::median_ms(mode == patch::SearchMode::exact ? 1 : 3, [&] {
      (void)patch::patch_consistency(ex, generated, p, pool.parallel(), out, source, &st, &ws);
    });
    std::string per;
    for (double t : st.iteration_ms) per += (per.empty() ? "" : " ") + std::to_string(static_cast<int>(t + 0.5));
    patch::FastExactGap gap;
    if (mode == patch::SearchMode::fast) {
      p.observer = patch::fast_exact_gap_observer(gap);
      (void)patch::patch_consistency(ex, generated, p, pool.parallel(), out, source, nullptr, &ws);
    }
    if (mode == patch::SearchMode::exact)
      std::printf("(exact: %llu patches reused their match across iterations; voxels per iteration", static_cast<unsigned long long>(st.patches_reused));
    for (uint32_t v : st.voxels_per_iteration) if (mode == patch::SearchMode::exact) std::printf(" %u", v);
    if (mode == patch::SearchMode::exact) std::printf(")\n");
    std::printf("| %s | %.1f | %s | %.2f%% | %.4f | %s | %s |\n", mode == patch::SearchMode::exact ? "exact" : "fast", ms,
                per.c_str(), 100.0 * static_cast<double>(st.search.pairs_scored) / static_cast<double>(st.search.pairs_bounded),
                st.mean_distance, mode == patch::SearchMode::fast ? std::to_string(gap.exact_share).c_str() : "1",
                mode == patch::SearchMode::fast ? std::to_string(gap.mean_excess).c_str() : "0");
  }
}

}  // namespace

int main(int argc, char** argv) {
  ThreadPool pool(2);
  const std::string path = argc > 1 ? argv[1] : "out/plant.exgb";
  Bundle bundle;
  PreparedExemplar prepared;
  Status st = Bundle::load_file(path, BundleLoadOptions(), bundle);
  if (st.ok()) st = prepared.prepare(bundle, pool.parallel());
  VoxelSet cond, gca_out;
  if (st.ok()) st = gca::exemplar_level(bundle, prepared.coarse_resolution(), cond);
  if (st.ok()) st = gca::generate(prepared.weights(), cond, prepared.fine_resolution(), gca::GenerateParams(), pool.parallel(), gca_out);
  if (!st.ok()) {
    std::fprintf(stderr, "bench_patch: %s\n", st.message().c_str());
    return 1;
  }
  run("plant (GCA output, seed 1)", prepared.patches().voxels(), gca_out, pool);
  if (std::getenv("EXG_BENCH_PLANT_ONLY")) return 0;
  run("dense lawn", test::dense_lawn(64, 1), test::dense_lawn(64, 2), pool);
  return 0;
}
