#include <chrono>
#include <cstdio>
#include <vector>

#include <atomic>
#include <csignal>

#include "bake/bake.h"
#include "bake/bake_train.h"
#include "image/plot.h"
#include "image/png.h"
#include "cli/selection_args.h"
#include "select/cluster_preview.h"
#include "bake/bank_quality.h"
#include "bundle/bank_decode.h"
#include "cli/args.h"
#include "cli/commands.h"
#include "io/scene_io.h"
#include "util/file.h"
#include "util/thread_pool.h"
#include "train/weight_init.h"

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

std::atomic<bool> g_stop{false};
extern "C" void on_interrupt(int) { g_stop.store(true); }

struct TrainChoice {
  gca::TrainOptions options;
  gca::UNetConfig network;
  bool train = true;
};

Status parse_train_options(const Args& args, const std::string& out, TrainChoice& t) {
  EXG_RETURN_IF_ERROR(training_preset(args.get("preset", "default"), t.options));
  long iterations, batch, seed, width, levels, blocks;
  EXG_RETURN_IF_ERROR(args.get_int("iterations", 0, 10000000, static_cast<long>(t.options.iterations), iterations));
  EXG_RETURN_IF_ERROR(args.get_int("batch", 1, 256, static_cast<long>(t.options.batch), batch));
  EXG_RETURN_IF_ERROR(args.get_int("train-seed", 0, 2147483647L, 1, seed));
  EXG_RETURN_IF_ERROR(args.get_int("width", 1, 256, 16, width));
  EXG_RETURN_IF_ERROR(args.get_int("levels", 1, 4, 2, levels));
  EXG_RETURN_IF_ERROR(args.get_int("blocks", 0, 8, 1, blocks));
  std::vector<float> lr;
  EXG_RETURN_IF_ERROR(args.get_floats("lr", 1, lr));
  if (!lr.empty()) t.options.learning_rate = lr[0];
  t.options.iterations = static_cast<uint32_t>(iterations);
  t.options.batch = static_cast<uint32_t>(batch);
  t.options.buffer = std::max(t.options.buffer, t.options.batch);
  t.options.seed = static_cast<uint64_t>(seed);
  t.options.checkpoint_path = args.get("checkpoint", out + ".ckpt");
  t.options.resume = args.has("resume");
  t.options.loss_log_path = args.get("loss-log", out + ".loss.csv");
  t.network.width = static_cast<uint32_t>(width);
  t.network.levels = static_cast<uint32_t>(levels);
  t.network.blocks = static_cast<uint32_t>(blocks);
  t.train = iterations > 0;
  return t.network.validate();
}

std::string clock_text(double seconds) {
  const long s = static_cast<long>(seconds + 0.5);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  return buf;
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
  EXG_RETURN_IF_ERROR(args.get_floats("height-m", 1, v));
  if (!v.empty()) o.height_m = v[0];
  EXG_RETURN_IF_ERROR(args.get_floats("metres-per-unit", 1, v));
  if (!v.empty()) o.metres_per_unit = v[0];
  long finest, fine, coarse;
  EXG_RETURN_IF_ERROR(args.get_int("finest", 1, 1024, 128, finest));
  EXG_RETURN_IF_ERROR(args.get_int("fine", 1, 1024, 64, fine));
  EXG_RETURN_IF_ERROR(args.get_int("coarse", 1, 1024, 16, coarse));
  EXG_RETURN_IF_ERROR(args.get_int("threads", 0, 256, 0, threads));
  o.finest_resolution = static_cast<uint32_t>(finest);
  o.fine_resolution = static_cast<uint32_t>(fine);
  o.coarse_resolution = static_cast<uint32_t>(coarse);
  return selection_from_args(args, "kmeans-iterations", o.selection);
}

Status parse_text_options(const Args& args, BakeOptions& o) {
  EXG_RETURN_IF_ERROR(read_text_option(args, "credit", "credit-file", o.credit));
  EXG_RETURN_IF_ERROR(read_text_option(args, "licence", "licence-file", o.licence));
  return Status();
}

}  // namespace

