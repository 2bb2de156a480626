#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "bake/bake.h"
#include "support/plant_fixture.h"
#include "bake/bank_quality.h"
#include "bundle/bank_codec.h"
#include "bundle/bank_decode.h"
#include "io/scene_io.h"
#include "support/scene_fixtures.h"
#include "util/file.h"
#include "util/thread_pool.h"

using namespace exg;

namespace {

using test::plant_bake;
using test::plant_scene;

// Independent voxelisation: double precision, std::set, straight from the stored transform.
std::set<uint64_t> brute_force_keys(const GaussianScene& s, const std::vector<float>& m, float tau, uint32_t R) {
  std::set<uint64_t> keys;
  for (size_t i = 0; i < s.size(); ++i) {
    if (!(1.0 / (1.0 + std::exp(-static_cast<double>(s.opacity_logits[i]))) > tau)) continue;
    long c[3];
    bool inside = true;
    for (int r = 0; r < 3; ++r) {
      double v = m[static_cast<size_t>(r * 4 + 3)];
      for (int k = 0; k < 3; ++k) v += static_cast<double>(m[static_cast<size_t>(r * 4 + k)]) * s.positions[3 * i + k];
      if (v < -1.0 || v >= 1.0) inside = false;
      c[r] = static_cast<long>(std::floor((v + 1.0) / 2.0 * R));
    }
    if (inside) keys.insert(static_cast<uint64_t>(c[0] + static_cast<long>(R) * (c[1] + static_cast<long>(R) * c[2])));
  }
  return keys;
}

GaussianScene tiny_exemplar() {
  GaussianScene s = test::random_scene(400, 1, 0, 42);
  for (float& v : s.opacity_logits) v = 2.0f;  // all occupied
  return s;
}

std::vector<uint8_t> tiny_bundle_bytes() {
  BakeOptions o;
  o.finest_resolution = 16;
  o.fine_resolution = 8;
  o.coarse_resolution = 4;
  o.selection.clustering.clusters = 3;
  o.source_name = "tiny";
  BakeResult r;
  REQUIRE(bake_exemplar(tiny_exemplar(), o, Parallel{}, r).ok());
  return serialize_bundle(r.contents);
}

}  // namespace

TEST_CASE("bake: plant voxel counts equal an independent brute-force voxelisation at every level") {
  const BakeResult& r = plant_bake();
  const std::vector<float>& m = r.contents.metadata.to_canonical;
  REQUIRE(r.report.voxels.size() == 4);
  for (const auto& level : r.report.voxels) {
    const std::set<uint64_t> keys = brute_force_keys(plant_scene(), m, 0.1f, level.first);
    CHECK_MESSAGE(keys.size() == level.second, "resolution " << level.first);
  }
  // The stored levels are exactly those voxels.
  const auto& fine = r.contents.voxels.levels[0];
  const std::set<uint64_t> fine_keys = brute_force_keys(plant_scene(), m, 0.1f, 64);
  CHECK(fine.resolution == 64);
  CHECK(std::equal(fine.keys.begin(), fine.keys.end(), fine_keys.begin(), fine_keys.end()));
  // Reference figure: about 6,327 fine voxels with a hand-placed region (measured on the capture).
  CHECK(fine.keys.size() > 5000);
  CHECK(fine.keys.size() < 8000);
}

TEST_CASE("bake: coarse occupancy is any-child and feature halves are unit length") {
  const BakeResult& r = plant_bake();
  const auto& fine = r.contents.voxels.levels[0];
  const auto& coarse = r.contents.voxels.levels[1];
  REQUIRE(coarse.resolution == 16);
  std::set<uint32_t> parents;
  for (uint32_t k : fine.keys) {
    const uint32_t x = k % 64, y = (k / 64) % 64, z = k / 4096;
    parents.insert(x / 4 + 16 * (y / 4 + 16 * (z / 4)));
  }
  CHECK(std::equal(coarse.keys.begin(), coarse.keys.end(), parents.begin(), parents.end()));
  for (const auto* level : {&fine, &coarse})
    for (size_t v = 0; v < level->keys.size(); ++v)
      for (int h = 0; h < 2; ++h) {
        double n2 = 0;
        for (int k = 0; k < 4; ++k) {
          const double f = level->features[8 * v + 4 * h + k] / 127.0;
          n2 += f * f;
        }
        REQUIRE(std::sqrt(n2) == doctest::Approx(1.0).epsilon(0.02));
      }
}

