// Deterministic k-means and the cluster previews (offline/select): recovery of
// separated blobs, determinism across seeds and thread counts, empty clusters,
// argument errors, and the palette colours at projected pixels.
#include <doctest/doctest.h>

#include "support/run_cli.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"
#include "scene/scene_bounds.h"
#include "select/cluster_preview.h"
#include "select/kmeans.h"
#include "util/thread_pool.h"

namespace {

// Uniform float in [-1, 1) from the kmeans generator (a different stream per use).
float noise(uint64_t stream, uint64_t i) { return static_cast<float>(2.0 * exg::kmeans_uniform(stream, i) - 1.0); }

std::vector<float> random_rows(size_t rows, uint32_t dim, uint64_t stream) {
  std::vector<float> d(rows * dim);
  for (size_t j = 0; j < d.size(); ++j) d[j] = noise(stream, j);
  return d;
}

// `blobs` clusters of `per` rows around centres 10 apart (coordinate k of centre
// b is 10 * bit k of b + 1; needs blobs < 2^dim), noise within +-0.5, rows
// interleaved so each block mixes every blob. labels[i] = true blob.
std::vector<float> blob_rows(uint32_t blobs, size_t per, uint32_t dim, std::vector<uint32_t>& labels) {
  std::vector<float> d;
  labels.clear();
  for (size_t i = 0; i < per * blobs; ++i) {
    const uint32_t b = static_cast<uint32_t>(i % blobs);
    labels.push_back(b);
    for (uint32_t k = 0; k < dim; ++k) {
      const float centre = 10.0f * static_cast<float>(((b + 1) >> k) & 1u);
      d.push_back(centre + 0.5f * noise(99, i * dim + k));
    }
  }
  return d;
}

bool bits_equal(const exg::KMeansResult& a, const exg::KMeansResult& b) {
  return a.clusters == b.clusters && a.dim == b.dim && a.assignment == b.assignment && a.sizes == b.sizes &&
         a.centroids.size() == b.centroids.size() &&
         std::memcmp(a.centroids.data(), b.centroids.data(), a.centroids.size() * sizeof(float)) == 0 &&
         std::memcmp(&a.inertia, &b.inertia, sizeof(double)) == 0 && a.iterations_run == b.iterations_run;
}

exg::KMeansResult run(const std::vector<float>& data, uint32_t dim, exg::KMeansOptions o,
                      const exg::Parallel& par = exg::Parallel{}) {
  exg::KMeansResult r;
  const exg::Status st = exg::kmeans(data, dim, o, par, r);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return r;
}

// Two small opaque Gaussians at x = -0.5 and x = +0.5 (RDF axes, seen from view 0).
exg::GaussianScene two_gaussians() {
  exg::GaussianScene s;
  s.axes = s.source_axes = exg::AxisConvention::rdf;
  s.sh_degree = 1;  // the preview must drop the higher bands
  s.resize(2);
  for (size_t i = 0; i < 2; ++i) {
    s.positions[3 * i] = i == 0 ? -0.5f : 0.5f;
    for (int k = 0; k < 3; ++k) s.log_scales[3 * i + k] = std::log(0.06f);
    s.rotations[4 * i] = 1;
    s.opacity_logits[i] = 8;
    for (size_t j = 0; j < 12; ++j) s.sh[12 * i + j] = 0.3f;  // grey-ish DC and non-zero band 1
  }
  return s;
}

// Projected centre pixel of Gaussian i under the preview camera.
void centre_pixel(const exg::GaussianScene& s, size_t i, int view, int w, int h, int& x, int& y) {
  const exg::Camera cam = exg::orbit_view(exg::robust_bounds(s), s.axes, view, w, h);
  const exg::ProjectedGaussian g = exg::preprocess_gaussian(s, i, cam, exg::RasterSettings{});
  REQUIRE(g.visible());
  x = static_cast<int>(std::lround(g.mean[0]));
  y = static_cast<int>(std::lround(g.mean[1]));
}

// Pixel within `tol` levels of a colour.
bool near_colour(const uint8_t* px, const uint8_t* want, int tol) {
  for (int c = 0; c < 3; ++c)
    if (std::abs(static_cast<int>(px[c]) - static_cast<int>(want[c])) > tol) return false;
  return true;
}

const uint8_t kBlack[3] = {0, 0, 0};

}  // namespace