int cmd_bake(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv,
                         {"out", "center", "size", "yaw", "up", "finest", "fine", "coarse", "opacity-threshold",
                          "height-m", "metres-per-unit", "clusters", "kmeans-iterations", "seed", "keep-clusters", "drop-clusters", "selection", "smooth-radius", "iterations",
                          "threads", "credit", "credit-file", "licence", "licence-file", "preset", "batch", "lr",
                          "train-seed", "width", "levels", "blocks", "checkpoint", "loss-log", "loss-plot", "preview"},
                         {"quality", "resume"});
  if (!st.ok()) return fail("bake", st.message());
  if (args.positional().size() != 1) return fail("bake", "expected one EXEMPLAR argument");
  if (!args.has("out")) return fail("bake", "missing --out NAME.exgb");
  BakeOptions options;
  long threads = 0;
  st = parse_bake_options(args, options, threads);
  if (st.ok()) st = parse_text_options(args, options);
  if (!st.ok()) return fail("bake", st.message());
  TrainChoice training;
  st = parse_train_options(args, args.get("out"), training);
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

  const std::string out = args.get("out");
  if (args.has("preview")) {
    std::vector<uint8_t> rgb;
    st = render_cluster_preview(scene, result.cluster_of, static_cast<uint32_t>(r.cluster_sizes.size()), 0, 1280, 720,
                                pool.parallel(), rgb);
    if (st.ok()) st = write_png(args.get("preview"), 1280, 720, 3, rgb.data());
    if (!st.ok()) return fail("bake", st.message());
    std::printf("cluster preview: %s\n", args.get("preview").c_str());
  }
  if (training.train) {
    const gca::TrainOptions& to = training.options;
    st = gca::check_trainable(fine_voxels_of(result.contents), to);
    if (!st.ok()) return fail("bake", path + ": " + st.message());
    gca::Weights weights = gca::declare_weights(training.network);
    gca::initialize_weights(weights, to.seed);
    std::printf("training: %s, %zu parameters, %u iterations, batch %u, lr %g (Ctrl-C writes %s; --resume continues)\n",
                training.network.describe().c_str(), weights.parameter_count(), to.iterations, to.batch,
                static_cast<double>(to.learning_rate), to.checkpoint_path.c_str());
    std::fflush(stdout);
    gca::TrainOptions run = to;
    run.stop = &g_stop;
    std::signal(SIGINT, on_interrupt);
    auto last = std::chrono::steady_clock::now();
    gca::TrainReport report;
    st = train_into_bundle(result.contents, weights, run, pool.parallel(), report, [&](const gca::TrainProgress& p) {
      const auto now = std::chrono::steady_clock::now();
      if (p.iteration != p.iterations && p.iteration > 1 && now - last < std::chrono::seconds(2)) return;
      last = now;
      std::printf("iteration %u/%u  kl %.4f  feature %.4f  grad %.3f  %.2f it/s  %s left\n", p.iteration, p.iterations,
                  p.kl, p.feature, p.grad_norm, p.iterations_per_second, clock_text(p.seconds_left).c_str());
      std::fflush(stdout);
    });
    std::signal(SIGINT, SIG_DFL);
    const std::string plot = args.get("loss-plot", out + ".loss.png");
    if (!report.kl.empty()) {
      std::vector<float> total(report.kl.size());
      for (size_t i = 0; i < total.size(); ++i) total[i] = report.kl[i] + report.feature[i];
      const uint32_t window = static_cast<uint32_t>(std::max<size_t>(1, total.size() / 50));
      (void)write_line_plot(plot, {{total, {20, 20, 20}, window, {}}, {report.kl, {200, 60, 40}, window, {}},
                                   {report.feature, {40, 90, 200}, window, {}}}, 800, 400);
    }
    if (!st.ok()) return fail("bake", st.message());
    std::printf("trained: %u iterations in %s; validation loss %.4f -> %.4f; loss log %s, curve %s\n",
                report.iterations_done, clock_text(report.seconds).c_str(), report.validation_before,
                report.validation_after, to.loss_log_path.c_str(), plot.c_str());
    std::printf("iteration_ms: input %.1f, forward %.1f, loss+rollout %.1f, backward %.1f, optimizer %.1f\n",
                report.input_ms, report.forward_ms, report.loss_ms, report.backward_ms, report.optimizer_ms);
  }
  const std::vector<uint8_t> bytes = serialize_bundle(result.contents);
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
  if (!training.train) std::printf("trained: no (iterations 0: generation from this bundle is refused)\n");
  std::printf("bake_ms: %.1f (features %.1f, kmeans %.1f, voxelize %.1f, bank %.1f; total with load and write %.1f)\n",
              r.total_ms, r.features_ms, r.kmeans_ms, r.voxelize_ms, r.bank_ms, total);
  std::printf("wrote: %s\n", out.c_str());
  return 0;
}

}  // namespace exg::cli