TEST_CASE("bake: same input gives the same bytes, with 1 and 2 threads; load -> re-serialise round trip") {
  const std::vector<uint8_t> a = serialize_bundle(plant_bake().contents);
  BakeOptions o;
  o.source_name = "plant.splat";
  BakeResult r1;
  REQUIRE(bake_exemplar(plant_scene(), o, Parallel{}, r1).ok());
  const std::vector<uint8_t> b = serialize_bundle(r1.contents);
  CHECK(a == b);

  Bundle bundle;
  REQUIRE(Bundle::load_memory(a.data(), a.size(), "plant.exgb", BundleLoadOptions(), bundle).ok());
  CHECK(bundle.data() == a.data());  // zero copy
  CHECK(!bundle.trained());
  BundleContents back;
  unpack_bundle(bundle, back);
  CHECK(serialize_bundle(back) == a);
}

TEST_CASE("bake: the plant bundle is compact and its bank renders at >= 40 dB from every documented view") {
  const BakeResult& r = plant_bake();
  const std::vector<uint8_t> bytes = serialize_bundle(r.contents);
  const double ply_bytes = 6364650.0;  // shared plant.ply
  MESSAGE("bundle bytes " << bytes.size() << " = " << 100.0 * static_cast<double>(bytes.size()) / ply_bytes
                          << "% of plant.ply, " << static_cast<double>(bytes.size()) / static_cast<double>(r.report.bank_gaussians)
                          << " bytes per splat");
  CHECK(static_cast<double>(bytes.size()) <= 0.25 * ply_bytes);

  Bundle bundle;
  REQUIRE(Bundle::load_memory(bytes.data(), bytes.size(), "plant.exgb", BundleLoadOptions(), bundle).ok());
  GaussianScene decoded;
  decode_bank(bundle, decoded);
  REQUIRE(decoded.size() == r.bank_reference.size());
  ThreadPool pool(2);
  std::vector<double> psnr;
  REQUIRE(bank_psnr_per_view(decoded, r.bank_reference, 480, 270, pool.parallel(), psnr).ok());
  for (size_t v = 0; v < psnr.size(); ++v) {
    MESSAGE("view " << v << ": " << psnr[v] << " dB");
    CHECK(psnr[v] >= 40.0);
  }
}

TEST_CASE("bake: every truncation and every byte flip of a small bundle is an error, never a crash") {
  const std::vector<uint8_t> good = tiny_bundle_bytes();
  Bundle b;
  REQUIRE(Bundle::load_memory(good.data(), good.size(), "tiny", BundleLoadOptions(), b).ok());
  std::vector<uint64_t> storage((good.size() + 7) / 8);
  uint8_t* buf = reinterpret_cast<uint8_t*>(storage.data());
  for (size_t len = 0; len < good.size(); ++len) {
    std::memcpy(buf, good.data(), len);
    const Status st = Bundle::load_memory(buf, len, "tiny", BundleLoadOptions(), b);
    REQUIRE_MESSAGE(!st.ok(), "truncated to " << len);
  }
  for (size_t at = 0; at < good.size(); ++at) {
    std::memcpy(buf, good.data(), good.size());
    buf[at] ^= 0x5A;
    const Status st = Bundle::load_memory(buf, good.size(), "tiny", BundleLoadOptions(), b);
    REQUIRE_MESSAGE(!st.ok(), "flip at " << at << " was accepted");
    CHECK(st.message().rfind("tiny: ", 0) == 0);
  }
  // Without CRCs (the fuzzing mode) damaged bytes may load, but never crash.
  BundleLoadOptions no_crc;
  no_crc.verify_checksums = false;
  for (size_t at = 0; at < good.size(); ++at) {
    std::memcpy(buf, good.data(), good.size());
    buf[at] ^= 0xFF;
    (void)Bundle::load_memory(buf, good.size(), "tiny", no_crc, b);
  }
}

