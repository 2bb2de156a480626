// Selection (issue 15): features that separate parts, the selection file, and
// the shipped plant foliage selection on the real capture.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <string>

#include "image/pale_pixels.h"
#include "bundle/bank_decode.h"
#include "bundle/bundle.h"
#include "io/scene_io.h"
#include "select/selection.h"
#include "select/selection_features.h"
#include "select/selection_spec.h"
#include "support/plant_fixture.h"
#include "support/run_cli.h"
#include "support/trained_bundle.h"

using namespace exg;

namespace {

// Gaussians on the cells of a lattice, one per point, with a DC colour.
struct SceneBuilder {
  GaussianScene scene;
  std::vector<int> part;  // the constructed part each Gaussian belongs to
  void add(float x, float y, float z, const float rgb[3], int part_id) {
    const size_t i = scene.size();
    scene.resize(i + 1);
    scene.positions[3 * i] = x, scene.positions[3 * i + 1] = y, scene.positions[3 * i + 2] = z;
    for (int a = 0; a < 3; ++a) scene.log_scales[3 * i + a] = std::log(0.004f);
    scene.rotations[4 * i] = 1;
    scene.opacity_logits[i] = 3;
    for (int c = 0; c < 3; ++c) scene.sh[3 * i + c] = (rgb[c] - 0.5f) / kShC0;
    part.push_back(part_id);
  }
};

// Share of each part's Gaussians in that part's majority cluster, minimum over parts.
double purity(const std::vector<uint32_t>& cluster_of, const std::vector<int>& part, int parts, uint32_t clusters) {
  double worst = 1;
  std::vector<uint32_t> majority(parts);
  for (int p = 0; p < parts; ++p) {
    std::vector<size_t> n(clusters, 0);
    size_t total = 0;
    for (size_t i = 0; i < part.size(); ++i)
      if (part[i] == p) ++n[cluster_of[i]], ++total;
    const size_t best = static_cast<size_t>(std::max_element(n.begin(), n.end()) - n.begin());
    majority[p] = static_cast<uint32_t>(best);
    worst = std::min(worst, static_cast<double>(n[best]) / static_cast<double>(total));
  }
  for (int p = 1; p < parts; ++p) CHECK(majority[p] != majority[0]);  // parts land in different clusters
  return worst;
}

SelectionResult select_all(const GaussianScene& s, uint32_t clusters) {
  SelectionSpec spec;
  spec.clustering.clusters = clusters;
  SelectionResult r;
  REQUIRE(run_selection(s, spec, 0.1f, Parallel{}, r).ok());
  return r;
}

Status parse(const std::string& text, SelectionSpec& s) { return parse_selection_spec(text, "sel.json", s); }

}  // namespace

TEST_CASE("selection: sRGB to CIELAB at known colours") {
  const float white[3] = {1, 1, 1}, black[3] = {0, 0, 0}, red[3] = {1, 0, 0}, grey[3] = {0.5f, 0.5f, 0.5f};
  float lab[3];
  srgb_to_lab(white, lab);
  CHECK(lab[0] == doctest::Approx(100).epsilon(1e-3));
  CHECK(std::fabs(lab[1]) < 0.05f);
  CHECK(std::fabs(lab[2]) < 0.05f);
  srgb_to_lab(black, lab);
  CHECK(std::fabs(lab[0]) < 1e-3f);
  srgb_to_lab(red, lab);  // the standard figures for sRGB red
  CHECK(lab[0] == doctest::Approx(53.24).epsilon(2e-3));
  CHECK(lab[1] == doctest::Approx(80.09).epsilon(2e-3));
  CHECK(lab[2] == doctest::Approx(67.20).epsilon(2e-3));
  srgb_to_lab(grey, lab);
  CHECK(lab[0] == doctest::Approx(53.39).epsilon(2e-3));
}

