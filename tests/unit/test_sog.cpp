// SOG (PlayCanvas): splat-transform's own SOG files of two crops of the plant
// (tests/data/sog, remade by its make.sh) read as the PLY it wrote of the same
// splats, within what SOG's quantisation allows (derived from the file's own
// ranges where the format fixes them, judged by the picture where codebooks
// decide); the bundled and unbundled forms agree; version 1 (built here by an
// independent writer) reads as written; damaged archives, meta.json files and
// textures are refused naming what is wrong, never crash.
#include <doctest/doctest.h>
#include <nlohmann/json.hpp>
#include <webp/encode.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <string>
#include <vector>
#include <unistd.h>

#include "io/scene_io.h"
#include "io/zip_archive.h"
#include "support/render_compare.h"
#include "support/run_cli.h"
#include "util/file.h"

namespace {

using exg::GaussianScene;
using Json = nlohmann::json;
namespace io = exg::io;

const std::string kData = std::string(EXG_SOURCE_DIR) + "/tests/data/sog/";

GaussianScene read(const std::string& path, io::SceneFormat* format = nullptr) {
  GaussianScene s;
  const exg::Status st = io::read_scene_file(path, s, format);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return s;
}

std::vector<uint8_t> bytes_of(const std::string& path) {
  std::vector<uint8_t> b;
  REQUIRE(exg::read_file_bytes(path, b).ok());
  return b;
}

Json json_of(const std::vector<uint8_t>& b) { return Json::parse(b.begin(), b.end()); }

float sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// For each splat of `got`, the splat of `want` nearest in position (brute force:
// SOG's writer reorders splats).
std::vector<size_t> nearest(const GaussianScene& got, const GaussianScene& want) {
  std::vector<size_t> match(got.size());
  for (size_t i = 0; i < got.size(); ++i) {
    double best = 1e30;
    for (size_t j = 0; j < want.size(); ++j) {
      double d = 0;
      for (size_t a = 0; a < 3; ++a) {
        const double e = got.positions[3 * i + a] - want.positions[3 * j + a];
        d += e * e;
      }
      if (d < best) best = d, match[i] = j;
    }
  }
  return match;
}

// The largest position error on each axis: one 16-bit step of the
// log-transformed coordinate (splat-transform's writer truncates into its
// Uint8Arrays rather than rounding), through expm1's slope at the range's end.
std::vector<double> position_tolerance(const Json& meta) {
  std::vector<double> tol(3);
  for (size_t a = 0; a < 3; ++a) {
    const double lo = meta["means"]["mins"][a].get<double>(), hi = meta["means"]["maxs"][a].get<double>();
    const double step = (hi - lo) / 65535.0;
    tol[a] = step * std::exp(std::max(std::fabs(lo), std::fabs(hi))) + 1e-6;
  }
  return tol;
}

struct Agreement {
  size_t distinct = 0;  // distinct reference splats matched
  double max_position = 0, max_rotation = 0, max_alpha = 0;
  double mean_log_scale = 0, mean_dc = 0, mean_rest = 0;
};

// Compares a SOG read with the PLY of the same splats, checking what the format fixes.
Agreement compare(const GaussianScene& sog, const GaussianScene& ply, const std::vector<double>& tol) {
  REQUIRE(sog.size() == ply.size());
  REQUIRE(sog.sh_degree == ply.sh_degree);
  CHECK(sog.axes == exg::AxisConvention::rdf);
  const std::vector<size_t> match = nearest(sog, ply);
  Agreement r;
  std::vector<bool> seen(ply.size(), false);
  const size_t k = size_t(sog.sh_coeffs());
  size_t rest_values = 0;
  for (size_t i = 0; i < sog.size(); ++i) {
    const size_t j = match[i];
    r.distinct += !seen[j];
    seen[j] = true;
    for (size_t a = 0; a < 3; ++a) {
      const double e = std::fabs(sog.positions[3 * i + a] - ply.positions[3 * j + a]);
      r.max_position = std::max(r.max_position, e / tol[a]);
      r.mean_log_scale += std::fabs(sog.log_scales[3 * i + a] - ply.log_scales[3 * j + a]);
    }
    const float* p = &sog.rotations[4 * i];
    const float* q = &ply.rotations[4 * j];
    const double nq = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const double dot = std::fabs(p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3]) / nq;
    r.max_rotation = std::max(r.max_rotation, 1.0 - dot);
    r.max_alpha = std::max(r.max_alpha, double(std::fabs(sigmoid(sog.opacity_logits[i]) - sigmoid(ply.opacity_logits[j]))));
    for (size_t c = 0; c < 3; ++c) r.mean_dc += std::fabs(sog.sh[i * k * 3 + c] - ply.sh[j * k * 3 + c]);
    for (size_t v = 3; v < 3 * k; ++v, ++rest_values)
      r.mean_rest += std::fabs(sog.sh[i * k * 3 + v] - ply.sh[j * k * 3 + v]);
  }
  r.mean_log_scale /= 3.0 * double(sog.size());
  r.mean_dc /= 3.0 * double(sog.size());
  if (rest_values) r.mean_rest /= double(rest_values);
  MESSAGE(sog.size() << " splats (" << r.distinct << " distinct matches): position error up to " << r.max_position
                     << " of a quantisation step, rotation 1-|dot| up to " << r.max_rotation << ", alpha up to "
                     << r.max_alpha << "; mean |error| log scale " << r.mean_log_scale << ", f_dc " << r.mean_dc
                     << ", f_rest " << r.mean_rest);
  CHECK(r.distinct == ply.size());    // a one-to-one matching: nothing lost or duplicated
  CHECK(r.max_position <= 1.0);  // 16-bit log-space positions, truncated
  // 8-bit smallest three, truncated: each within s = sqrt 2 / 255 (stored scaled
  // by sqrt 2 over [-1, 1]); the rebuilt largest component (>= 1/2) moves by up
  // to 3 s, so 1 - |dot| ~ |error|^2 / 2 <= (3 + 9) s^2 / 2.
  CHECK(r.max_rotation <= 6.0 * 2.0 / (255.0 * 255.0));
  CHECK(r.max_alpha <= 1.0 / 255 + 1e-6);  // 8-bit alpha, truncated
  return r;
}

