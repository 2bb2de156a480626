// `excellgen select`: the selection a bake makes (select/selection.h: features,
// k-means, the steps of --selection FILE or of --keep/--drop-clusters), shown as a
// preview PNG coloured by cluster (and optionally a contact sheet of every
// cluster alone, labelled with its id and size), one summary line per cluster and
// per step, and optionally the selected Gaussians written unchanged as a scene
// (--out selected.ply) and the selection as a file (--save-selection S.json).
// With the same options the numbers match `bake`'s.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/args.h"
#include "cli/commands.h"
#include "image/png.h"
#include "io/scene_io.h"
#include "reference/raster/orbit_views.h"
#include "select/cluster_preview.h"
#include "cli/selection_args.h"
#include "select/selection.h"
#include "util/file.h"
#include "util/thread_pool.h"

namespace exg::cli {

namespace {

struct SelectOptions {
  SelectionSpec spec;
  long width = 1280, height = 720, view = 0, threads = 0;
  float opacity_threshold = 0.1f;
  std::string preview, sheet, out, save;
};

// Ranges as `bake` accepts them (its --kmeans-iterations is --iterations here).
Status parse_options(const Args& args, SelectOptions& o) {
  for (const Status& s :
       {args.get_int("threads", 0, 256, 0, o.threads), args.get_int("width", 1, 16384, 1280, o.width),
        args.get_int("height", 1, 16384, 720, o.height), args.get_int("view", 0, kOrbitViewCount - 1, 0, o.view)})
    EXG_RETURN_IF_ERROR(s);
  EXG_RETURN_IF_ERROR(selection_from_args(args, "iterations", o.spec));
  std::vector<float> threshold;
  EXG_RETURN_IF_ERROR(args.get_floats("opacity-threshold", 1, threshold));
  if (!threshold.empty()) o.opacity_threshold = threshold[0];
  if (!(o.opacity_threshold >= 0.0f && o.opacity_threshold < 1.0f))
    return Status(StatusCode::invalid_argument, "option --opacity-threshold must be in [0, 1)");
  o.preview = args.get("preview");
  o.sheet = args.get("sheet");
  o.out = args.get("out");
  o.save = args.get("save-selection");
  return Status();
}

// One line per step: what it does and how many Gaussians it flipped.
void print_steps(const SelectionSpec& spec, const std::vector<size_t>& changed) {
  for (size_t k = 0; k < spec.steps.size(); ++k) {
    const SelectionStep& s = spec.steps[k];
    std::string what;
    if (s.by_clusters) {
      what = "clusters";
      for (uint32_t c : s.clusters) what += " " + std::to_string(c);
    } else {
      what = region_kind_name(s.region.kind);
    }
    std::printf("step %zu: %s %s: %zu Gaussians changed\n", k, selection_op_name(s.op), what.c_str(), changed[k]);
  }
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
  Status st = args.parse(argc, argv,
                         {"preview", "clusters", "iterations", "seed", "threads", "width", "height", "view", "sheet",
                          "opacity-threshold", "selection", "smooth-radius", "keep-clusters", "drop-clusters", "out",
                          "save-selection"},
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
  const auto t1 = std::chrono::steady_clock::now();
  SelectionResult sel;
  st = run_selection(scene, o.spec, o.opacity_threshold, par, sel);
  if (!st.ok()) return fail("select", args.positional()[0] + ": " + st.message());
  const KMeansResult& km = sel.model;

  std::vector<uint8_t> rgb;
  st = render_cluster_preview(scene, sel.cluster_of, km.clusters, static_cast<int>(o.view), static_cast<int>(o.width),
                              static_cast<int>(o.height), par, rgb);
  if (st.ok()) st = write_png(o.preview, static_cast<int>(o.width), static_cast<int>(o.height), 3, rgb.data());
  if (st.ok() && !o.sheet.empty()) st = write_sheet(scene, sel.cluster_of, km.clusters, o, par);
  size_t kept = 0;
  for (uint8_t s : sel.selected) kept += s;
  if (st.ok() && !o.out.empty()) st = io::write_ply_file(selected_subset(scene, sel.selected), o.out);
  if (st.ok() && !o.save.empty()) {
    const std::string text = selection_spec_json(o.spec);
    st = write_file_atomic(o.save, text.data(), text.size());
  }
  if (!st.ok()) return fail("select", st.message());

  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::printf("splats: %zu\n", scene.size());
  std::printf("load_ms: %.1f\n", ms(t0, t1));
  std::printf("features_ms: %.1f (%s, %d threads)\n", sel.features_ms, sel.features_version.c_str(), pool.threads());
  std::printf("kmeans_ms: %.1f (fit on %zu opaque Gaussians, %u iterations run, seed %llu, inertia %.6g)\n",
              sel.kmeans_ms, km.assignment.size(), km.iterations_run,
              static_cast<unsigned long long>(o.spec.clustering.seed), km.inertia);
  print_clusters(scene, sel.cluster_of, km.clusters);
  print_steps(o.spec, sel.changed);
  std::printf("selected: %zu of %zu Gaussians (%.1f%%)\n", kept, scene.size(),
              scene.size() ? 100.0 * static_cast<double>(kept) / static_cast<double>(scene.size()) : 0.0);
  std::printf("wrote: %s\n", o.preview.c_str());
  if (!o.sheet.empty()) std::printf("wrote: %s\n", o.sheet.c_str());
  if (!o.out.empty()) std::printf("wrote: %s (%zu selected Gaussians)\n", o.out.c_str(), kept);
  if (!o.save.empty()) std::printf("wrote: %s\n", o.save.c_str());
  return 0;
}

}  // namespace exg::cli