TEST_CASE("kmeans: well-separated blobs are recovered exactly") {
  std::vector<uint32_t> labels;
  const std::vector<float> data = blob_rows(6, 700, 8, labels);
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    exg::KMeansOptions o;
    o.clusters = 6;
    o.seed = seed;
    const exg::KMeansResult r = run(data, 8, o);
    // A bijection between true blobs and clusters.
    std::map<uint32_t, uint32_t> blob_to_cluster;
    std::set<uint32_t> used;
    for (size_t i = 0; i < labels.size(); ++i) {
      auto it = blob_to_cluster.emplace(labels[i], r.assignment[i]).first;
      REQUIRE(it->second == r.assignment[i]);
      used.insert(r.assignment[i]);
    }
    CHECK(used.size() == 6);
    for (uint64_t n : r.sizes) CHECK(n == 700);
    CHECK(r.inertia < 6 * 700 * 8 * 0.25);  // each row within its blob's noise
  }
}

TEST_CASE("kmeans: same seed gives the same result, another seed may differ") {
  const std::vector<float> data = random_rows(20000, 8, 7);
  exg::KMeansOptions o;
  o.seed = 1;
  const exg::KMeansResult a = run(data, 8, o);
  const exg::KMeansResult b = run(data, 8, o);
  CHECK(bits_equal(a, b));
  CHECK(a.clusters == 10);
  CHECK(a.centroids.size() == 80);
  CHECK(a.assignment.size() == 20000);
  bool some_differ = false;
  for (uint64_t seed : {2u, 3u, 4u}) {
    o.seed = seed;
    some_differ = some_differ || !bits_equal(a, run(data, 8, o));
  }
  CHECK(some_differ);
  // The generator itself: fixed values, in [0, 1), streams differ.
  CHECK(exg::kmeans_uniform(1, 0) == exg::kmeans_uniform(1, 0));
  CHECK(exg::kmeans_uniform(1, 0) != exg::kmeans_uniform(2, 0));
  CHECK(exg::kmeans_uniform(1, 0) != exg::kmeans_uniform(1, 1));
  for (uint64_t i = 0; i < 1000; ++i) {
    const double u = exg::kmeans_uniform(5, i);
    CHECK((u >= 0.0 && u < 1.0));
  }
}

TEST_CASE("kmeans: bit-identical for 1 and 2 threads and the serial hook") {
  const std::vector<float> data = random_rows(50000, 8, 11);  // 13 blocks
  exg::KMeansOptions o;
  o.clusters = 12;
  o.iterations = 15;
  o.seed = 42;
  exg::ThreadPool one(1), two(2);
  const exg::KMeansResult serial = run(data, 8, o);
  const exg::KMeansResult r1 = run(data, 8, o, one.parallel());
  const exg::KMeansResult r2 = run(data, 8, o, two.parallel());
  CHECK(bits_equal(serial, r1));
  CHECK(bits_equal(serial, r2));
  CHECK(exg::kmeans_assign(r2, data, two.parallel()) == r2.assignment);
}

TEST_CASE("kmeans: assignment is the nearest centroid; kmeans_assign labels other rows") {
  std::vector<uint32_t> labels;
  const std::vector<float> data = blob_rows(4, 300, 3, labels);
  exg::KMeansOptions o;
  o.clusters = 4;
  const exg::KMeansResult r = run(data, 3, o);
  CHECK(exg::kmeans_assign(r, data, exg::Parallel{}) == r.assignment);
  // Fresh rows at the blob centres go to their blob's cluster; a trailing partial row is ignored.
  std::vector<float> fresh;
  for (uint32_t b = 0; b < 4; ++b)
    for (uint32_t k = 0; k < 3; ++k) fresh.push_back(data[b * 3 + k]);
  fresh.push_back(1.0f);
  const std::vector<uint32_t> a = exg::kmeans_assign(r, fresh, exg::Parallel{});
  REQUIRE(a.size() == 4);
  for (uint32_t b = 0; b < 4; ++b) CHECK(a[b] == r.assignment[b]);
  double total = 0;
  for (uint64_t n : r.sizes) total += static_cast<double>(n);
  CHECK(total == 1200);
}