bool same_splats(const GaussianScene& a, const GaussianScene& b) {
  return a.size() == b.size() && a.sh_degree == b.sh_degree && a.positions == b.positions &&
         a.log_scales == b.log_scales && a.rotations == b.rotations && a.opacity_logits == b.opacity_logits &&
         a.sh == b.sh;
}

// A source serving files from memory (for damaged and hand-built SOG).
io::SogFileSource memory_source(const std::map<std::string, std::vector<uint8_t>>& files) {
  return [&files](const std::string& file, std::vector<uint8_t>& bytes) {
    auto it = files.find(file);
    if (it == files.end()) return exg::make_error(exg::StatusCode::io_error, file, "no such file");
    bytes = it->second;
    return exg::Status();
  };
}

std::map<std::string, std::vector<uint8_t>> folder_files(const std::string& folder) {
  std::map<std::string, std::vector<uint8_t>> files;
  for (const char* f : {"means_l.webp", "means_u.webp", "quats.webp", "scales.webp", "sh0.webp", "shN_centroids.webp",
                        "shN_labels.webp"})
    files[f] = bytes_of(folder + "/" + f);
  return files;
}

exg::Status read_meta(const Json& meta, const std::map<std::string, std::vector<uint8_t>>& files, GaussianScene& out) {
  const std::string text = meta.dump();
  return io::read_sog_meta(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "test/meta.json",
                           memory_source(files), out);
}