TEST_CASE("selection: two colours touching on one surface split by colour") {
  // One flat sheet, green on the left half, white on the right: same geometry,
  // so only colour (and its smoothing) can separate them.
  SceneBuilder b;
  const float green[3] = {0.35f, 0.55f, 0.2f}, white[3] = {0.85f, 0.83f, 0.8f};
  for (int x = 0; x < 80; ++x)
    for (int z = 0; z < 40; ++z) b.add(0.01f * static_cast<float>(x), 0, 0.01f * static_cast<float>(z), x < 40 ? green : white, x < 40 ? 0 : 1);
  const SelectionResult r = select_all(b.scene, 2);
  CHECK(purity(r.cluster_of, b.part, 2, 2) >= 0.95);
}

// A vertical stem standing on a horizontal plate (the plate's parts on every
// other cell of the 128^3 grid, the stem on every cell), colours from `colour`.
template <class Colour>
SceneBuilder stem_on_plate(Colour colour) {
  SceneBuilder b;
  for (int x = 0; x < 30; ++x)
    for (int z = 0; z < 30; ++z) {
      float rgb[3];
      colour(x + 30 * z, rgb);
      b.add(0.01f * static_cast<float>(x), 0, 0.01f * static_cast<float>(z), rgb, 0);
    }
  for (int y = 1; y < 400; ++y) {
    float rgb[3];
    colour(y, rgb);
    b.add(0.15f, 0.0025f * static_cast<float>(y), 0.15f, rgb, 1);
  }
  return b;
}

TEST_CASE("selection: two shapes of one colour touching split by geometry") {
  const SceneBuilder b = stem_on_plate([](int, float rgb[3]) { rgb[0] = 0.35f, rgb[1] = 0.55f, rgb[2] = 0.2f; });
  const SelectionResult r = select_all(b.scene, 2);
  CHECK(purity(r.cluster_of, b.part, 2, 2) >= 0.9);
}

TEST_CASE("selection: imported semantic channels take the shape term's place") {
  // One sheet of one colour; only two imported channels tell its halves apart.
  SceneBuilder b;
  const float green[3] = {0.35f, 0.55f, 0.2f};
  for (int x = 0; x < 80; ++x)
    for (int z = 0; z < 40; ++z) b.add(0.01f * static_cast<float>(x), 0, 0.01f * static_cast<float>(z), green, x < 40 ? 0 : 1);
  b.scene.feature_names = {"f_feat_0", "f_feat_1"};
  b.scene.features.resize(2 * b.scene.size());
  for (size_t i = 0; i < b.scene.size(); ++i)
    b.scene.features[2 * i] = b.part[i] ? 1.0f : -1.0f, b.scene.features[2 * i + 1] = 0.1f * static_cast<float>(i % 3);
  SelectionFeatures f;
  REQUIRE(compute_selection_features(b.scene, SelectionFeatureOptions{}, Parallel{}, f).ok());
  CHECK(f.version.find("imported") != std::string::npos);
  const SelectionResult r = select_all(b.scene, 2);
  CHECK(purity(r.cluster_of, b.part, 2, 2) >= 0.95);
}

