// `excellgen eval`: generate from a trained bundle for a volume and print
// quality metrics as `name: value` lines.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "generate/assemble/voxel_nn.h"
#include "bake/bank_quality.h"
#include "core/random.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "cli/generation_args.h"
#include "cli/volume_spec.h"
#include "eval/methods.h"
#include "eval/metrics.h"
#include "eval/structure.h"
#include "generate/gca/bundle_weights.h"
#include "generate/gca/generate.h"
#include "grid/conditioning.h"
#include "io/gltf_mesh.h"
#include "reference/raster/orbit_views.h"
#include "util/thread_pool.h"
#include "voxelize/features.h"

namespace exg::cli {
namespace {

// The same voxels with random unit-half features: the scale for feature distances.
VoxelSet random_features(const VoxelSet& v, uint64_t seed) {
  VoxelSet r = v;
  for (size_t i = 0; i < r.keys.size(); ++i) {
    float f[8];
    for (uint64_t k = 0; k < 8; ++k) f[k] = static_cast<float>(2.0 * unit_double(splitmix64(seed * kGoldenGamma + i * 8 + k)) - 1.0);
    normalize_halves(f);
    std::copy_n(f, 8, &r.features[8 * i]);
  }
  return r;
}

// Structure against chance (issue 14): a random fill is the result's voxel count
// placed uniformly inside the conditioning cells, each voxel copying a uniformly
// random exemplar voxel.
struct Structure {
  double chamfer_rx = 0, chamfer_xr = 0, chamfer_rx_rand = 0, chamfer_xr_rand = 0, layout = 0, layout_shuffled = 0,
         height_tv = 0, psnr = 0, psnr_rand = 0, source_occupancy = 0, exemplar_occupancy = 0, distinct = 0, top5 = 0;
  void add(const Structure& o) {
    chamfer_rx += o.chamfer_rx, chamfer_xr += o.chamfer_xr, chamfer_rx_rand += o.chamfer_rx_rand;
    chamfer_xr_rand += o.chamfer_xr_rand, layout += o.layout, layout_shuffled += o.layout_shuffled;
    height_tv += o.height_tv, psnr += o.psnr, psnr_rand += o.psnr_rand;
    source_occupancy += o.source_occupancy, exemplar_occupancy += o.exemplar_occupancy;
    distinct += o.distinct, top5 += o.top5;
  }
  void scale(double k) {
    for (double* v : {&chamfer_rx, &chamfer_xr, &chamfer_rx_rand, &chamfer_xr_rand, &layout, &layout_shuffled,
                      &height_tv, &psnr, &psnr_rand, &source_occupancy, &exemplar_occupancy, &distinct, &top5})
      *v *= k;
  }
  double layout_ratio() const { return layout_shuffled > 0 ? layout / layout_shuffled : 0.0; }
};

constexpr int kPsnrWidth = 80, kPsnrHeight = 45;

// Mean PSNR over the documented views of `scene` against `reference` (framed on it).
Status mean_view_psnr(const GaussianScene& scene, const GaussianScene& reference, const Parallel& par, double& out) {
  out = 0;
  std::vector<uint8_t> a, b;
  for (int v = 0; v < kOrbitViewCount; ++v) {
    EXG_RETURN_IF_ERROR(render_view_rgb8(reference, reference, v, kPsnrWidth, kPsnrHeight, par, a));
    EXG_RETURN_IF_ERROR(render_view_rgb8(scene, reference, v, kPsnrWidth, kPsnrHeight, par, b));
    out += psnr_rgb8(a, b) / kOrbitViewCount;
  }
  return Status();
}

Status measure_structure(const Bundle& bundle, const PreparedExemplar& ex, const VoxelSet& cond,
                         const GaussianScene& exemplar_scene, const VoxelSet& result, std::vector<uint32_t> source,
                         uint64_t seed, const Parallel& par, Structure& s) {
  const VoxelSet& exemplar = ex.patches().voxels();
  if (source.empty()) EXG_RETURN_IF_ERROR(match_voxels_nn(exemplar, result, par, source));
  VoxelSet fill = random_fill(cond, exemplar.resolution, result.size(), seed);
  std::vector<uint32_t> fill_source(fill.size());
  for (size_t i = 0; i < fill.size(); ++i)
    fill_source[i] = static_cast<uint32_t>(splitmix64(seed * 0xD1B54A32D192ED03ull + i) % exemplar.size());
  s.chamfer_rx = chamfer(result, exemplar);
  s.chamfer_xr = chamfer(exemplar, result);
  s.chamfer_rx_rand = chamfer(fill, exemplar);
  s.chamfer_xr_rand = chamfer(exemplar, fill);
  const LayoutError le = layout_error(result, exemplar, cond);
  s.layout = le.result;
  s.layout_shuffled = le.shuffled;
  s.height_tv = height_profile_tv(exemplar, source);
  const SourceUse use = source_use(exemplar, source);
  s.source_occupancy = use.sources;
  s.exemplar_occupancy = use.exemplar;
  s.distinct = use.distinct_share;
  s.top5 = use.top5_share;
  GaussianScene scene, fill_scene;
  EXG_RETURN_IF_ERROR(assemble_gaussians(bundle, result, source, defaults::kMaxScaleVoxels, scene));
  EXG_RETURN_IF_ERROR(assemble_gaussians(bundle, fill, fill_source, defaults::kMaxScaleVoxels, fill_scene));
  EXG_RETURN_IF_ERROR(mean_view_psnr(scene, exemplar_scene, par, s.psnr));
  return mean_view_psnr(fill_scene, exemplar_scene, par, s.psnr_rand);
}

struct Row {
  double coverage = 0, spill = 0, iou_seeds = 0, iou_exemplar = 0, coherence = 0, completeness = 0, mean_d = 0,
         cov_d = 0, mean_r = 0, cov_r = 0, ms = 0, voxels = 0;
  Structure structure;  // exemplar volumes only
  MethodResult first;
};

// What structure needs beyond the prepared exemplar (null: not measured).
struct StructureInputs {
  const Bundle* bundle = nullptr;
  GaussianScene exemplar_scene;  // the exemplar assembled like a result (every voxel its own source)
};

void print_structure(const char* prefix, const Structure& s) {
  std::printf("%schamfer_result_to_exemplar: %.4f\n", prefix, s.chamfer_rx);
  std::printf("%schamfer_result_to_exemplar_random_fill: %.4f\n", prefix, s.chamfer_rx_rand);
  std::printf("%schamfer_exemplar_to_result: %.4f\n", prefix, s.chamfer_xr);
  std::printf("%schamfer_exemplar_to_result_random_fill: %.4f\n", prefix, s.chamfer_xr_rand);
  std::printf("%slayout_error: %.4f (%.4f against %.4f for the exemplar's cells shuffled)\n", prefix, s.layout_ratio(),
              s.layout, s.layout_shuffled);
  std::printf("%sheight_profile_tv: %.4f\n", prefix, s.height_tv);
  std::printf("%ssource_patch_occupancy: %.2f (exemplar mean %.2f cells of 125)\n", prefix, s.source_occupancy,
              s.exemplar_occupancy);
  std::printf("%ssource_distinct_share: %.4f\n", prefix, s.distinct);
  std::printf("%ssource_top5_share: %.4f (uniform use: 0.05)\n", prefix, s.top5);
  std::printf("%scoarse_psnr: %.2f\n", prefix, s.psnr);
  std::printf("%scoarse_psnr_random_fill: %.2f\n", prefix, s.psnr_rand);
}

Status evaluate(Method m, const PreparedExemplar& ex, const VoxelSet& cond, const std::vector<uint32_t>& seeds,
                GenerationConfig config, const Parallel& par, bool print_seeds, const StructureInputs* structure,
                Row& row) {
  const VoxelSet& exemplar = ex.patches().voxels();
  patch::IndexedPatches exemplar_patches;
  EXG_RETURN_IF_ERROR(exemplar_patches.build(exemplar, par));
  std::vector<VoxelSet> results;
  for (uint32_t seed : seeds) {
    config.seed = seed;  // the one seed, as `generate --seed` uses it: the same voxels for the same seed
    MethodResult r;
    EXG_RETURN_IF_ERROR(run_method(m, ex, cond, config, par, r));
    row.coverage += coverage(r.voxels, cond);
    row.spill += spill(r.voxels, cond);
    row.iou_exemplar += iou(r.voxels, exemplar);
    row.mean_d += mean_distance(r.voxels, exemplar);
    row.cov_d += cov_distance(r.voxels, exemplar);
    const VoxelSet rnd = random_features(r.voxels, seed);
    row.mean_r += mean_distance(rnd, exemplar);
    row.cov_r += cov_distance(rnd, exemplar);
    double coh = 0, comp = 0;
    patch::IndexedPatches result_patches;
    EXG_RETURN_IF_ERROR(result_patches.build(r.voxels, par));
    EXG_RETURN_IF_ERROR(patch::mean_nearest_patch_distance(result_patches, exemplar_patches, config.feature_weight, par, coh));
    EXG_RETURN_IF_ERROR(patch::mean_nearest_patch_distance(exemplar_patches, result_patches, config.feature_weight, par, comp));
    row.coherence += coh;
    row.completeness += comp;
    row.ms += r.ms;
    row.voxels += static_cast<double>(r.voxels.size());
    if (print_seeds)
      std::printf("seed %u: voxels %zu, voxel_digest %016llx, ms %.1f\n", seed, r.voxels.size(),
                  static_cast<unsigned long long>(voxel_digest(r.voxels)), r.ms);
    if (structure) {
      Structure s;
      EXG_RETURN_IF_ERROR(
          measure_structure(*structure->bundle, ex, cond, structure->exemplar_scene, r.voxels, r.source, seed, par, s));
      if (print_seeds)
        std::printf("seed %u: chamfer %.3f/%.3f (random fill %.3f/%.3f), layout_error %.3f, height_profile_tv %.3f, "
                    "coarse_psnr %.2f (random fill %.2f)\n",
                    seed, s.chamfer_rx, s.chamfer_xr, s.chamfer_rx_rand, s.chamfer_xr_rand, s.layout_ratio(),
                    s.height_tv, s.psnr, s.psnr_rand);
      row.structure.add(s);
    }
    if (results.empty()) row.first = r;
    results.push_back(std::move(r.voxels));
  }
  const double n = static_cast<double>(seeds.size());
  for (double* v : {&row.coverage, &row.spill, &row.iou_exemplar, &row.mean_d, &row.cov_d, &row.mean_r, &row.cov_r,
                    &row.coherence, &row.completeness, &row.ms, &row.voxels})
    *v /= n;
  row.structure.scale(1.0 / n);
  row.iou_seeds = results.size() >= 2 ? iou(results[0], results[1]) : NAN;
  return Status();
}

}  // namespace

int cmd_eval(int argc, char** argv) {
  Args args;
  std::set<std::string> valued = {"volume", "seeds", "threads", "render", "method", "baseline"};
  std::set<std::string> flags;
  add_generation_options(valued, flags, false);
  Status st = args.parse(argc, argv, valued, flags);
  if (!st.ok()) return fail("eval", st.message());
  if (args.positional().size() != 1) return fail("eval", "expected one BUNDLE argument");
  GenerationConfig config;
  st = bind_generation_args(args, false, config);
  if (!st.ok()) return fail("eval", st.message());
  long threads;
  st = args.get_int("threads", 0, 256, 0, threads);
  if (!st.ok()) return fail("eval", st.message());
  std::vector<uint32_t> seeds;
  st = args.get_uint_list("seeds", 0x80000000u, seeds);
  if (!st.ok()) return fail("eval", st.message());
  for (uint32_t s : seeds)
    if (s == 0) return fail("eval", "--seeds: seeds start at 1 (as generate --seed)");
  if (seeds.empty()) seeds = {1, 2};
  Method method = Method::full;
  st = parse_method(args.get("method", "full"), method);
  if (!st.ok()) return fail("eval", "--method: " + st.message());
  std::vector<Method> baselines;
  if (args.has("baseline")) {
    const std::string b = args.get("baseline");
    if (b == "all") {
      baselines = {Method::full_strict, Method::gca, Method::voxel_nn, Method::patch_nn, Method::patch_only};
    } else {
      Method m;
      st = parse_method(b, m);
      if (!st.ok() || m == Method::full) return fail("eval", "--baseline must be full-strict, voxel-nn, patch-nn, patch-only, gca or all");
      baselines = {m};
    }
  }

  Bundle bundle;
  st = Bundle::load_file(args.positional()[0], BundleLoadOptions(), bundle);
  if (!st.ok()) return fail("eval", st.message());
  ThreadPool pool(static_cast<int>(threads));
  PreparedExemplar ex;
  st = ex.prepare(bundle, pool.parallel());
  if (!st.ok()) return fail("eval", args.positional()[0] + ": " + st.message());
  VoxelSet cond;
  bool is_exemplar = false;
  st = parse_volume(args.get("volume", "exemplar"), bundle, cond, is_exemplar);
  if (!st.ok()) return fail("eval", st.message());

  StructureInputs structure;
  if (is_exemplar) {
    const VoxelSet& exemplar = ex.patches().voxels();
    std::vector<uint32_t> identity(exemplar.size());
    for (size_t i = 0; i < identity.size(); ++i) identity[i] = static_cast<uint32_t>(i);
    structure.bundle = &bundle;
    st = assemble_gaussians(bundle, exemplar, identity, config.max_scale_voxels, structure.exemplar_scene);
    if (!st.ok()) return fail("eval", st.message());
  }
  const StructureInputs* measure = is_exemplar ? &structure : nullptr;
  Row row;
  st = evaluate(method, ex, cond, seeds, config, pool.parallel(), true, measure, row);
  if (!st.ok()) return fail("eval", st.message());
  std::printf("method: %s (%s search)\n", method_name(method), config.search == patch::SearchMode::fast ? "fast" : "exact");
  std::printf("volume: %s\n", args.get("volume", "exemplar").c_str());
  std::printf("conditioning_cells: %zu\n", cond.size());
  std::printf("exemplar_voxels: %zu\n", ex.patches().voxels().size());
  std::printf("voxels: %.1f\n", row.voxels);
  std::printf("ms: %.1f\n", row.ms);
  std::printf("coverage: %.4f\n", row.coverage);
  std::printf("spill: %.4f\n", row.spill);
  if (seeds.size() >= 2) std::printf("iou_seeds: %.4f\n", row.iou_seeds);
  if (is_exemplar) std::printf("iou_exemplar: %.4f\n", row.iou_exemplar);
  std::printf("coherence: %.4f\n", row.coherence);
  std::printf("completeness: %.4f\n", row.completeness);
  std::printf("feature_mean_distance: %.4f\n", row.mean_d);
  std::printf("feature_cov_distance: %.4f\n", row.cov_d);
  std::printf("feature_mean_distance_random_baseline: %.4f\n", row.mean_r);
  std::printf("feature_cov_distance_random_baseline: %.4f\n", row.cov_r);
  if (is_exemplar) {
    print_structure("", row.structure);
    if (method != Method::gca) {  // the stage before patch consistency, to tell which one loses structure
      Row gca_row;
      st = evaluate(Method::gca, ex, cond, seeds, config, pool.parallel(), false, measure, gca_row);
      if (!st.ok()) return fail("eval", st.message());
      std::printf("gca_feature_mean_distance: %.4f\n", gca_row.mean_d);
      print_structure("gca_", gca_row.structure);
    }
  }
  if (!baselines.empty()) {
    std::printf("\n| method | coverage | spill | coherence | completeness | iou_seeds | feature_mean | ms |\n");
    std::printf("|---|---|---|---|---|---|---|---|\n");
    auto print_row = [](Method m, const Row& r) {
      std::printf("| %s | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.0f |\n", method_name(m), r.coverage, r.spill,
                  r.coherence, r.completeness, r.iou_seeds, r.mean_d, r.ms);
    };
    print_row(method, row);
    for (Method b : baselines) {
      Row br;
      st = evaluate(b, ex, cond, seeds, config, pool.parallel(), false, nullptr, br);
      if (!st.ok()) return fail("eval", std::string(method_name(b)) + ": " + st.message());
      print_row(b, br);
    }
  }
  if (args.has("render")) {
    // A picture of the first seed, assembled from the bank.
    const MethodResult& r = row.first;
    std::vector<uint32_t> source = r.source;
    GaussianScene scene;
    st = source.empty() ? match_voxels_nn(ex.patches().voxels(), r.voxels, pool.parallel(), source) : Status();
    if (st.ok()) st = assemble_gaussians(bundle, r.voxels, source, config.max_scale_voxels, scene);
    if (st.ok()) st = render_view_png(scene, 1, 1280, 720, pool.parallel(), args.get("render"));
    if (!st.ok()) return fail("eval", st.message());
    std::printf("splats: %zu (%s, seed %u)\n", scene.size(), method_name(method), seeds[0]);
    std::printf("wrote: %s\n", args.get("render").c_str());
  }
  return 0;
}

}  // namespace exg::cli