TEST_CASE("bake: another format version has its own error naming both versions") {
  std::vector<uint8_t> bytes = tiny_bundle_bytes();
  const uint32_t v = 7;
  std::memcpy(bytes.data() + 4, &v, 4);
  Bundle b;
  const Status st = Bundle::load_memory(bytes.data(), bytes.size(), "old.exgb", BundleLoadOptions(), b);
  CHECK(st.code() == StatusCode::version_mismatch);
  CHECK(st.message().find("version 7") != std::string::npos);
  CHECK(st.message().find("version 1") != std::string::npos);
}

TEST_CASE("bake: a region or selection that keeps nothing is a clear error") {
  BakeOptions o;
  o.finest_resolution = 16, o.fine_resolution = 8, o.coarse_resolution = 4, o.selection.clustering.clusters = 3;
  o.region.has_center = o.region.has_size = true;
  o.region.center[0] = 100;
  o.region.size = 0.5f;
  BakeResult r;
  Status st = bake_exemplar(tiny_exemplar(), o, Parallel{}, r);
  CHECK(!st.ok());
  CHECK(st.message().find("keep nothing") != std::string::npos);
  BakeOptions d;
  d.finest_resolution = 16, d.fine_resolution = 8, d.coarse_resolution = 4, d.selection.clustering.clusters = 3;
  SelectionStep drop;
  drop.op = SelectionOp::drop;
  drop.clusters = {0, 1, 2};
  d.selection.steps = {drop};
  st = bake_exemplar(tiny_exemplar(), d, Parallel{}, r);
  CHECK(st.message().find("keeps no Gaussian") != std::string::npos);
  d.selection.steps[0].clusters = {5};
  st = bake_exemplar(tiny_exemplar(), d, Parallel{}, r);
  CHECK(st.message().find("cluster 5 does not exist") != std::string::npos);
}

TEST_CASE("bake: misaligned memory, empty and foreign files are refused by the loader") {
  const std::vector<uint8_t> good = tiny_bundle_bytes();
  std::vector<uint64_t> storage(good.size() / 8 + 2);
  uint8_t* buf = reinterpret_cast<uint8_t*>(storage.data()) + 1;
  std::memcpy(buf, good.data(), good.size());
  Bundle b;
  CHECK(Bundle::load_memory(buf, good.size(), "m", BundleLoadOptions(), b).code() == StatusCode::invalid_argument);
  CHECK(Bundle::load_memory(good.data(), 0, "e", BundleLoadOptions(), b).message() == "e: empty file");
  CHECK(Bundle::load_file("/nonexistent.exgb", BundleLoadOptions(), b).code() == StatusCode::io_error);
  // A file load owns its bytes: the bundle stays valid when copied around.
  const std::string path = "/tmp/exg_test_tiny.exgb";
  REQUIRE(write_file_atomic(path, good.data(), good.size()).ok());
  {
    Bundle loaded;
    REQUIRE(Bundle::load_file(path, BundleLoadOptions(), loaded).ok());
    b = loaded;
  }
  CHECK(b.loaded());
  CHECK(b.bank().count > 0);
  std::remove(path.c_str());
}

TEST_CASE("bake: bank codec round trips within its quantisation steps") {
  using namespace bank_codec;
  std::mt19937 rng(3);
  for (int t = 0; t < 2000; ++t) {
    float q[4], d[4];
    for (float& v : q) v = static_cast<float>(static_cast<int>(rng() % 2001) - 1000) / 1000.0f;
    if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) continue;
    decode_rotation(encode_rotation(q), d);
    const float n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    float dot = 0;
    for (int i = 0; i < 4; ++i) dot += d[i] * q[i] / n;
    // |dot| = cos(half the angle between the rotations); 7-bit components keep the
    // angle within about 2 degrees (measured worst case 2.02 over 200k random rotations).
    REQUIRE(std::fabs(dot) > std::cos(0.5f * 2.5f * 3.14159265f / 180.0f));
    const float p = static_cast<float>(rng() % 100000) / 100000.0f;
    REQUIRE(std::fabs(decode_position(encode_position(p)) - p) <= 0.5f / 256.0f + 1e-6f);
  }
  CHECK(decode_range(encode_range(0.3f, -1.0f, 1.0f), -1.0f, 1.0f) == doctest::Approx(0.3f).epsilon(1.0 / 255.0));
}

