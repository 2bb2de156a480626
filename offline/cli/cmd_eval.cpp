// `excellgen eval`: generate from a trained bundle for a volume and print
// quality metrics as `name: value` lines.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "assemble/voxel_nn.h"
#include "bake/bank_quality.h"
#include "bundle_generated.h"
#include "image/png.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/volume_spec.h"
#include "eval/metrics.h"
#include "gca/bundle_weights.h"
#include "gca/generate.h"
#include "grid/conditioning.h"
#include "io/gltf_mesh.h"
#include "util/thread_pool.h"
#include "voxelize/features.h"

namespace exg::cli {
namespace {

// The same voxels with random unit-half features: the scale for feature distances.
VoxelSet random_features(const VoxelSet& v, uint64_t seed) {
  VoxelSet r = v;
  for (size_t i = 0; i < r.keys.size(); ++i) {
    float f[8];
    for (uint64_t k = 0; k < 8; ++k) {
      uint64_t x = seed * 0x9E3779B97F4A7C15ull + i * 8 + k;
      x = (x ^ (x >> 31)) * 0xBF58476D1CE4E5B9ull;
      x ^= x >> 29;
      f[k] = static_cast<float>(x >> 40) / 8388608.0f - 1.0f;
    }
    normalize_halves(f);
    std::copy_n(f, 8, &r.features[8 * i]);
  }
  return r;
}

// FNV-1a over the keys and feature bytes: equal output <=> equal hash (in practice),
// for determinism checks across thread counts and builds.
uint64_t hash_voxels(const VoxelSet& v) {
  uint64_t h = 1469598103934665603ull;
  auto eat = [&h](const void* p, size_t n) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  eat(v.keys.data(), v.keys.size() * sizeof(uint32_t));
  eat(v.features.data(), v.features.size() * sizeof(float));
  return h;
}

}  // namespace

int cmd_eval(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv, {"volume", "seeds", "threads", "steps", "mode-steps", "render"}, {});
  if (!st.ok()) return fail("eval", st.message());
  if (args.positional().size() != 1) return fail("eval", "expected one BUNDLE argument");
  long threads, steps, mode_steps;
  for (const Status& s : {args.get_int("threads", 0, 256, 0, threads), args.get_int("steps", 0, 64, 7, steps),
                          args.get_int("mode-steps", 0, 64, 1, mode_steps)})
    if (!s.ok()) return fail("eval", s.message());
  std::vector<uint32_t> seeds;
  st = args.get_uint_list("seeds", 0xFFFFFFFFu, seeds);
  if (!st.ok()) return fail("eval", st.message());
  if (seeds.empty()) seeds = {1, 2};

  Bundle bundle;
  st = Bundle::load_file(args.positional()[0], BundleLoadOptions(), bundle);
  if (!st.ok()) return fail("eval", st.message());
  gca::Weights weights;
  st = gca::weights_from_bundle(bundle, weights);
  if (!st.ok()) return fail("eval", args.positional()[0] + ": " + st.message());
  VoxelSet cond, exemplar;
  bool is_exemplar = false;
  st = parse_volume(args.get("volume", "exemplar"), bundle, cond, is_exemplar);
  if (!st.ok()) return fail("eval", st.message());
  const uint32_t fine = bundle.metadata().fine_resolution();
  st = gca::exemplar_level(bundle, fine, exemplar);
  if (!st.ok()) return fail("eval", st.message());

  ThreadPool pool(static_cast<int>(threads));
  gca::GenerateParams params;
  params.stochastic_steps = static_cast<uint32_t>(steps);
  params.mode_steps = static_cast<uint32_t>(mode_steps);
  std::vector<VoxelSet> results;
  gca::GenerateWorkspace workspace;
  double coverage_sum = 0, spill_sum = 0, ms_sum = 0, iou_ex_sum = 0, mean_d = 0, cov_d = 0, mean_r = 0, cov_r = 0;
  for (uint32_t seed : seeds) {
    params.seed = seed;
    VoxelSet out;
    gca::GenerateStats stats;
    st = gca::generate(weights, cond, fine, params, pool.parallel(), out, &stats, &workspace);
    if (!st.ok()) return fail("eval", st.message());
    coverage_sum += coverage(out, cond);
    spill_sum += spill(out, cond);
    ms_sum += stats.ms;
    iou_ex_sum += iou(out, exemplar);
    mean_d += mean_distance(out, exemplar);
    cov_d += cov_distance(out, exemplar);
    const VoxelSet rnd = random_features(out, seed);
    mean_r += mean_distance(rnd, exemplar);
    cov_r += cov_distance(rnd, exemplar);
    std::printf("seed %u: voxels %zu, hash %016llx, gca_ms %.1f\n", seed, out.size(),
                static_cast<unsigned long long>(hash_voxels(out)), stats.ms);
    results.push_back(std::move(out));
  }
  const double n = static_cast<double>(seeds.size());
  std::printf("volume: %s\n", args.get("volume", "exemplar").c_str());
  std::printf("conditioning_cells: %zu\n", cond.size());
  std::printf("exemplar_voxels: %zu\n", exemplar.size());
  std::printf("voxels: %.1f\n", [&] { double s = 0; for (auto& r : results) s += static_cast<double>(r.size()); return s / n; }());
  std::printf("gca_ms: %.1f\n", ms_sum / n);
  std::printf("coverage: %.4f\n", coverage_sum / n);
  std::printf("spill: %.4f\n", spill_sum / n);
  if (results.size() >= 2) std::printf("iou_seeds: %.4f\n", iou(results[0], results[1]));
  if (is_exemplar) std::printf("iou_exemplar: %.4f\n", iou_ex_sum / n);
  std::printf("feature_mean_distance: %.4f\n", mean_d / n);
  std::printf("feature_cov_distance: %.4f\n", cov_d / n);
  std::printf("feature_mean_distance_random_baseline: %.4f\n", mean_r / n);
  std::printf("feature_cov_distance_random_baseline: %.4f\n", cov_r / n);
  if (args.has("render")) {
    // A picture of the first seed: voxel-wise nearest-neighbour assembly from the bank.
    std::vector<uint32_t> match;
    GaussianScene scene;
    st = match_voxels_nn(exemplar, results[0], pool.parallel(), match);
    if (st.ok()) st = assemble_matched(bundle, results[0], match, scene);
    std::vector<uint8_t> rgb;
    if (st.ok()) st = render_view_rgb8(scene, scene, 1, 1280, 720, pool.parallel(), rgb);
    if (st.ok()) st = write_png(args.get("render"), 1280, 720, 3, rgb.data());
    if (!st.ok()) return fail("eval", st.message());
    std::printf("splats: %zu (voxel-nn assembly of seed %u)\n", scene.size(), seeds[0]);
    std::printf("wrote: %s\n", args.get("render").c_str());
  }
  return 0;
}

}  // namespace exg::cli
