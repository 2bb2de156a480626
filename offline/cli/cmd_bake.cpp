#include <chrono>
#include <cstdio>
#include <vector>

#include "bake/bake.h"
#include "bake/bank_quality.h"
#include "bundle/bank_decode.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "io/scene_io.h"
#include "util/file.h"
#include "util/thread_pool.h"

namespace exg::cli {
namespace {

Status read_text_option(const Args& args, const std::string& text_opt, const std::string& file_opt, std::string& out) {
  out = args.get(text_opt);
  if (!args.has(file_opt)) return Status();
  std::vector<uint8_t> bytes;
  EXG_RETURN_IF_ERROR(read_file_bytes(args.get(file_opt), bytes));
  out.assign(bytes.begin(), bytes.end());
  return Status();
}

Status parse_bake_options(const Args& args, BakeOptions& o, long& threads) {
  std::vector<float> v;
  EXG_RETURN_IF_ERROR(args.get_floats("center", 3, v));
  if (!v.empty()) o.region.has_center = true, std::copy(v.begin(), v.end(), o.region.center);
  EXG_RETURN_IF_ERROR(args.get_floats("up", 3, v));
  if (!v.empty()) o.region.has_up = true, std::copy(v.begin(), v.end(), o.region.up);
  EXG_RETURN_IF_ERROR(args.get_floats("size", 1, v));
  if (!v.empty()) o.region.has_size = true, o.region.size = v[0];
  EXG_RETURN_IF_ERROR(args.get_floats("yaw", 1, v));
  if (!v.empty()) o.region.yaw_degrees = v[0];
  EXG_RETURN_IF_ERROR(args.get_floats("opacity-threshold", 1, v));
  if (!v.empty()) o.opacity_threshold = v[0];
  long finest, fine, coarse, clusters, kiters, seed, iterations;
  EXG_RETURN_IF_ERROR(args.get_int("finest", 1, 1024, 128, finest));
  EXG_RETURN_IF_ERROR(args.get_int("fine", 1, 1024, 64, fine));
  EXG_RETURN_IF_ERROR(args.get_int("coarse", 1, 1024, 16, coarse));
  EXG_RETURN_IF_ERROR(args.get_int("clusters", 1, 64, 10, clusters));
  EXG_RETURN_IF_ERROR(args.get_int("kmeans-iterations", 0, 1000, 10, kiters));
  EXG_RETURN_IF_ERROR(args.get_int("seed", 0, 2147483647L, 1, seed));
  EXG_RETURN_IF_ERROR(args.get_int("iterations", 0, 10000000, 0, iterations));
  EXG_RETURN_IF_ERROR(args.get_int("threads", 0, 256, 0, threads));
  o.finest_resolution = static_cast<uint32_t>(finest);
  o.fine_resolution = static_cast<uint32_t>(fine);
  o.coarse_resolution = static_cast<uint32_t>(coarse);
  o.kmeans.clusters = static_cast<uint32_t>(clusters);
  o.kmeans.iterations = static_cast<uint32_t>(kiters);
  o.kmeans.seed = static_cast<uint64_t>(seed);
  o.iterations = static_cast<uint32_t>(iterations);
  EXG_RETURN_IF_ERROR(args.get_uint_list("keep-clusters", o.kmeans.clusters, o.keep_clusters));
  EXG_RETURN_IF_ERROR(args.get_uint_list("drop-clusters", o.kmeans.clusters, o.drop_clusters));
  EXG_RETURN_IF_ERROR(read_text_option(args, "credit", "credit-file", o.credit));
  EXG_RETURN_IF_ERROR(read_text_option(args, "licence", "licence-file", o.licence));
  return Status();
}

}  // namespace

int cmd_bake(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv,
                         {"out", "center", "size", "yaw", "up", "finest", "fine", "coarse", "opacity-threshold",
                          "clusters", "kmeans-iterations", "seed", "keep-clusters", "drop-clusters", "iterations",
                          "threads", "credit", "credit-file", "licence", "licence-file"},
                         {"quality"});
  if (!st.ok()) return fail("bake", st.message());
  if (args.positional().size() != 1) return fail("bake", "expected one EXEMPLAR argument");
  if (!args.has("out")) return fail("bake", "missing --out NAME.exgb");
  BakeOptions options;
  long threads = 0;
  st = parse_bake_options(args, options, threads);
  if (!st.ok()) return fail("bake", st.message());
  const std::string& path = args.positional()[0];
  const size_t slash = path.find_last_of('/');
  options.source_name = slash == std::string::npos ? path : path.substr(slash + 1);

  const auto t0 = std::chrono::steady_clock::now();
  GaussianScene scene;
  st = io::read_scene_file(path, scene);
  if (!st.ok()) return fail("bake", st.message());
  std::printf("[1/3] loaded %zu Gaussians from %s\n", scene.size(), path.c_str());
  std::fflush(stdout);

  ThreadPool pool(static_cast<int>(threads));
  BakeResult result;
  st = bake_exemplar(scene, options, pool.parallel(), result);
  if (!st.ok()) return fail("bake", path + ": " + st.message());
  const BakeReport& r = result.report;
  std::printf("[2/3] baked: %zu selected Gaussians, %zu in the bank; voxels", r.selected_gaussians, r.bank_gaussians);
  for (const auto& l : r.voxels) std::printf(" %u^3:%zu", l.first, l.second);
  std::printf("\n");
  for (size_t c = 0; c < r.cluster_sizes.size(); ++c)
    std::printf("  cluster %zu: %llu Gaussians\n", c, static_cast<unsigned long long>(r.cluster_sizes[c]));

  const std::vector<uint8_t> bytes = serialize_bundle(result.contents);
  const std::string out = args.get("out");
  st = write_file_atomic(out, bytes.data(), bytes.size());
  if (!st.ok()) return fail("bake", st.message());
  const double total = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[3/3] wrote %s\n", out.c_str());
  if (args.has("quality")) {
    // De-quantised bank (through the runtime loader) against the unquantised selection.
    Bundle bundle;
    st = Bundle::load_memory(bytes.data(), bytes.size(), out, BundleLoadOptions(), bundle);
    if (!st.ok()) return fail("bake", st.message());
    GaussianScene decoded;
    decode_bank(bundle, decoded);
    std::vector<double> psnr;
    st = bank_psnr_per_view(decoded, result.bank_reference, 640, 360, pool.parallel(), psnr);
    if (!st.ok()) return fail("bake", st.message());
    double worst = 99;
    for (size_t v = 0; v < psnr.size(); ++v) {
      std::printf("bank_psnr_view_%zu: %.2f\n", v, psnr[v]);
      worst = std::min(worst, psnr[v]);
    }
    std::printf("bank_psnr_min: %.2f (640x360, RGB8, dB)\n", worst);
  }
  std::printf("bundle_bytes: %zu\n", bytes.size());
  std::printf("bank_gaussians: %zu\n", r.bank_gaussians);
  std::printf("bytes_per_splat: %.2f\n", static_cast<double>(bytes.size()) / static_cast<double>(std::max<size_t>(1, r.bank_gaussians)));
  std::printf("trained: no (iterations 0)\n");
  std::printf("bake_ms: %.1f (features %.1f, kmeans %.1f, voxelize %.1f, bank %.1f; total with load and write %.1f)\n",
              r.total_ms, r.features_ms, r.kmeans_ms, r.voxelize_ms, r.bank_ms, total);
  std::printf("wrote: %s\n", out.c_str());
  return 0;
}

}  // namespace exg::cli
