// `excellgen select`: k-means over the per-Gaussian 8-d features, a preview PNG
// coloured by cluster (and optionally a contact sheet of every cluster alone), and
// one summary line per cluster, so a user can decide which clusters to keep. The
// clustering is cluster_gaussians(), the baker's, so with the same --clusters,
// --iterations, --seed and --opacity-threshold the numbers match `bake`'s.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "image/png.h"
#include "io/scene_io.h"
#include "render/orbit_views.h"
#include "select/cluster_preview.h"
#include "select/kmeans.h"
#include "util/thread_pool.h"
#include "voxelize/features.h"

namespace exg::cli {

namespace {

struct SelectOptions {
  KMeansOptions kmeans;
  long width = 1280, height = 720, view = 0, threads = 0;
  float opacity_threshold = 0.1f;
  std::string preview, sheet;
};

// Ranges as `bake` accepts them (its --kmeans-iterations is --iterations here).
Status parse_options(const Args& args, SelectOptions& o) {
  long clusters, iterations, seed;
  for (const Status& s :
       {args.get_int("clusters", 1, 64, 10, clusters), args.get_int("iterations", 0, 1000, 10, iterations),
        args.get_int("seed", 0, 2147483647L, 1, seed), args.get_int("threads", 0, 256, 0, o.threads),
        args.get_int("width", 1, 16384, 1280, o.width), args.get_int("height", 1, 16384, 720, o.height),
        args.get_int("view", 0, kOrbitViewCount - 1, 0, o.view)})
    EXG_RETURN_IF_ERROR(s);
  o.kmeans.clusters = static_cast<uint32_t>(clusters);
  o.kmeans.iterations = static_cast<uint32_t>(iterations);
  o.kmeans.seed = static_cast<uint64_t>(seed);
  std::vector<float> threshold;
  EXG_RETURN_IF_ERROR(args.get_floats("opacity-threshold", 1, threshold));
  if (!threshold.empty()) o.opacity_threshold = threshold[0];
  if (!(o.opacity_threshold >= 0.0f && o.opacity_threshold < 1.0f))
    return Status(StatusCode::invalid_argument, "option --opacity-threshold must be in [0, 1)");
  o.preview = args.get("preview");
  o.sheet = args.get("sheet");
  return Status();
}

// One line per cluster: size (over all Gaussians), share, palette colour and the
// mean displayed DC colour (0.5 + C0 * f_dc, clamped to [0, 1] as a PNG shows it).
void print_clusters(const GaussianScene& scene, const std::vector<uint32_t>& cluster_of, uint32_t k) {
  const size_t stride = 3 * static_cast<size_t>(scene.sh_coeffs());
  std::vector<double> rgb(3 * static_cast<size_t>(k), 0.0);
  std::vector<uint64_t> sizes(k, 0);
  for (size_t i = 0; i < scene.size(); ++i) {
    ++sizes[cluster_of[i]];
    for (size_t c = 0; c < 3; ++c) {
      const double v = 0.5 + static_cast<double>(kShC0) * static_cast<double>(scene.sh[i * stride + c]);
      rgb[3 * cluster_of[i] + c] += v < 0 ? 0 : (v > 1 ? 1 : v);
    }
  }
  std::printf("clusters: %u\n", k);
  for (uint32_t c = 0; c < k; ++c) {
    const double n = static_cast<double>(sizes[c]);
    const double share = scene.size() ? 100.0 * n / static_cast<double>(scene.size()) : 0.0;
    const double div = n > 0 ? n : 1.0;
    const uint8_t* col = cluster_colour(c);
    std::printf("cluster %u: gaussians %llu (%.1f%%), colour #%02X%02X%02X, mean_rgb %.3f,%.3f,%.3f\n", c,
                static_cast<unsigned long long>(sizes[c]), share, col[0], col[1], col[2], rgb[3 * c] / div,
                rgb[3 * c + 1] / div, rgb[3 * c + 2] / div);
  }
}

// The contact sheet, with tiles half the preview's size.
Status write_sheet(const GaussianScene& scene, const std::vector<uint32_t>& cluster_of, uint32_t k,
                   const SelectOptions& o, const Parallel& par) {
  ClusterSheet sheet;
  const int tw = static_cast<int>(o.width > 1 ? o.width / 2 : 1);
  const int th = static_cast<int>(o.height > 1 ? o.height / 2 : 1);
  EXG_RETURN_IF_ERROR(render_cluster_sheet(scene, cluster_of, k, static_cast<int>(o.view), tw, th, par, sheet));
  return write_png(o.sheet, sheet.width, sheet.height, 3, sheet.rgb.data());
}

}  // namespace

int cmd_select(int argc, char** argv) {
  Args args;
  Status st = args.parse(
      argc, argv,
      {"preview", "clusters", "iterations", "seed", "threads", "width", "height", "view", "sheet", "opacity-threshold"},
      {});
  if (!st.ok()) return fail("select", st.message());
  if (args.positional().size() != 1) return fail("select", "expected one EXEMPLAR argument");
  if (!args.has("preview")) return fail("select", "missing --preview OUT.png");
  SelectOptions o;
  st = parse_options(args, o);
  if (!st.ok()) return fail("select", st.message());

  const auto t0 = std::chrono::steady_clock::now();
  GaussianScene scene;
  st = io::read_scene_file(args.positional()[0], scene);
  if (!st.ok()) return fail("select", st.message());
  ThreadPool pool(static_cast<int>(o.threads));
  const Parallel par = pool.parallel();
  std::vector<float> features;
  st = compute_gaussian_features(scene, o.opacity_threshold, par, features);
  if (!st.ok()) return fail("select", st.message());
  const auto t1 = std::chrono::steady_clock::now();
  KMeansResult km;
  std::vector<uint32_t> cluster_of;
  st = cluster_gaussians(scene, features, o.opacity_threshold, o.kmeans, par, km, cluster_of);
  if (!st.ok()) return fail("select", args.positional()[0] + ": " + st.message());
  const auto t2 = std::chrono::steady_clock::now();

  std::vector<uint8_t> rgb;
  st = render_cluster_preview(scene, cluster_of, km.clusters, static_cast<int>(o.view), static_cast<int>(o.width),
                              static_cast<int>(o.height), par, rgb);
  if (st.ok()) st = write_png(o.preview, static_cast<int>(o.width), static_cast<int>(o.height), 3, rgb.data());
  if (st.ok() && !o.sheet.empty()) st = write_sheet(scene, cluster_of, km.clusters, o, par);
  if (!st.ok()) return fail("select", st.message());

  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::printf("splats: %zu\n", scene.size());
  std::printf("features_ms: %.1f (load + features, %d threads)\n", ms(t0, t1), pool.threads());
  std::printf("kmeans_ms: %.1f (fit on %zu opaque Gaussians, %u iterations run, seed %llu, inertia %.6g)\n", ms(t1, t2),
              km.assignment.size(), km.iterations_run, static_cast<unsigned long long>(o.kmeans.seed), km.inertia);
  print_clusters(scene, cluster_of, km.clusters);
  std::printf("wrote: %s\n", o.preview.c_str());
  if (!o.sheet.empty()) std::printf("wrote: %s\n", o.sheet.c_str());
  return 0;
}

}  // namespace exg::cli