std::vector<uint8_t> lossless_webp(uint32_t w, uint32_t h, const std::vector<uint8_t>& rgba) {
  REQUIRE(rgba.size() == size_t(w) * h * 4);
  uint8_t* out = nullptr;
  const size_t n = WebPEncodeLosslessRGBA(rgba.data(), int(w), int(h), int(w * 4), &out);
  REQUIRE(n > 0);
  std::vector<uint8_t> bytes(out, out + n);
  WebPFree(out);
  return bytes;
}

uint8_t quantise(double v, double lo, double hi) {
  const double t = hi > lo ? (v - lo) / (hi - lo) : 0.0;
  return uint8_t(std::lround(std::min(1.0, std::max(0.0, t)) * 255.0));
}

}  // namespace

TEST_CASE("sog: splat-transform's bundled .sog of a plant crop reads as its PLY of the same splats") {
  const GaussianScene ply = read(kData + "plant_top.ply");
  io::SceneFormat format = io::SceneFormat::unknown;
  const GaussianScene sog = read(kData + "plant_top.sog", &format);
  CHECK(format == io::SceneFormat::sog);
  REQUIRE(sog.size() == 7114);
  CHECK(sog.sh_degree == 0);

  const std::vector<uint8_t> archive_bytes = bytes_of(kData + "plant_top.sog");
  io::ZipArchive zip;
  REQUIRE(io::ZipArchive::open(archive_bytes.data(), archive_bytes.size(), "plant_top.sog", zip).ok());
  std::vector<uint8_t> meta;
  REQUIRE(zip.extract("meta.json", meta).ok());
  const Agreement r = compare(sog, ply, position_tolerance(json_of(meta)));
  CHECK(r.mean_log_scale < 0.05);  // 256-entry codebooks: judged by the picture below
  CHECK(r.mean_dc < 0.05);

  const exg::Image a = exg::test::render_view0(ply, ply), b = exg::test::render_view0(sog, ply);
  const double db = exg::test::psnr(a, b, false), fg = exg::test::psnr(a, b, true);
  MESSAGE("plant_top.sog against its PLY: PSNR " << db << " dB (foreground " << fg << " dB)");
  CHECK(db > 40.0);
  CHECK(fg > 30.0);

  // The same archive unpacked into a folder reads identically through its meta.json.
  const std::string folder = "/tmp/exg_sog_test_unpacked_" + std::to_string(long(getpid()));
  REQUIRE(exg::test::run_command("mkdir -p " + folder).exit_code == 0);
  for (const char* f : {"meta.json", "means_l.webp", "means_u.webp", "quats.webp", "scales.webp", "sh0.webp"}) {
    std::vector<uint8_t> entry;
    const exg::Status st = zip.extract(f, entry);
    REQUIRE_MESSAGE(st.ok(), st.message());
    REQUIRE(exg::write_file_atomic(folder + "/" + f, entry.data(), entry.size()).ok());
  }
  const GaussianScene unpacked = read(folder + "/meta.json", &format);
  CHECK(format == io::SceneFormat::sog_meta);
  CHECK(same_splats(unpacked, sog));
  REQUIRE(exg::test::run_command("rm -rf " + folder).exit_code == 0);
}