TEST_CASE("bake: the decoded bank differs from the unquantised selection only by quantisation") {
  const BakeResult& r = plant_bake();
  const std::vector<uint8_t> bytes = serialize_bundle(r.contents);
  Bundle bundle;
  REQUIRE(Bundle::load_memory(bytes.data(), bytes.size(), "plant.exgb", BundleLoadOptions(), bundle).ok());
  GaussianScene d;
  decode_bank(bundle, d);
  const float voxel = 2.0f / 64.0f;
  float worst = 0, any = 0;
  for (size_t i = 0; i < d.positions.size(); ++i) {
    const float e = std::fabs(d.positions[i] - r.bank_reference.positions[i]);
    worst = std::max(worst, e);
    any += e;
  }
  CHECK(any > 0);                              // it is quantised
  CHECK(worst <= voxel * 0.5f / 256.0f + 1e-6f);  // by at most half a position bin
}

TEST_CASE("bake: --height-m records the capture's physical scale; it survives loading; bad values are refused") {
  BakeOptions o;
  o.finest_resolution = 16, o.fine_resolution = 8, o.coarse_resolution = 4, o.selection.clustering.clusters = 3;
  o.height_m = 0.4f;
  const GaussianScene scene = tiny_exemplar();
  BakeResult r;
  REQUIRE(bake_exemplar(scene, o, Parallel{}, r).ok());
  const contents::Metadata& m = r.contents.metadata;
  // Independently: the kept Gaussians' extent along canonical y (the stored transform, in double)
  // in source units (a canonical unit is half the region's edge).
  double lo = 1e30, hi = -1e30;
  for (size_t i = 0; i < scene.size(); ++i) {
    double y = m.to_canonical[7];
    for (int k = 0; k < 3; ++k) y += static_cast<double>(m.to_canonical[static_cast<size_t>(4 + k)]) * scene.positions[3 * i + k];
    lo = std::min(lo, y), hi = std::max(hi, y);
  }
  const double expected = 0.4 / ((hi - lo) * m.region_size / 2.0);
  CHECK(m.metres_per_unit == doctest::Approx(expected).epsilon(1e-4));
  Bundle b;
  const std::vector<uint8_t> bytes = serialize_bundle(r.contents);
  REQUIRE(Bundle::load_memory(bytes.data(), bytes.size(), "tiny.exgb", BundleLoadOptions(), b).ok());
  CHECK(b.metadata().metres_per_unit == m.metres_per_unit);
  CHECK(b.metadata().coarse_cell_metres() ==
        doctest::Approx(static_cast<double>(m.metres_per_unit) * m.region_size / 4.0));
  // Given directly, and not at all (0: not recorded).
  o.height_m = 0, o.metres_per_unit = 0.25f;
  REQUIRE(bake_exemplar(scene, o, Parallel{}, r).ok());
  CHECK(r.contents.metadata.metres_per_unit == 0.25f);
  o.metres_per_unit = 0;
  REQUIRE(bake_exemplar(scene, o, Parallel{}, r).ok());
  CHECK(r.contents.metadata.metres_per_unit == 0.0f);
  for (auto [h, u, what] : {std::tuple<float, float, const char*>{0.4f, 0.25f, "once"}, {-1.0f, 0.0f, "--height-m"},
                            {0.0f, std::nanf(""), "--metres-per-unit"}}) {
    o.height_m = h, o.metres_per_unit = u;
    const Status st = bake_exemplar(scene, o, Parallel{}, r);
    CHECK(!st.ok());
    CHECK(st.message().find(what) != std::string::npos);
  }
}