TEST_CASE("kmeans: more clusters than distinct rows leaves the extra clusters empty") {
  // Three distinct rows, each repeated 10 times: three clusters hold them exactly,
  // two stay empty (nothing can be moved without emptying another), inertia 0.
  const float points[3][2] = {{0, 0}, {5, 1}, {-3, 7}};
  std::vector<float> data;
  for (int rep = 0; rep < 10; ++rep)
    for (const auto& p : points) data.insert(data.end(), {p[0], p[1]});
  exg::KMeansOptions o;
  o.clusters = 5;
  const exg::KMeansResult r = run(data, 2, o);
  CHECK(r.inertia == 0.0);
  int empty = 0, full = 0;
  for (uint64_t n : r.sizes) {
    empty += n == 0 ? 1 : 0;
    full += n == 10 ? 1 : 0;
  }
  CHECK(empty == 2);
  CHECK(full == 3);
  for (size_t i = 0; i < r.assignment.size(); ++i) {
    const float* c = &r.centroids[2 * r.assignment[i]];
    CHECK(c[0] == data[2 * i]);
    CHECK(c[1] == data[2 * i + 1]);
  }
  // All rows identical and k = rows: one cluster holds them all.
  const exg::KMeansResult same = run(std::vector<float>(12, 2.5f), 3, exg::KMeansOptions{4, 10, 1});
  CHECK(same.sizes[0] == 4);
  CHECK(same.sizes[1] + same.sizes[2] + same.sizes[3] == 0);
}

TEST_CASE("kmeans: an empty cluster is re-seeded with the farthest row") {
  // 1-d rows {0,0,0,1,1,1,10,10,10,11,11,11}, start at {0.5, 10.5, 100}: cluster 2
  // gets nothing; every row is 0.5 from its centroid, so the lowest index (a 0)
  // moves there, and the 0s then follow it: {1,1,1}, {10..11}, {0,0,0}.
  const std::vector<float> data = {0, 1, 10, 11, 0, 1, 10, 11, 0, 1, 10, 11};
  exg::KMeansResult r;
  REQUIRE(exg::kmeans_refine(data, 1, {0.5f, 10.5f, 100.0f}, 10, exg::Parallel{}, r).ok());
  CHECK(r.centroids == std::vector<float>{1.0f, 10.5f, 0.0f});
  CHECK(r.sizes == std::vector<uint64_t>{3, 6, 3});
  CHECK(r.inertia == doctest::Approx(1.5));
  CHECK(r.iterations_run < 10);  // stopped once stable
  // iterations 0: just the assignment to the given centroids (cluster 2 empty).
  REQUIRE(exg::kmeans_refine(data, 1, {0.5f, 10.5f, 100.0f}, 0, exg::Parallel{}, r).ok());
  CHECK(r.sizes == std::vector<uint64_t>{6, 6, 0});
}

TEST_CASE("kmeans: bad arguments are invalid_argument errors") {
  const std::vector<float> data = random_rows(10, 4, 3);
  exg::KMeansResult r;
  r.clusters = 77;
  auto code = [&](const std::vector<float>& d, uint32_t dim, uint32_t k) {
    return exg::kmeans(d, dim, exg::KMeansOptions{k, 10, 1}, exg::Parallel{}, r).code();
  };
  CHECK(code(data, 4, 0) == exg::StatusCode::invalid_argument);
  CHECK(code(data, 4, 11) == exg::StatusCode::invalid_argument);
  CHECK(code(data, 0, 2) == exg::StatusCode::invalid_argument);
  CHECK(code(data, 3, 2) == exg::StatusCode::invalid_argument);  // 40 values, not a multiple of 3
  CHECK(code({}, 4, 1) == exg::StatusCode::invalid_argument);
  std::vector<float> bad = data;
  bad[13] = std::numeric_limits<float>::quiet_NaN();
  const exg::Status st = exg::kmeans(bad, 4, exg::KMeansOptions{2, 10, 1}, exg::Parallel{}, r);
  CHECK(st.code() == exg::StatusCode::invalid_argument);
  CHECK(st.message().find("row 3, column 1") != std::string::npos);
  bad[13] = std::numeric_limits<float>::infinity();
  CHECK(code(bad, 4, 2) == exg::StatusCode::invalid_argument);
  CHECK(r.clusters == 77);  // untouched on error
  CHECK(exg::kmeans_refine(data, 4, {1, 2, 3}, 5, exg::Parallel{}, r).code() == exg::StatusCode::invalid_argument);
  CHECK(code(data, 4, 10) == exg::StatusCode::ok);  // k == rows is fine
}

