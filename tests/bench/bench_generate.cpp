// Generation time against exemplar size: subsets of the shared plant and denser
// "bushes" of several rotated, shifted copies of it (up to about 30k fine
// voxels), each baked and trained with the tiny preset (GCA and assembly time
// hardly depend on the network's quality; the exact search's does: it prunes
// better the closer generated patches are to exemplar ones), then generated conditioned on its own coarse
// voxels (2 threads), exact and fast search; then the quick start's trained
// plant bundle. Prints a table, plots a PNG.
//   build/bin/bench_generate [OUT.png [BUNDLE [trained]]]   (default out/bench_generate.png, out/plant.exgb;
//   trained: only the trained bundle's row, the median of 5 runs)
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "bake/bake.h"
#include "generate/assemble/transform_scene.h"
#include "bake/bake_train.h"
#include "generate/gca/bundle_weights.h"
#include "generate/scene_generator.h"
#include "image/plot.h"
#include "io/scene_io.h"
#include "util/thread_pool.h"
#include "train/weight_init.h"

using namespace exg;

namespace {

// Gaussians with index % keep_of < keep (a thinner plant).
GaussianScene subset(const GaussianScene& s, size_t keep, size_t of) {
  GaussianScene out = s;
  size_t n = 0;
  const size_t K = static_cast<size_t>(s.sh_coeffs()) * 3;
  for (size_t i = 0; i < s.size(); ++i) {
    if (i % of >= keep) continue;
    std::copy_n(&s.positions[3 * i], 3, &out.positions[3 * n]);
    std::copy_n(&s.log_scales[3 * i], 3, &out.log_scales[3 * n]);
    std::copy_n(&s.rotations[4 * i], 4, &out.rotations[4 * n]);
    out.opacity_logits[n] = s.opacity_logits[i];
    std::copy_n(&s.sh[K * i], K, &out.sh[K * n]);
    ++n;
  }
  out.resize(n);
  return out;
}

// `copies` copies of the plant turned about its up axis (-y) and shifted a little.
GaussianScene bush(const GaussianScene& s, int copies) {
  GaussianScene out = s;
  out.resize(0);
  const float up[3] = {0, -1, 0};
  float c[3] = {0, 0, 0};
  for (size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) c[a] += s.positions[3 * i + a] / static_cast<float>(s.size());
  for (int k = 0; k < copies; ++k) {
    GaussianScene part = s;
    Similarity xf;
    xf.R = axis_angle(up, 6.2831853f * static_cast<float>(k) / static_cast<float>(copies));
    float rc[3];
    mul_vec(xf.R, c, rc);
    for (int a = 0; a < 3; ++a) xf.t[a] = c[a] - rc[a];
    xf.t[0] += 0.05f * static_cast<float>(k % 2);
    xf.t[2] += 0.05f * static_cast<float>(k / 2 % 2);
    transform_scene(xf, part);
    const size_t n0 = out.size();
    out.resize(n0 + part.size());
    std::copy(part.positions.begin(), part.positions.end(), out.positions.begin() + static_cast<long>(3 * n0));
    std::copy(part.log_scales.begin(), part.log_scales.end(), out.log_scales.begin() + static_cast<long>(3 * n0));
    std::copy(part.rotations.begin(), part.rotations.end(), out.rotations.begin() + static_cast<long>(4 * n0));
    std::copy(part.opacity_logits.begin(), part.opacity_logits.end(), out.opacity_logits.begin() + static_cast<long>(n0));
    std::copy(part.sh.begin(), part.sh.end(), out.sh.begin() + static_cast<long>(part.sh.size() / part.size() * n0));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string png = argc > 1 ? argv[1] : "out/bench_generate.png";
  const std::string trained_path = argc > 2 ? argv[2] : "out/plant.exgb";
  GaussianScene plant;
  Status st = io::read_scene_file(std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat", plant);
  if (!st.ok()) {
    std::fprintf(stderr, "bench_generate: %s\n", st.message().c_str());
    return 1;
  }
  ThreadPool pool(2);
  struct Variant { std::string name; GaussianScene scene; };
  std::vector<Variant> variants;
  variants.push_back({"plant 1/4", subset(plant, 1, 4)});
  variants.push_back({"plant 1/2", subset(plant, 1, 2)});
  variants.push_back({"plant", plant});
  variants.push_back({"bush x3", bush(plant, 3)});
  variants.push_back({"bush x6", bush(plant, 6)});
  std::printf("| exemplar | fine voxels | gca voxels | gca ms | patch ms exact | patch ms fast | assemble ms | total exact | total fast | splats |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  PlotSeries total_exact{{}, {200, 60, 40}, 1, {}}, total_fast{{}, {40, 90, 200}, 1, {}}, gca_series{{}, {60, 160, 60}, 1, {}};
  // Generates from a loaded bundle (exact, then fast) and prints its row.
  auto measure = [&](const std::string& name, const Bundle& bundle, bool plot) -> Status {
    PreparedExemplar ex;
    EXG_RETURN_IF_ERROR(ex.prepare(bundle, pool.parallel()));
    VoxelSet cond;
    EXG_RETURN_IF_ERROR(gca::exemplar_level(bundle, ex.coarse_resolution(), cond));
    // The trained row (not plotted) is short: the run with the median total of 5.
    const int runs = plot ? 1 : 5;
    SceneGenerateStats se, sf;
    GaussianScene out;
    for (patch::SearchMode mode : {patch::SearchMode::exact, patch::SearchMode::fast}) {
      std::vector<SceneGenerateStats> all(static_cast<size_t>(runs));
      GenerationConfig p;
      p.search = mode;
      for (SceneGenerateStats& s : all) EXG_RETURN_IF_ERROR(generate_scene(ex, cond, p, pool.parallel(), out, &s));
      std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return a.total_ms < b.total_ms; });
      (mode == patch::SearchMode::exact ? se : sf) = all[all.size() / 2];
    }
    const size_t fine = ex.patches().voxels().size();
    std::printf("| %s | %zu | %u | %.0f | %.0f | %.0f | %.1f | %.0f | %.0f | %zu |\n", name.c_str(), fine, se.gca_voxels,
                se.gca_ms, se.patch_ms, sf.patch_ms, se.assemble_ms, se.total_ms, sf.total_ms, se.splats);
    std::fflush(stdout);
    if (!plot) return Status();
    for (PlotSeries* s : {&total_exact, &total_fast, &gca_series}) s->xs.push_back(static_cast<float>(fine));
    total_exact.values.push_back(static_cast<float>(se.total_ms));
    total_fast.values.push_back(static_cast<float>(sf.total_ms));
    gca_series.values.push_back(static_cast<float>(se.gca_ms));
    return Status();
  };
  // `trained` as the third argument: only the trained bundle's row.
  if (argc > 3 && std::string(argv[3]) == "trained") variants.clear();
  for (Variant& v : variants) {
    BakeOptions o;
    o.source_name = v.name;
    BakeResult r;
    st = bake_exemplar(v.scene, o, pool.parallel(), r);
    gca::TrainOptions to;
    if (st.ok()) st = training_preset("tiny", to);
    gca::Weights w = gca::declare_weights(gca::UNetConfig());
    gca::initialize_weights(w, 1);
    gca::TrainReport report;
    if (st.ok()) st = train_into_bundle(r.contents, w, to, pool.parallel(), report);
    const std::vector<uint8_t> bytes = serialize_bundle(r.contents);
    Bundle bundle;
    if (st.ok()) st = Bundle::load_memory(bytes.data(), bytes.size(), v.name, BundleLoadOptions(), bundle);
    if (st.ok()) st = measure(v.name + " (tiny preset)", bundle, true);
    if (!st.ok()) {
      std::fprintf(stderr, "bench_generate: %s: %s\n", v.name.c_str(), st.message().c_str());
      return 1;
    }
  }
  // The quick start's bundle, trained with the default preset: a network that
  // imitates the exemplar well gives the exact search much tighter bounds than
  // the tiny preset's, so this row is the one to read for the plant.
  Bundle trained;
  if (Bundle::load_file(trained_path, BundleLoadOptions(), trained).ok()) {
    st = measure("plant (default preset, " + trained_path + ")", trained, false);  // table only: the plot is one network
    if (!st.ok()) {
      std::fprintf(stderr, "bench_generate: %s: %s\n", trained_path.c_str(), st.message().c_str());
      return 1;
    }
  } else {
    std::printf("(no %s: run the quick start for the trained plant's row)\n", trained_path.c_str());
  }
  if (variants.empty()) return 0;
  st = write_line_plot(png, {total_exact, total_fast, gca_series}, 640, 360);
  if (!st.ok()) {
    std::fprintf(stderr, "bench_generate: %s\n", st.message().c_str());
    return 1;
  }
  std::printf("plot: %s (x: exemplar fine voxels; y: ms, log; red total exact, blue total fast, green GCA; tiny-preset rows)\n", png.c_str());
  return 0;
}