TEST_CASE("sog: an unbundled SOG (meta.json + WebP) with SH degree 3 reads as its PLY, and info and convert take it") {
  const GaussianScene ply = read(kData + "plant_sh3.ply");
  const GaussianScene sog = read(kData + "plant_sh3/meta.json");
  REQUIRE(sog.size() == 833);
  CHECK(sog.sh_degree == 3);
  const Agreement r = compare(sog, ply, position_tolerance(json_of(bytes_of(kData + "plant_sh3/meta.json"))));
  CHECK(r.mean_rest < 0.05);  // a 512-entry palette of 833 splats, 256-entry codebook
  const exg::Image a = exg::test::render_view0(ply, ply), b = exg::test::render_view0(sog, ply);
  const double db = exg::test::psnr(a, b, false);
  MESSAGE("plant_sh3 meta.json against its PLY: PSNR " << db << " dB");
  CHECK(db > 40.0);

  exg::test::RunResult cli = exg::test::run_cli("info " + kData + "plant_sh3/meta.json");
  CHECK_MESSAGE(cli.exit_code == 0, cli.out);
  CHECK(cli.out.find("format: sog (PlayCanvas, meta.json)") != std::string::npos);
  CHECK(cli.out.find("splats: 833") != std::string::npos);
  const std::string out = "/tmp/exg_sog_test_" + std::to_string(long(getpid())) + ".ply";
  cli = exg::test::run_cli("convert " + kData + "plant_top.sog --out " + out);
  REQUIRE_MESSAGE(cli.exit_code == 0, cli.out);
  CHECK(same_splats(read(out), read(kData + "plant_top.sog")));
  std::remove(out.c_str());
}