TEST_CASE("kmeans: cluster_gaussians fits on the opaque Gaussians and assigns all") {
  // 40 opaque Gaussians in two feature groups (+-1 on feature 0) and 10
  // transparent ones far out on feature 1: the fit ignores the latter, so two
  // clusters split the groups and the outliers join the nearer group.
  exg::GaussianScene s;
  s.resize(50);
  std::vector<float> f(8 * 50, 0.0f);
  for (size_t i = 0; i < 50; ++i) {
    s.opacity_logits[i] = i < 40 ? 3.0f : -5.0f;
    f[8 * i] = i < 40 ? (i % 2 ? 1.0f : -1.0f) + 0.01f * noise(5, i) : 0.9f;
    f[8 * i + 1] = i < 40 ? 0.0f : 50.0f;
  }
  exg::KMeansResult model;
  std::vector<uint32_t> of;
  REQUIRE(exg::cluster_gaussians(s, f, 8, 0.1f, exg::KMeansOptions{2, 10, 1}, exg::Parallel{}, model, of).ok());
  CHECK(model.assignment.size() == 40);
  REQUIRE(of.size() == 50);
  CHECK(of == exg::kmeans_assign(model, f, exg::Parallel{}));
  CHECK(of[0] != of[1]);
  for (size_t i = 0; i < 40; ++i) CHECK(of[i] == of[i % 2]);
  for (size_t i = 40; i < 50; ++i) CHECK(of[i] == of[1]);  // feature 0 = 0.9: the +1 group
  // More clusters than opaque Gaussians: capped; none opaque or wrong sizes: errors.
  REQUIRE(exg::cluster_gaussians(s, f, 8, 0.1f, exg::KMeansOptions{45, 10, 1}, exg::Parallel{}, model, of).ok());
  CHECK(model.clusters == 40);
  CHECK(exg::cluster_gaussians(s, f, 8, 0.999f, exg::KMeansOptions{}, exg::Parallel{}, model, of).code() ==
        exg::StatusCode::invalid_argument);
  f.pop_back();
  CHECK(exg::cluster_gaussians(s, f, 8, 0.1f, exg::KMeansOptions{}, exg::Parallel{}, model, of).code() ==
        exg::StatusCode::invalid_argument);
}

TEST_CASE("kmeans: the palette has at least 16 distinct colours") {
  CHECK(exg::kClusterPaletteSize >= 16);
  for (uint32_t a = 0; a < exg::kClusterPaletteSize; ++a) {
    CHECK(!near_colour(exg::cluster_colour(a), kBlack, 40));  // visible on the background
    for (uint32_t b = a + 1; b < exg::kClusterPaletteSize; ++b)
      CHECK(!near_colour(exg::cluster_colour(a), exg::cluster_colour(b), 20));
  }
  CHECK(exg::cluster_colour(exg::kClusterPaletteSize + 3) == exg::cluster_colour(3));
}

TEST_CASE("kmeans: preview of two Gaussians in two clusters shows both palette colours") {
  const exg::GaussianScene s = two_gaussians();
  const int w = 96, h = 64;
  for (int view : {0, 8}) {
    std::vector<uint8_t> rgb;
    exg::ThreadPool pool(2);
    REQUIRE(exg::render_cluster_preview(s, {1, 0}, 2, view, w, h, pool.parallel(), rgb).ok());
    REQUIRE(rgb.size() == static_cast<size_t>(w * h * 3));
    for (size_t i = 0; i < 2; ++i) {
      int x, y;
      centre_pixel(s, i, view, w, h, x, y);
      const uint8_t* px = &rgb[(static_cast<size_t>(y) * w + x) * 3];
      CHECK(near_colour(px, exg::cluster_colour(i == 0 ? 1 : 0), 4));  // alpha caps at 0.99
    }
    CHECK(near_colour(&rgb[0], kBlack, 0));  // corner: background
  }
}