TEST_CASE("selection: each term is standardised to the same total variance") {
  // Independent recomputation over the opaque Gaussians: every channel has mean
  // 0, and colour (3 channels) and shape (4 channels) each have total variance 1.
  const SceneBuilder b = stem_on_plate([](int i, float rgb[3]) {
    rgb[0] = 0.2f + 0.6f * static_cast<float>(i % 7) / 7, rgb[1] = 0.5f, rgb[2] = 0.3f + 0.02f * static_cast<float>(i % 11);
  });
  SelectionFeatures f;
  REQUIRE(compute_selection_features(b.scene, SelectionFeatureOptions{}, Parallel{}, f).ok());
  REQUIRE(f.rows.size() == b.scene.size() * kSelectionDim);
  double mean[kSelectionDim] = {}, var[kSelectionDim] = {};
  const double n = static_cast<double>(b.scene.size());
  for (size_t i = 0; i < b.scene.size(); ++i)
    for (uint32_t c = 0; c < kSelectionDim; ++c) mean[c] += f.rows[i * kSelectionDim + c] / n;
  for (size_t i = 0; i < b.scene.size(); ++i)
    for (uint32_t c = 0; c < kSelectionDim; ++c) var[c] += std::pow(f.rows[i * kSelectionDim + c] - mean[c], 2) / n;
  for (uint32_t c = 0; c < kSelectionDim; ++c) CHECK(std::fabs(mean[c]) < 1e-4);
  CHECK(var[0] + var[1] + var[2] == doctest::Approx(1.0).epsilon(1e-3));
  CHECK(var[3] + var[4] + var[5] + var[6] == doctest::Approx(1.0).epsilon(1e-3));
  SelectionFeatureOptions bad;
  bad.smooth_radius = 9;
  CHECK(compute_selection_features(b.scene, bad, Parallel{}, f).message().find("radius 9") != std::string::npos);
  bad = SelectionFeatureOptions{};
  bad.opacity_threshold = 0.999f;
  CHECK(compute_selection_features(b.scene, bad, Parallel{}, f).code() == StatusCode::invalid_argument);
}

TEST_CASE("selection: region primitives contain what they say, boundaries included") {
  SelectionRegion box;
  box.kind = SelectionRegion::Kind::box;
  box.a[0] = box.a[1] = box.a[2] = -1;
  box.b[0] = box.b[1] = box.b[2] = 1;
  const float in[3] = {1, 0, -1}, out[3] = {1.01f, 0, 0}, origin[3] = {0, 0, 0};
  CHECK(box.contains(in));
  CHECK(!box.contains(out));
  SelectionRegion sphere;
  sphere.kind = SelectionRegion::Kind::sphere;
  sphere.a[0] = 1;
  sphere.radius = 1;
  CHECK(sphere.contains(origin));  // on the surface
  CHECK(!sphere.contains(out) == false);
  const float far[3] = {1, 1.01f, 0};
  CHECK(!sphere.contains(far));
  SelectionRegion half;
  half.kind = SelectionRegion::Kind::half_space;
  half.a[1] = 0.5f;
  half.b[1] = 1;  // y >= 0.5
  const float above[3] = {0, 0.5f, 0}, below[3] = {0, 0.49f, 0};
  CHECK(half.contains(above));
  CHECK(!half.contains(below));
}

TEST_CASE("selection: steps apply in order over clusters and regions") {
  GaussianScene s;
  s.resize(4);
  for (size_t i = 0; i < 4; ++i) s.positions[3 * i] = static_cast<float>(i);  // x = 0, 1, 2, 3
  const std::vector<uint32_t> cluster_of = {0, 1, 0, 1};
  SelectionSpec spec;
  REQUIRE(parse(R"({"excellgen_selection": 1, "clustering": {"clusters": 2}, "steps": [
      {"op": "keep", "clusters": [0]},
      {"op": "add", "sphere": {"center": [3, 0, 0], "radius": 0.5}},
      {"op": "drop", "box": {"min": [1.5, -1, -1], "max": [2.5, 1, 1]}}]})",
                spec)
              .ok());
  std::vector<size_t> changed;
  const std::vector<uint8_t> sel = apply_selection(spec, s, cluster_of, &changed);
  CHECK(sel == std::vector<uint8_t>{1, 0, 0, 1});
  CHECK(changed == std::vector<size_t>{2, 1, 1});
  // start "none" + add half-space
  REQUIRE(parse(R"({"excellgen_selection": 1, "start": "none", "steps": [
      {"op": "add", "half_space": {"point": [2, 0, 0], "normal": [1, 0, 0]}}]})",
                spec)
              .ok());
  CHECK(apply_selection(spec, s, cluster_of) == std::vector<uint8_t>{0, 0, 1, 1});
}