TEST_CASE("sog: version 1 (linear 8-bit scales, colours, opacity logits and palette) reads as an independent writer wrote it") {
  // Version 1 keeps version 2's positions and rotations; everything else is
  // written here from the degree-3 crop, one palette entry per splat.
  const GaussianScene v2 = read(kData + "plant_sh3/meta.json");
  const size_t n = v2.size(), k = size_t(v2.sh_coeffs());
  std::map<std::string, std::vector<uint8_t>> files = folder_files(kData + "plant_sh3");
  const Json meta2 = json_of(bytes_of(kData + "plant_sh3/meta.json"));
  const uint32_t w = uint32_t(std::ceil(std::sqrt(double(n)))), h = uint32_t((n + w - 1) / w);
  const uint32_t palette_rows = uint32_t((n + 63) / 64);

  auto range = [&](auto value, size_t channels, std::vector<double>& lo, std::vector<double>& hi) {
    lo.assign(channels, 1e30);
    hi.assign(channels, -1e30);
    for (size_t i = 0; i < n; ++i)
      for (size_t c = 0; c < channels; ++c) lo[c] = std::min(lo[c], value(i, c)), hi[c] = std::max(hi[c], value(i, c));
  };
  std::vector<double> s_lo, s_hi, c_lo, c_hi, r_lo, r_hi;
  range([&](size_t i, size_t c) { return double(v2.log_scales[3 * i + c]); }, 3, s_lo, s_hi);
  range([&](size_t i, size_t c) { return c < 3 ? double(v2.sh[i * k * 3 + c]) : double(v2.opacity_logits[i]); }, 4,
        c_lo, c_hi);
  double rest_lo = 1e30, rest_hi = -1e30;
  for (size_t i = 0; i < n; ++i)
    for (size_t v = 3; v < 3 * k; ++v)
      rest_lo = std::min(rest_lo, double(v2.sh[i * k * 3 + v])), rest_hi = std::max(rest_hi, double(v2.sh[i * k * 3 + v]));

  std::vector<uint8_t> scales(size_t(w) * h * 4, 255), colour(size_t(w) * h * 4, 255),
      labels(size_t(w) * h * 4, 255), centroids(size_t(64 * 15) * palette_rows * 4, 255);
  for (size_t i = 0; i < n; ++i) {
    for (size_t c = 0; c < 3; ++c) {
      scales[4 * i + c] = quantise(v2.log_scales[3 * i + c], s_lo[c], s_hi[c]);
      colour[4 * i + c] = quantise(v2.sh[i * k * 3 + c], c_lo[c], c_hi[c]);
    }
    colour[4 * i + 3] = quantise(v2.opacity_logits[i], c_lo[3], c_hi[3]);
    labels[4 * i] = uint8_t(i & 255), labels[4 * i + 1] = uint8_t(i >> 8), labels[4 * i + 2] = 0;
    for (size_t j = 0; j < 15; ++j)
      for (size_t c = 0; c < 3; ++c)
        centroids[4 * ((i / 64) * 960 + (i % 64) * 15 + j) + c] = quantise(v2.sh[(i * k + 1 + j) * 3 + c], rest_lo, rest_hi);
  }
  // Any texture shape with enough texels reads the same (splat-transform's are square-ish).
  files["v1_scales.webp"] = lossless_webp(w, h, scales);
  files["v1_sh0.webp"] = lossless_webp(w, h, colour);
  files["v1_labels.webp"] = lossless_webp(w, h, labels);
  files["v1_centroids.webp"] = lossless_webp(960, palette_rows, centroids);
  Json meta1;
  meta1["means"] = meta2["means"];
  meta1["means"]["shape"] = {n, 3};
  meta1["quats"] = meta2["quats"];
  meta1["scales"] = {{"mins", s_lo}, {"maxs", s_hi}, {"files", {"v1_scales.webp"}}};
  meta1["sh0"] = {{"mins", c_lo}, {"maxs", c_hi}, {"files", {"v1_sh0.webp"}}};
  meta1["shN"] = {{"mins", rest_lo}, {"maxs", rest_hi}, {"files", {"v1_centroids.webp", "v1_labels.webp"}}};

  GaussianScene v1;
  const exg::Status st = read_meta(meta1, files, v1);
  REQUIRE_MESSAGE(st.ok(), st.message());
  REQUIRE(v1.size() == n);
  CHECK(v1.sh_degree == 3);  // from the palette texture's width
  CHECK(v1.positions == v2.positions);
  CHECK(v1.rotations == v2.rotations);
  auto within_half_step = [](double got, double want, double lo, double hi) {
    return std::fabs(got - want) <= 0.5 * (hi - lo) / 255.0 + 1e-5 * (1.0 + std::fabs(want));
  };
  size_t bad = 0;
  for (size_t i = 0; i < n; ++i) {
    for (size_t c = 0; c < 3; ++c) {
      bad += !within_half_step(v1.log_scales[3 * i + c], v2.log_scales[3 * i + c], s_lo[c], s_hi[c]);
      bad += !within_half_step(v1.sh[i * k * 3 + c], v2.sh[i * k * 3 + c], c_lo[c], c_hi[c]);
    }
    bad += !within_half_step(v1.opacity_logits[i], v2.opacity_logits[i], c_lo[3], c_hi[3]);
    for (size_t v = 3; v < 3 * k; ++v) bad += !within_half_step(v1.sh[i * k * 3 + v], v2.sh[i * k * 3 + v], rest_lo, rest_hi);
  }
  CHECK(bad == 0);

  // A palette texture of no SH width is refused by name.
  files["v1_centroids.webp"] = lossless_webp(100, palette_rows, std::vector<uint8_t>(size_t(100) * palette_rows * 4, 0));
  GaussianScene out;
  const exg::Status wrong = read_meta(meta1, files, out);
  CHECK(!wrong.ok());
  CHECK(wrong.message().find("v1_centroids.webp") != std::string::npos);
}

