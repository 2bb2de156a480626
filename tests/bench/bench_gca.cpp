// GCA inference benchmark: 8 steps conditioned on a trained bundle's own coarse
// voxels, 1 and 2 threads; the first call of a process (cold buffers) and the
// median of warm calls that reuse a workspace.
//   build/bin/bench_gca [BUNDLE]   (default out/plant.exgb from the quick start)
#include <cstdio>
#include <string>

#include "generate/gca/bundle_weights.h"
#include "generate/gca/generate.h"
#include "support/bench_timer.h"
#include "util/thread_pool.h"

using namespace exg;

int main(int argc, char** argv) {
  const std::string path = argc > 1 ? argv[1] : "out/plant.exgb";
  Bundle bundle;
  Status st = Bundle::load_file(path, BundleLoadOptions(), bundle);
  gca::Weights weights;
  if (st.ok()) st = gca::weights_from_bundle(bundle, weights);
  VoxelSet cond;
  if (st.ok()) st = gca::exemplar_level(bundle, bundle.metadata().coarse_resolution, cond);
  if (!st.ok()) {
    std::fprintf(stderr, "bench_gca: %s\n", st.message().c_str());
    return 1;
  }
  const uint32_t fine = bundle.metadata().fine_resolution;
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    gca::GenerateWorkspace ws;
    gca::GenerateParams p;
    VoxelSet out;
    const double cold = test::best_ms(1, [&] { (void)gca::generate(weights, cond, fine, p, pool.parallel(), out, nullptr, &ws); });
    const double warm = test::median_ms(7, [&] { (void)gca::generate(weights, cond, fine, p, pool.parallel(), out, nullptr, &ws); });
    std::printf("gca_ms threads=%d: first %.1f, warm median %.1f (%zu conditioning cells -> %zu voxels)\n", threads, cold,
                warm, cond.size(), out.size());
  }
  return 0;
}