TEST_CASE("selection: a spec round-trips through its JSON") {
  SelectionSpec a;
  REQUIRE(parse(R"({"excellgen_selection": 1, "clustering": {"clusters": 12, "iterations": 5, "seed": 7,
      "smooth_radius": 3}, "start": "all", "steps": [{"op": "drop", "clusters": [11, 2]},
      {"op": "keep", "half_space": {"point": [0, 0.25, 0], "normal": [0, -1, 0]}}]})",
                a)
              .ok());
  SelectionSpec b;
  REQUIRE(parse(selection_spec_json(a), b).ok());
  CHECK(selection_spec_json(a) == selection_spec_json(b));
  CHECK(b.clustering.clusters == 12);
  CHECK(b.clustering.iterations == 5);
  CHECK(b.clustering.seed == 7);
  CHECK(b.features.smooth_radius == 3);
  REQUIRE(b.steps.size() == 2);
  CHECK(b.steps[0].clusters == std::vector<uint32_t>{11, 2});
  CHECK(b.steps[1].region.b[1] == -1.0f);
}

TEST_CASE("selection: bad selection files name what is wrong") {
  const std::pair<const char*, const char*> cases[] = {
      {"{", "not valid JSON"},
      {R"({"steps": []})", "missing 'excellgen_selection'"},
      {R"({"excellgen_selection": 2})", "format version 2"},
      {R"({"excellgen_selection": 1, "colour": 1})", "unknown key 'colour'"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "keep", "clusters": [12]}]})",
       "steps[0]: cluster 12 does not exist (clusters are 0..9)"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "keep", "clusters": [-1]}]})", "non-negative integer"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "cut", "clusters": [1]}]})", "'cut' is not keep, drop or add"},
      {R"({"excellgen_selection": 1, "steps": [{"clusters": [1]}]})", "steps[0]: missing 'op'"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "keep"}]})", "needs exactly one of"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "keep", "clusters": [1], "box": {}}]})", "needs exactly one of"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "drop", "box": {"min": [0, 0, 0]}}]})",
       "steps[0].box: missing 'max'"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "drop", "box": {"min": [0, 2, 0], "max": [1, 1, 1]}}]})",
       "min is above max on axis y"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "drop", "box": {"min": [0, 0], "max": [1, 1, 1]}}]})",
       "steps[0].box.min: expected 3 numbers"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "add", "sphere": {"center": [0, 0, 0], "radius": -1}}]})",
       "steps[0].sphere.radius: must be finite and >= 0"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "add", "half_space": {"point": [0, 0, 0], "normal": [0, 0, 0]}}]})",
       "normal: is zero"},
      {R"({"excellgen_selection": 1, "steps": [{"op": "add", "half_space": {"point": [0, 0, 0], "normal": [0, 1, 0], "d": 1}}]})",
       "unknown key 'd'"},
      {R"({"excellgen_selection": 1, "clustering": {"clusters": 0}})", "clustering.clusters: 0 is outside 1..64"},
      {R"({"excellgen_selection": 1, "clustering": {"smooth_radius": 2.5}})", "expected a non-negative integer"},
      {R"({"excellgen_selection": 1, "start": "some"})", "expected \"all\" or \"none\""},
      {R"([1, 2])", "top level: expected an object"},
  };
  for (const auto& [text, want] : cases) {
    CAPTURE(text);
    SelectionSpec s;
    const Status st = parse(text, s);
    CHECK(st.code() == StatusCode::invalid_argument);
    CHECK(st.message().find("sel.json") != std::string::npos);
    CHECK(st.message().find(want) != std::string::npos);
  }
}