TEST_CASE("sog: truncated or bit-flipped archives, damaged meta.json and textures are refused by name, never crash") {
  const std::vector<uint8_t> archive = bytes_of(kData + "plant_top.sog");
  size_t cuts = 0, refused = 0;
  for (size_t n = 0; n < archive.size(); n += (n + 64 < archive.size() ? 509 : 1), ++cuts) {
    GaussianScene out;
    const exg::Status st = io::read_sog(archive.data(), n, "cut.sog", out);
    refused += !st.ok();
    if (!st.ok()) CHECK(st.message().find("cut.sog") != std::string::npos);
  }
  CHECK(refused == cuts);  // every proper prefix

  size_t read_ok = 0, flips = 0, crc = 0;
  for (size_t i = 0; i < archive.size(); i += 97, ++flips) {
    std::vector<uint8_t> flipped = archive;
    flipped[i] ^= 0x04;
    GaussianScene out;
    const exg::Status st = io::read_sog(flipped.data(), flipped.size(), "flipped.sog", out);
    if (st.ok()) {
      ++read_ok;  // a flip in a field nothing reads (timestamps, attributes)
      CHECK(out.size() == 7114);
    } else {
      CHECK(st.message().find("flipped.sog") != std::string::npos);
      crc += st.code() == exg::StatusCode::corrupt;
    }
  }
  MESSAGE(flips << " bit flips: " << crc << " caught by CRC-32, " << read_ok << " in fields nothing reads");
  CHECK(crc > flips / 2);  // the texture payload is most of the archive

  const std::string folder = kData + "plant_sh3";
  std::map<std::string, std::vector<uint8_t>> files = folder_files(folder);
  const std::vector<uint8_t> meta = bytes_of(folder + "/meta.json");
  size_t end = meta.size();
  while (end > 0 && std::isspace(meta[end - 1])) --end;
  for (size_t n = 0; n < end; ++n) {  // every prefix of the JSON
    GaussianScene out;
    const exg::Status st = io::read_sog_meta(meta.data(), n, "cut/meta.json", memory_source(files), out);
    REQUIRE(!st.ok());
    CHECK(st.message().find("cut/meta.json") != std::string::npos);
  }
  // Every truncated texture is refused naming the texture.
  for (const auto& [file, bytes] : folder_files(folder)) {
    for (size_t n : {size_t(0), size_t(11), bytes.size() / 2, bytes.size() - 1}) {
      std::map<std::string, std::vector<uint8_t>> damaged = files;
      damaged[file].resize(n);
      GaussianScene out;
      const exg::Status st = io::read_sog_meta(meta.data(), meta.size(), "t/meta.json", memory_source(damaged), out);
      CHECK_MESSAGE(!st.ok(), file << " cut to " << n);
      CHECK_MESSAGE(st.message().find(file) != std::string::npos, st.message());
    }
  }
  // Fields the reader depends on, each broken: refused naming the field.
  const Json good = json_of(meta);
  const std::vector<std::pair<std::string, std::function<void(Json&)>>> breaks = {
      {"means.files[0]", [](Json& m) { m["means"]["files"][0] = "../means_l.webp"; }},
      {"quats.files", [](Json& m) { m["quats"]["files"] = Json::array(); }},
      {"count", [](Json& m) { m["count"] = -1; }},
      {"scales.codebook", [](Json& m) { m["scales"]["codebook"] = Json::array(); }},
      {"sh0.codebook[0]", [](Json& m) { m["sh0"]["codebook"][0] = "x"; }},
      {"shN.bands", [](Json& m) { m["shN"]["bands"] = 4; }},
      {"means.mins", [](Json& m) { m["means"]["mins"] = {0, 0}; }},
  };
  for (const auto& [field, mutate] : breaks) {
    Json m = good;
    mutate(m);
    GaussianScene out;
    const exg::Status st = read_meta(m, files, out);
    CHECK_MESSAGE(!st.ok(), field);
    CHECK_MESSAGE(st.message().find("'" + field + "'") != std::string::npos, st.message());
  }
  // More splats than the textures hold; a version nobody wrote.
  Json m = good;
  m["count"] = 1000000;
  GaussianScene out;
  exg::Status st = read_meta(m, files, out);
  CHECK(!st.ok());
  CHECK(st.message().find("fewer than the 1000000 splats") != std::string::npos);
  m = good;
  m["version"] = 3;
  st = read_meta(m, files, out);
  CHECK(st.code() == exg::StatusCode::unsupported);
  // A missing texture names it.
  files.erase("quats.webp");
  st = read_meta(good, files, out);
  CHECK(!st.ok());
  CHECK(st.message().find("quats.webp") != std::string::npos);
}
