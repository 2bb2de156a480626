// Baker benchmark: bake without training of the shared plant (median of runs,
// 1 and 2 threads) and bundle load + verify from memory and from a file.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "bake/bake.h"
#include "io/scene_io.h"
#include "util/file.h"
#include "support/bench_timer.h"
#include "util/thread_pool.h"

using namespace exg;
using test::median_ms;

namespace {


}  // namespace

int main() {
  const std::string plant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
  GaussianScene scene;
  if (!io::read_scene_file(plant, scene).ok()) return 1;
  std::vector<uint8_t> bytes;
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    BakeOptions o;
    o.source_name = "plant.splat";
    const double ms = median_ms(5, [&] {
      BakeResult r;
      if (!bake_exemplar(scene, o, pool.parallel(), r).ok()) std::abort();
      bytes = serialize_bundle(r.contents);
    });
    std::printf("bake_ms threads=%d (iterations 0, plant, load excluded, serialise included): %.1f\n", threads, ms);
  }
  std::printf("bundle_bytes: %zu\n", bytes.size());
  const double mem = median_ms(21, [&] {
    Bundle b;
    if (!Bundle::load_memory(bytes.data(), bytes.size(), "plant", BundleLoadOptions(), b).ok()) std::abort();
  });
  std::printf("bundle_load_verify_ms (memory, zero copy, CRCs on): %.3f\n", mem);
  const std::string path = "/tmp/exg_bench_plant.exgb";
  if (!write_file_atomic(path, bytes.data(), bytes.size()).ok()) return 1;
  const double file = median_ms(21, [&] {
    Bundle b;
    if (!Bundle::load_file(path, BundleLoadOptions(), b).ok()) std::abort();
  });
  std::printf("bundle_load_verify_ms (file, CRCs on): %.3f\n", file);
  std::remove(path.c_str());
  return 0;
}