TEST_CASE("selection: the shipped foliage selection keeps the plant's leaves and not its pot") {
  // The capture's own coordinates: +y is down, the pot's base at y = 0.5; above
  // y = 0.05 is all foliage, below y = 0.22 all pot.
  SelectionSpec spec;
  REQUIRE(read_selection_file(std::string(EXG_SOURCE_DIR) + "/sdk/selections/plant_foliage.json", spec).ok());
  ThreadPool pool(2);
  SelectionResult r;
  const GaussianScene& plant = test::plant_scene();
  REQUIRE(run_selection(plant, spec, 0.1f, pool.parallel(), r).ok());
  size_t foliage = 0, foliage_kept = 0, pot = 0, pot_kept = 0;
  for (size_t i = 0; i < plant.size(); ++i) {
    if (!(sigmoid(plant.opacity_logits[i]) > 0.1f)) continue;
    const float y = plant.positions[3 * i + 1];
    if (y < 0.05f) ++foliage, foliage_kept += r.selected[i];
    if (y > 0.22f) ++pot, pot_kept += r.selected[i];
  }
  MESSAGE("foliage kept " << foliage_kept << "/" << foliage << ", pot kept " << pot_kept << "/" << pot);
  CHECK(static_cast<double>(foliage_kept) >= 0.9 * static_cast<double>(foliage));
  CHECK(static_cast<double>(pot_kept) <= 0.03 * static_cast<double>(pot));
  // The clusters alone (the steps before the region) already keep the pot out.
  SelectionSpec clusters_only = spec;
  clusters_only.steps.resize(1);
  REQUIRE(run_selection(plant, clusters_only, 0.1f, pool.parallel(), r).ok());
  pot_kept = 0;
  for (size_t i = 0; i < plant.size(); ++i)
    if (sigmoid(plant.opacity_logits[i]) > 0.1f && plant.positions[3 * i + 1] > 0.22f) pot_kept += r.selected[i];
  CHECK(static_cast<double>(pot_kept) <= 0.03 * static_cast<double>(pot));
}

TEST_CASE("cli: select exports the selected Gaussians unchanged and refuses mixed options") {
  const std::string dir = "/tmp/exg_select_test";
  std::string sel = std::string(EXG_SOURCE_DIR) + "/sdk/selections/plant_foliage.json";
  test::RunResult r = test::run_cli("select " + test::plant_path() + " --preview " + dir + "_p.png --selection " +
                                    sel + " --out " + dir + ".ply --save-selection " + dir + ".json --width 64 --height 36");
  REQUIRE(r.exit_code == 0);
  const size_t at = r.out.find("selected: ");
  REQUIRE(at != std::string::npos);
  const size_t kept = std::stoul(r.out.substr(at + 10));
  GaussianScene out;
  REQUIRE(io::read_scene_file(dir + ".ply", out).ok());
  CHECK(out.size() == kept);
  CHECK(kept > 0);
  CHECK(kept < test::plant_scene().size());
  // Gaussians unchanged: the first written one is a Gaussian of the capture.
  const GaussianScene& plant = test::plant_scene();
  bool found = false;
  for (size_t i = 0; i < plant.size() && !found; ++i)
    found = plant.positions[3 * i] == out.positions[0] && plant.positions[3 * i + 1] == out.positions[1] &&
            plant.positions[3 * i + 2] == out.positions[2] && plant.opacity_logits[i] == out.opacity_logits[0];
  CHECK(found);
  // The saved selection reads back to the same spec.
  SelectionSpec a, b;
  REQUIRE(read_selection_file(sel, a).ok());
  REQUIRE(read_selection_file(dir + ".json", b).ok());
  CHECK(selection_spec_json(a) == selection_spec_json(b));
  r = test::run_cli("select " + test::plant_path() + " --preview " + dir + "_p.png --selection " + sel + " --clusters 4");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("remove --clusters") != std::string::npos);
  std::ofstream(dir + "_bad.json") << R"({"excellgen_selection": 1, "steps": [{"op": "keep", "clusters": [10]}]})";
  r = test::run_cli("bake " + test::plant_path() + " --out " + dir + ".exgb --iterations 0 --selection " + dir + "_bad.json");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("cluster 10 does not exist") != std::string::npos);
  r = test::run_cli("select " + test::plant_path() + " --preview " + dir + "_p.png --selection /nonexistent.json");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("/nonexistent.json") != std::string::npos);
}