TEST_CASE("kmeans: contact sheet shows each cluster alone") {
  const exg::GaussianScene s = two_gaussians();
  const int w = 96, h = 64;
  exg::ClusterSheet sheet;
  REQUIRE(exg::render_cluster_sheet(s, {0, 1}, 3, 0, w, h, exg::Parallel{}, sheet).ok());
  CHECK(sheet.columns == 2);  // 4 tiles: full + 3 clusters
  CHECK(sheet.rows == 2);
  CHECK(sheet.width == 2 * (w + exg::kSheetGap) + exg::kSheetGap);
  CHECK(sheet.height == 2 * (h + exg::kSheetBar + exg::kSheetGap) + exg::kSheetGap);
  REQUIRE(sheet.rgb.size() == static_cast<size_t>(sheet.width) * sheet.height * 3);
  auto at = [&](int tile, int x, int y) {
    return &sheet.rgb[(static_cast<size_t>(sheet.tile_y(tile) + y) * sheet.width + sheet.tile_x(tile) + x) * 3];
  };
  int x[2], y[2];
  for (size_t i = 0; i < 2; ++i) centre_pixel(s, i, 0, w, h, x[i], y[i]);
  for (size_t i = 0; i < 2; ++i) {
    const uint8_t* want = exg::cluster_colour(static_cast<uint32_t>(i));
    CHECK(near_colour(at(0, x[i], y[i]), want, 4));                          // full preview: both
    CHECK(near_colour(at(1 + static_cast<int>(i), x[i], y[i]), want, 4));    // its own tile
    CHECK(near_colour(at(2 - static_cast<int>(i), x[i], y[i]), kBlack, 0));  // removed from the other's
    CHECK(near_colour(at(3, x[i], y[i]), kBlack, 0));                        // cluster 2 is empty
  }
  // Colour bars above the tiles; the gap is grey.
  CHECK(near_colour(at(1, 0, -1), exg::cluster_colour(0), 0));
  CHECK(near_colour(at(3, w - 1, -exg::kSheetBar), exg::cluster_colour(2), 0));
  CHECK(near_colour(at(0, w - 1, -1), exg::cluster_colour(2), 0));
  CHECK(sheet.rgb[0] == exg::kSheetGapGrey);
}

TEST_CASE("kmeans: previews reject bad inputs") {
  const exg::GaussianScene s = two_gaussians();
  std::vector<uint8_t> rgb;
  const exg::Parallel par;
  CHECK(exg::render_cluster_preview(s, {0}, 2, 0, 8, 8, par, rgb).code() == exg::StatusCode::invalid_argument);
  CHECK(exg::render_cluster_preview(s, {0, 2}, 2, 0, 8, 8, par, rgb).code() == exg::StatusCode::invalid_argument);
  CHECK(exg::render_cluster_preview(s, {0, 0}, 0, 0, 8, 8, par, rgb).code() == exg::StatusCode::invalid_argument);
  CHECK(exg::render_cluster_preview(s, {0, 1}, 2, 9, 8, 8, par, rgb).code() == exg::StatusCode::invalid_argument);
  CHECK(exg::render_cluster_preview(s, {0, 1}, 2, 0, 0, 8, par, rgb).code() == exg::StatusCode::invalid_argument);
  exg::ClusterSheet sheet;
  CHECK(exg::render_cluster_sheet(s, {0, 1}, 2, 0, 16384, 16384, par, sheet).code() ==
        exg::StatusCode::invalid_argument);  // sheet too large
}

namespace {

using CliResult = exg::test::RunResult;
CliResult cli(const std::string& args) { return exg::test::run_cli(args); }

}  // namespace

TEST_CASE("kmeans: select command on the plant prints every cluster and writes the previews") {
  const std::string plant = std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.splat";
  const std::string preview = "/tmp/exg_kmeans_test_preview.png", sheet = "/tmp/exg_kmeans_test_sheet.png";
  CliResult r = cli("select " + plant + " --preview " + preview + " --sheet " + sheet +
                    " --clusters 4 --width 64 --height 48 --threads 2");
  REQUIRE_MESSAGE(r.exit_code == 0, r.out);
  CHECK(r.out.find("clusters: 4\n") != std::string::npos);
  for (int c = 0; c < 4; ++c) CHECK(r.out.find("cluster " + std::to_string(c) + ": gaussians ") != std::string::npos);
  CHECK(r.out.find("colour #E6194B, mean_rgb ") != std::string::npos);
  CHECK(r.out.find("wrote: " + preview + "\n") != std::string::npos);
  CHECK(r.out.find("wrote: " + sheet + "\n") != std::string::npos);
  const CliResult again =
      cli("select " + plant + " --preview " + preview + " --clusters 4 --width 64 --height 48 --threads 1");
  auto cluster_lines = [](const std::string& out) {
    const size_t from = out.find("clusters: ");
    return from == std::string::npos ? std::string() : out.substr(from, out.find("wrote: ") - from);
  };
  CHECK(cluster_lines(again.out) == cluster_lines(r.out));  // deterministic across thread counts
  std::remove(preview.c_str());
  std::remove(sheet.c_str());
  r = cli("select " + plant + " --preview " + preview + " --clusters 0");
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--clusters") != std::string::npos);
  r = cli("select " + plant);
  CHECK(r.exit_code == 1);
  CHECK(r.out.find("--preview") != std::string::npos);
}