TEST_CASE("selection: pale pixels are the bright unsaturated ones among the foreground") {
  const uint8_t rgb[] = {
      0,   0,   0,    // background
      10,  12,  8,    // background (value 0.047)
      230, 225, 220,  // pale: white
      160, 160, 160,  // pale: light grey (value 0.63)
      120, 120, 120,  // grey but darker than 0.55: not pale
      90,  160, 60,   // green: saturated
      250, 200, 190,  // bright, saturation 0.24: not pale
  };
  const PaleShare s = pale_pixels(rgb, sizeof rgb / 3);
  CHECK(s.foreground == 5);
  CHECK(s.pale == 2);
  CHECK(s.share() == doctest::Approx(0.4));
  CHECK(pale_pixels(rgb, 2).share() == 0.0);  // no foreground: 0, not NaN
}

namespace {

// The bank's opaque Gaussians moved back into the capture's coordinates (the
// bundle's from_canonical), counted by where they sit along the capture's y
// (+y is down: above 0.05 the foliage, below 0.22 the pot).
struct BankHeights {
  size_t opaque = 0, foliage = 0, pot = 0;
};

BankHeights bank_heights(const std::string& bundle_path) {
  Bundle b;
  REQUIRE(Bundle::load_file(bundle_path, BundleLoadOptions{}, b).ok());
  GaussianScene bank;
  decode_bank(b, bank);
  const exg::Span<float>& m = b.metadata().from_canonical;
  REQUIRE(m.size() == 16);
  BankHeights h;
  for (size_t i = 0; i < bank.size(); ++i) {
    if (!(sigmoid(bank.opacity_logits[i]) > 0.1f)) continue;
    const float* p = &bank.positions[3 * i];
    const float y = m[4] * p[0] + m[5] * p[1] + m[6] * p[2] + m[7];
    ++h.opaque;
    h.foliage += y < 0.05f;
    h.pot += y > 0.22f;
  }
  return h;
}

}  // namespace

TEST_CASE("cli: a bundle baked from the foliage selection generates no pot") {
  // What could bring pot into a result is the bank; the selection keeps it out.
  const std::string dir = "/tmp/exg_foliage_test";
  const std::string sel = std::string(EXG_SOURCE_DIR) + "/sdk/selections/plant_foliage.json";
  test::RunResult r = test::run_cli("bake " + test::plant_path() + " --out " + dir + ".exgb --preset tiny --threads 2 --selection " + sel);
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  r = test::run_cli("info " + dir + ".exgb");
  CHECK(r.out.find("selection_features: lab-geometry-smooth2-v1") != std::string::npos);
  const BankHeights foliage = bank_heights(dir + ".exgb"), whole = bank_heights(test::untrained_bundle());
  MESSAGE("bank: foliage bundle " << foliage.foliage << " foliage, " << foliage.pot << " pot of " << foliage.opaque
                                  << "; whole capture " << whole.foliage << ", " << whole.pot << " of " << whole.opaque);
  CHECK(whole.pot > 1000);  // the check sees the pot where there is one
  CHECK(foliage.pot == 0);
  CHECK(static_cast<double>(foliage.foliage) >= 0.9 * static_cast<double>(whole.foliage));
  // And a generated result, rendered as a person would look at it (tiny
  // training: leaf sheen still counts as pale, so the bound is the whole
  // capture's share at this size, not the quality target).
  r = test::run_cli("generate " + dir + ".exgb --volume exemplar --seed 1 --out " + dir + ".ply");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  auto share_of = [&](const std::string& scene, int view) {
    const test::RunResult q = test::run_cli("render " + scene + " --out " + dir + ".png --width 640 --height 360 --pale-stats --view " +
                                            std::to_string(view));
    REQUIRE(q.exit_code == 0);
    const size_t at = q.out.find("pale_pixels: ");
    REQUIRE(at != std::string::npos);
    return std::stod(q.out.substr(at + 13));
  };
  for (int view : {0, 2}) {
    CAPTURE(view);
    CHECK(share_of(dir + ".ply", view) * 3 <= share_of(test::plant_path(), view));
  }
}
