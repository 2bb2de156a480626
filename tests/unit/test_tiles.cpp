// Exemplar-scale volumes in tiles (runtime/generate/tiles): lattice builders
// against brute force, ownership against its definition, the frozen-content
// hooks of GCA and patch consistency, and tiled generation's independence of
// tile order, thread count and release/regeneration.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "eval/tile_seams.h"
#include "generate/gca/bundle_weights.h"
#include "generate/gca/generate.h"
#include "generate/patch/patch_consistency.h"
#include "generate/tiles/lattice.h"
#include "generate/tiles/ownership.h"
#include "generate/tiles/tile_state_codec.h"
#include "generate/tiles/tiled_generator.h"
#include "support/trained_bundle.h"
#include "support/voxel_fixtures.h"
#include "util/thread_pool.h"

using namespace exg;
using namespace exg::tiles;

TEST_CASE("tiles: box and surface-band lattices equal brute force; bad input is refused by name") {
  const float lo[3] = {-0.31f, 0.02f, 0.5f}, hi[3] = {0.4f, 0.13f, 0.77f};
  const float cs = 0.05f;
  LatticeCells box;
  REQUIRE(lattice_from_box(lo, hi, cs, box).ok());
  std::set<CellCoord> brute;
  for (int z = -40; z < 40; ++z)
    for (int y = -40; y < 40; ++y)
      for (int x = -40; x < 40; ++x) {
        const double c[3] = {(x + 0.5) * cs, (y + 0.5) * cs, (z + 0.5) * cs};
        bool in = true;
        for (int a = 0; a < 3; ++a) in &= c[a] >= lo[a] && c[a] <= hi[a];
        if (in) brute.insert({x, y, z});
      }
  CHECK(std::vector<CellCoord>(brute.begin(), brute.end()) == box.cells());
  std::vector<CellCoord> part;
  box.cells_in({-2, 0, 10}, {3, 2, 14}, part);
  std::vector<CellCoord> expected;
  for (const CellCoord& c : brute)
    if (c.x >= -2 && c.x < 3 && c.y >= 0 && c.y < 2 && c.z >= 10 && c.z < 14) expected.push_back(c);
  CHECK(part == expected);

  // A tilted quad y = 0.2 x + 0.1 z + 1 over [-1, 1]^2 in plan, two triangles; band 0.12 m.
  const std::vector<float> pos = {-1, 0.2f * -1 + 0.1f * -1 + 1, -1, 1, 0.2f * 1 + 0.1f * -1 + 1, -1,
                                  1, 0.2f * 1 + 0.1f * 1 + 1, 1, -1, 0.2f * -1 + 0.1f * 1 + 1, 1};
  const std::vector<uint32_t> idx = {0, 1, 2, 0, 2, 3};
  const float plo[2] = {-0.5f, -0.5f}, phi[2] = {0.5f, 0.5f};
  LatticeCells band;
  REQUIRE(lattice_from_surface_band(pos, idx, plo, phi, 0.12f, cs, band).ok());
  std::set<CellCoord> brute_band;
  for (int z = -20; z < 20; ++z)
    for (int x = -20; x < 20; ++x) {
      const double px = (x + 0.5) * cs, pz = (z + 0.5) * cs;
      if (px < -0.5 || px > 0.5 || pz < -0.5 || pz > 0.5) continue;
      const double h = 0.2 * px + 0.1 * pz + 1;
      for (int y = static_cast<int>(std::floor(h / cs)); y <= static_cast<int>(std::floor((h + 0.12) / cs)); ++y)
        brute_band.insert({x, y, z});
    }
  CHECK(band.size() == brute_band.size());
  size_t agree = 0;
  for (const CellCoord& c : band.cells()) agree += brute_band.count(c);
  // The band's heights are float, the brute force's double: a cell may differ where h / cs is within rounding of a boundary.
  CHECK(agree >= band.size() - 2);

  LatticeCells out;
  CHECK(lattice_from_box(lo, hi, 0.0f, out).message().find("cell size") != std::string::npos);
  const float nan3[3] = {NAN, 0, 0};
  CHECK(lattice_from_box(nan3, hi, cs, out).message().find("finite") != std::string::npos);
  CHECK(lattice_from_box(hi, lo, cs, out).message().find("upper corner") != std::string::npos);
  CHECK(lattice_from_box(lo, hi, cs, out, 10).message().find("limit") != std::string::npos);
  const float huge_lo[3] = {-4e6f, -4e6f, -4e6f}, huge_hi[3] = {4e6f, 4e6f, 4e6f};  // 5e20 cells (fuzz finding: a count beyond uint64)
  CHECK(lattice_from_box(huge_lo, huge_hi, 1.0f, out).message().find("over 10^18") != std::string::npos);
  const float far_hi[3] = {1e9f, 1, 1};
  CHECK(lattice_from_box(lo, far_hi, 1e-3f, out).message().find("beyond the lattice") != std::string::npos);
  CHECK(lattice_from_surface_band(pos, {0, 1, 9}, plo, phi, 0.1f, cs, out).message().find("past the last vertex") !=
        std::string::npos);
  const float away_lo[2] = {5, 5}, away_hi[2] = {6, 6};
  CHECK(lattice_from_surface_band(pos, idx, away_lo, away_hi, 0.1f, cs, out).message().find("covers no column") !=
        std::string::npos);
  // Sorted input is taken as it is; unsorted, repeated or far cells are refused.
  LatticeCells sorted;
  REQUIRE(sorted.assign_sorted({{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}).ok());
  CHECK(sorted.size() == 3);
  CHECK(sorted.assign_sorted({{0, 1, 0}, {1, 0, 0}}).message().find("sorted") != std::string::npos);
  CHECK(sorted.assign_sorted({{1, 0, 0}, {1, 0, 0}}).message().find("unique") != std::string::npos);
  CHECK(sorted.assign_sorted({{kMaxLatticeCoord + 1, 0, 0}}).message().find("beyond") != std::string::npos);
  CHECK(sorted.size() == 3);
}

TEST_CASE("tiles: a mesh's lattice (surface and solid) equals brute force for a box mesh; bad meshes are refused by name") {
  // An axis-aligned box mesh (12 triangles) off the cell boundaries, 1 cm cells, partly at negative coordinates.
  const float lo[3] = {-0.013f, 0.021f, 0.0315f}, hi[3] = {0.0972f, 0.0544f, 0.0838f}, cs = 0.01f;
  std::vector<float> pos;
  for (int c = 0; c < 8; ++c) pos.insert(pos.end(), {c & 1 ? hi[0] : lo[0], c & 2 ? hi[1] : lo[1], c & 4 ? hi[2] : lo[2]});
  const std::vector<uint32_t> idx = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                                     2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
  // Brute force: the cells whose closed boxes overlap the closed box hold its surface or lie inside it.
  int32_t a[3], b[3];
  for (int k = 0; k < 3; ++k) a[k] = int32_t(std::floor(lo[k] / cs)), b[k] = int32_t(std::floor(hi[k] / cs));
  std::vector<CellCoord> solid_brute, surface_brute;
  for (int32_t z = a[2]; z <= b[2]; ++z)
    for (int32_t y = a[1]; y <= b[1]; ++y)
      for (int32_t x = a[0]; x <= b[0]; ++x) {
        solid_brute.push_back({x, y, z});
        if (x == a[0] || x == b[0] || y == a[1] || y == b[1] || z == a[2] || z == b[2]) surface_brute.push_back({x, y, z});
      }
  std::sort(solid_brute.begin(), solid_brute.end());
  std::sort(surface_brute.begin(), surface_brute.end());
  LatticeCells solid, surface;
  REQUIRE(lattice_from_mesh(pos, idx, true, cs, solid).ok());
  REQUIRE(lattice_from_mesh(pos, idx, false, cs, surface).ok());
  CHECK(solid.cells() == solid_brute);
  CHECK(surface.cells() == surface_brute);
  CHECK(surface.size() < solid.size());

  LatticeCells out;
  CHECK(lattice_from_mesh(pos, idx, true, 0, out).message().find("cell size") != std::string::npos);
  CHECK(lattice_from_mesh({}, idx, true, cs, out).message().find("positions") != std::string::npos);
  std::vector<float> bad = pos;
  bad[4] = NAN;
  CHECK(lattice_from_mesh(bad, idx, true, cs, out).message().find("finite") != std::string::npos);
  CHECK(lattice_from_mesh(pos, {0, 1, 99}, true, cs, out).message().find("past the last vertex") != std::string::npos);
  CHECK(lattice_from_mesh(pos, idx, true, 1e-5f, out).message().find("more than 1023") != std::string::npos);
  CHECK(lattice_from_mesh(pos, idx, true, cs, out, 10).message().find("bounds hold") != std::string::npos);
  CHECK(lattice_from_mesh(pos, idx, false, cs, out, 10).message().find("limit") != std::string::npos);
}

TEST_CASE("tiles: the owner lookup equals its definition (highest colour among the tile and the neighbours within the band)") {
  const int32_t tf = 12, band = 3;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    std::set<CellCoord> listed;
    for (int32_t z = -2; z <= 2; ++z)
      for (int32_t y = -2; y <= 2; ++y)
        for (int32_t x = -2; x <= 2; ++x)
          if (splitmix64(seed * 1000 + static_cast<uint64_t>(x + 5 * y + 25 * z + 62)) % 3 != 0) listed.insert({x, y, z});
    listed.insert({0, 0, 0});
    const OwnerLookup lookup({0, 0, 0}, tf, band, [&](const CellCoord& c) { return listed.count(c) > 0; });
    size_t wrong = 0, owned = 0;
    for (int32_t z = -tf - 6; z < 2 * tf + 6; ++z)
      for (int32_t y = -tf - 6; y < 2 * tf + 6; ++y)
        for (int32_t x = -tf - 6; x < 2 * tf + 6; ++x) {
          const int32_t p[3] = {x, y, z};
          const CellCoord home{floor_div(x, tf), floor_div(y, tf), floor_div(z, tf)};
          bool has = listed.count(home) > 0;
          CellCoord best = home;
          if (has)
            for (const CellCoord& n : listed) {
              int32_t d = 0;  // Chebyshev distance from p to n's core
              for (int a = 0; a < 3; ++a) {
                const int32_t lo = (a == 0 ? n.x : a == 1 ? n.y : n.z) * tf;
                d = std::max(d, std::max(lo - p[a], p[a] - (lo + tf - 1)));
              }
              if (d >= 1 && d <= band && tile_colour(n) > tile_colour(best)) best = n;
            }
          CellCoord got;
          const bool found = lookup.owner(p, got);
          wrong += found != has || (has && got != best);
          owned += has && best != home;
        }
    CHECK(wrong == 0);
    CHECK(owned > 0);  // the case has bands owned by neighbours
  }
}

TEST_CASE("tiles: frozen voxels stay exactly as given through patch consistency; bad frozen input is refused") {
  const VoxelSet ex = test::random_voxels(14, 0.3f, 51, false);
  VoxelSet gen = test::random_voxels(14, 0.3f, 52, false);
  patch::ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  const size_t R = 14;
  patch::FrozenVoxels frozen;
  frozen.region.assign(R * R * R, 0);
  frozen.voxels.resolution = 14;
  for (uint32_t k = 0; k < R * R * R; ++k) {
    uint32_t c[3];
    VoxelSet::coords_of(k, 14, c);
    if (c[0] >= 9) frozen.region[k] = 1;  // the slab x >= 9
  }
  for (size_t i = 0; i < ex.size(); ++i)  // the exemplar's own content there
    if (frozen.region[ex.keys[i]]) {
      frozen.voxels.keys.push_back(ex.keys[i]);
      frozen.voxels.features.insert(frozen.voxels.features.end(), &ex.features[8 * i], &ex.features[8 * i + 8]);
    }
  for (patch::SearchMode mode : {patch::SearchMode::exact, patch::SearchMode::fast}) {
    patch::PatchParams p;
    p.mode = mode;
    p.frozen = &frozen;
    p.source_balance = 0.5f;
    VoxelSet out;
    std::vector<uint32_t> source;
    REQUIRE(patch::patch_consistency(patches, gen, p, Parallel{}, out, source).ok());
    VoxelSet inside;
    inside.resolution = 14;
    for (size_t i = 0; i < out.size(); ++i)
      if (frozen.region[out.keys[i]]) {
        inside.keys.push_back(out.keys[i]);
        inside.features.insert(inside.features.end(), &out.features[8 * i], &out.features[8 * i + 8]);
      }
    CHECK(inside.keys == frozen.voxels.keys);
    CHECK(inside.features == frozen.voxels.features);
  }
  patch::PatchParams p;
  VoxelSet out;
  std::vector<uint32_t> source;
  patch::FrozenVoxels bad = frozen;
  bad.region.pop_back();
  p.frozen = &bad;
  CHECK(patch::patch_consistency(patches, gen, p, Parallel{}, out, source).message().find("region mask") != std::string::npos);
  bad = frozen;
  bad.region[bad.voxels.keys[0]] = 0;
  CHECK(patch::patch_consistency(patches, gen, p, Parallel{}, out, source).message().find("outside the frozen region") !=
        std::string::npos);
}

TEST_CASE("tiles: a frozen GCA trajectory is the state in its region at every step; bad trajectories are refused") {
  Bundle bundle;
  REQUIRE(Bundle::load_file(test::tiny_trained_bundle(), BundleLoadOptions(), bundle).ok());
  gca::Weights w;
  REQUIRE(gca::weights_from_bundle(bundle, w).ok());
  VoxelSet cond;
  cond.resolution = 4;
  for (uint32_t k : {0u, 1u, 5u, 21u, 22u, 42u}) cond.keys.push_back(k);
  const uint32_t R = 16;
  gca::GenerateParams p;
  p.stochastic_steps = 3, p.mode_steps = 1;
  // A first run records the whole grid; a second, with another seed, is clamped to it in the half x < 8.
  gca::TrajectoryRecorder all;
  all.region.assign(static_cast<size_t>(R) * R * R, 1);
  p.record = &all;
  VoxelSet first;
  REQUIRE(gca::generate(w, cond, R, p, Parallel{}, first).ok());
  REQUIRE(all.steps.size() == 5);
  gca::FrozenTrajectory frozen;
  frozen.region.assign(all.region.size(), 0);
  for (uint32_t k = 0; k < R * R * R; ++k)
    if (k % R < 8) frozen.region[k] = 1;
  for (const gca::StateCells& st : all.steps) {
    gca::StateCells half;
    for (size_t i = 0; i < st.voxels.size(); ++i)
      if (st.voxels[i][0] < 8) {
        half.voxels.push_back(st.voxels[i]);
        half.features.insert(half.features.end(), &st.features[8 * i], &st.features[8 * i + 8]);
      }
    frozen.steps.push_back(half);
  }
  gca::TrajectoryRecorder second_rec;
  second_rec.region = frozen.region;
  p.seed = 99;
  p.frozen = &frozen;
  p.record = &second_rec;
  VoxelSet second;
  REQUIRE(gca::generate(w, cond, R, p, Parallel{}, second).ok());
  REQUIRE(second_rec.steps.size() == frozen.steps.size());
  for (size_t k = 0; k < frozen.steps.size(); ++k) {
    CHECK(second_rec.steps[k].voxels == frozen.steps[k].voxels);
    CHECK(second_rec.steps[k].features == frozen.steps[k].features);
  }
  gca::FrozenTrajectory bad = frozen;
  bad.steps.pop_back();
  p.record = nullptr;
  p.frozen = &bad;
  CHECK(gca::generate(w, cond, R, p, Parallel{}, second).message().find("one state per step") != std::string::npos);
  bad = frozen;
  bad.region.assign(bad.region.size(), 0);
  CHECK(gca::generate(w, cond, R, p, Parallel{}, second).message().find("outside the frozen region") != std::string::npos);
}

namespace {

// A thin slab across the corner where four tiles meet, from the tiny trained plant bundle.
struct TileCase {
  Bundle bundle;
  PreparedExemplar exemplar;
  LatticeCells cells;
  GenerationConfig config;
  TileCase() {
    REQUIRE(Bundle::load_file(test::tiny_trained_bundle(), BundleLoadOptions(), bundle).ok());
    REQUIRE(exemplar.prepare(bundle, Parallel{}).ok());
    const uint32_t T = exemplar.coarse_resolution();
    std::vector<CellCoord> c;
    for (int32_t z = static_cast<int32_t>(T) - 5; z < static_cast<int32_t>(T) + 5; ++z)
      for (int32_t x = static_cast<int32_t>(T) - 5; x < static_cast<int32_t>(T) + 5; ++x)
        for (int32_t y = 0; y < 2; ++y) c.push_back({x, y, z});
    REQUIRE(cells.assign(c).ok());
    config.search = patch::SearchMode::fast;
    config.seed = 3;
  }
};

uint64_t digest_of(const TiledGenerator& g) {
  uint64_t d = 0;
  for (const CellCoord& t : g.tiles()) {
    const TileResult* r = g.find(t);
    REQUIRE(r != nullptr);
    d = d * 0x100000001B3ull ^ voxel_digest(r->core.voxels);
    for (uint32_t s : r->core.source) d = d * 31 + s;
    for (const CoreVoxels& piece : r->claimed) {
      d = d * 0x100000001B3ull ^ voxel_digest(piece.voxels);
      for (uint32_t s : piece.source) d = d * 31 + s;
    }
  }
  return d;
}

}  // namespace

TEST_CASE("tiles: the same bytes in any tile order, with 1 and 2 threads, and after release and regeneration") {
  TileCase tc;
  TiledGenerator a;
  REQUIRE(a.init(tc.exemplar, tc.cells, tc.config).ok());
  REQUIRE(a.tiles().size() == 4);
  REQUIRE(a.generate_all(Parallel{}).ok());
  const uint64_t reference = digest_of(a);
  for (const CellCoord& t : a.tiles()) CHECK(a.find(t)->core.voxels.size() > 0);

  ThreadPool pool(2);
  TiledGenerator b;
  REQUIRE(b.init(tc.exemplar, tc.cells, tc.config).ok());
  std::vector<CellCoord> order = b.tiles();
  std::reverse(order.begin(), order.end());  // the highest colour first: its dependencies come along
  REQUIRE(b.generate_tile(order[0], pool.parallel()).ok());
  CHECK(b.held() == 4);
  CHECK(digest_of(b) == reference);

  // Released tiles regenerate to the same result, in another order.
  for (const CellCoord& t : order) b.release(t);
  CHECK(b.held() == 0);
  for (size_t i = order.size(); i-- > 0;) REQUIRE(b.generate_tile(order[i], Parallel{}).ok());
  CHECK(digest_of(b) == reference);

  // Every fine position of the field comes from exactly one tile: the owned parts add up to the final cores.
  size_t owned = 0, final_total = 0;
  for (const CellCoord& t : a.tiles()) {
    GaussianScene part;
    REQUIRE(a.assemble_tile(t, 0.01f, part).ok());
    owned += part.size();
    CoreVoxels core;
    REQUIRE(a.final_core(t, core).ok());
    const GaussianBankView& bank = tc.bundle.bank();
    for (uint32_t s : core.source) final_total += bank.cell_offsets[s + 1] - bank.cell_offsets[s];
  }
  CHECK(owned == final_total);
  TileSeamReport seams;
  REQUIRE(measure_tile_seams(tc.exemplar, a, tc.cells, tc.config.feature_weight, 2, Parallel{}, seams).ok());
  CHECK(seams.border.voxels > 0);
  CHECK(seams.inside.voxels > 0);

  // Refused: a tile the volume does not have, a final core whose owners are missing, a margin as large as a tile.
  CHECK(b.generate_tile({9, 9, 9}, Parallel{}).message().find("holds no cell") != std::string::npos);
  TiledGenerator c;
  REQUIRE(c.init(tc.exemplar, tc.cells, tc.config).ok());
  REQUIRE(c.generate_tile(c.tiles()[0], Parallel{}).ok());
  CoreVoxels core;
  CHECK(c.final_core(c.tiles()[0], core).message().find("not generated") != std::string::npos);
  TileParams too_wide;
  too_wide.margin = tc.exemplar.coarse_resolution();
  CHECK(c.init(tc.exemplar, tc.cells, tc.config, too_wide).message().find("margin") != std::string::npos);
}

TEST_CASE("tiles: a tile's generator state survives its cache entry exactly; truncated, damaged and foreign entries are refused by name") {
  TileCase tc;
  TiledGenerator g;
  REQUIRE(g.init(tc.exemplar, tc.cells, tc.config).ok());
  REQUIRE(g.generate_all(Parallel{}).ok());
  const CellCoord t = g.tiles().back();  // the highest colour: it claims bands in its neighbours
  const TileResult& r = *g.find(t);
  REQUIRE(!r.claimed.empty());
  REQUIRE(!r.trajectory.empty());
  const CacheKey key = tile_state_key(CacheKey{1, 2});
  CHECK(!(key == CacheKey{1, 2}));
  const std::vector<uint8_t> bytes = encode_tile_state(key, r);
  TileResult back;
  REQUIRE(decode_tile_state(key, t, bytes.data(), bytes.size(), back).ok());
  // Adopted by a fresh generator, it gives the same digest as generating it.
  TiledGenerator h;
  REQUIRE(h.init(tc.exemplar, tc.cells, tc.config).ok());
  for (const CellCoord& u : g.tiles()) {
    TileResult copy;
    const std::vector<uint8_t> b = encode_tile_state(key, *g.find(u));
    REQUIRE(decode_tile_state(key, u, b.data(), b.size(), copy).ok());
    REQUIRE(h.adopt(std::move(copy)).ok());
  }
  CHECK(h.generated_count() == 0);
  CHECK(digest_of(h) == digest_of(g));
  CHECK(back.ms == r.ms);
  CHECK(back.window_voxels == r.window_voxels);
  // Refusals, each named; truncation at every 997th length and bit flips across the entry.
  auto refused = [&](const std::vector<uint8_t>& b, const char* says) {
    TileResult x;
    const Status st = decode_tile_state(key, t, b.data(), b.size(), x);
    CHECK_MESSAGE(!st.ok(), says);
    CHECK_MESSAGE(st.message().find(says) != std::string::npos, st.message());
  };
  for (size_t n = 0; n < bytes.size(); n += 997) refused(std::vector<uint8_t>(bytes.begin(), bytes.begin() + n), "tile state entry");
  for (size_t at = 0; at < bytes.size(); at += bytes.size() / 13 + 1) {
    std::vector<uint8_t> flipped = bytes;
    flipped[at] ^= 0x10;
    refused(flipped, "tile state entry");
  }
  TileResult x;
  CHECK(decode_tile_state(CacheKey{3, 4}, t, bytes.data(), bytes.size(), x).message().find("another key") != std::string::npos);
  CHECK(decode_tile_state(key, {t.x + 5, t.y, t.z}, bytes.data(), bytes.size(), x).message().find("another tile") != std::string::npos);
  TileResult far;
  far.tile = far.core.tile = {9, 9, 9};
  CHECK(h.adopt(far).message().find("holds no cell") != std::string::npos);
}

TEST_CASE("tiles: edited cells release exactly the tiles they change; the rest stay valid and the field equals a fresh one") {
  TileCase tc;
  const int32_t T = static_cast<int32_t>(tc.exemplar.coarse_resolution());
  // A strip of four tiles along x, 4 cells deep in z, 2 high.
  std::vector<CellCoord> strip;
  for (int32_t z = 0; z < 4; ++z)
    for (int32_t y = 0; y < 2; ++y)
      for (int32_t x = 0; x < 4 * T; ++x) strip.push_back({x, y, z});
  LatticeCells cells;
  REQUIRE(cells.assign(strip).ok());
  TiledGenerator g;
  REQUIRE(g.init(tc.exemplar, cells, tc.config).ok());
  REQUIRE(g.tiles().size() == 4);
  REQUIRE(g.generate_all(Parallel{}).ok());
  REQUIRE(g.margin() < static_cast<uint32_t>(T));

  // Removing cells at the strip's start, farther than the margin from tile 1:
  // only tile 0's window holds them; tile 1 (colour 1) continues tile 0 (colour
  // 0) and nothing continues tile 1, so exactly tiles 0 and 1 change.
  std::vector<CellCoord> removed, changed;
  for (int32_t x = 0; x < 3; ++x) removed.push_back({x, 0, 0});
  std::map<CellCoord, std::vector<int32_t>> records;  // the cache's view: what each tile depends on
  for (const CellCoord& t : g.tiles()) g.dependency_record(t, records[t]);
  REQUIRE(g.edit_cells(removed, false, changed).ok());
  // A tile's dependency record changes exactly when the edit changes the tile.
  for (const CellCoord& t : g.tiles()) {
    std::vector<int32_t> now;
    g.dependency_record(t, now);
    const bool was_changed = std::find(changed.begin(), changed.end(), t) != changed.end();
    CHECK_MESSAGE((now != records[t]) == was_changed, t.x << "," << t.y << "," << t.z);
  }
  CHECK(changed == std::vector<CellCoord>{{0, 0, 0}, {1, 0, 0}});
  CHECK(g.find({0, 0, 0}) == nullptr);
  CHECK(g.find({1, 0, 0}) == nullptr);
  CHECK(g.find({2, 0, 0}) != nullptr);  // kept, not regenerated
  CHECK(g.find({3, 0, 0}) != nullptr);
  CHECK(g.cells().size() == strip.size() - 3);
  // Removing them again changes nothing.
  REQUIRE(g.edit_cells(removed, false, changed).ok());
  CHECK(changed.empty());

  // Adding cells above tile 2 makes a new tile (2, 1, 0): it and its neighbours change, and what continues them.
  std::vector<CellCoord> added;
  for (int32_t x = 2 * T + 2; x < 2 * T + 6; ++x) added.push_back({x, T, 1});
  for (const CellCoord& t : g.tiles()) g.dependency_record(t, records[t]);
  REQUIRE(g.edit_cells(added, true, changed).ok());
  CHECK(g.has_tile({2, 1, 0}));
  for (const CellCoord& t : g.tiles()) {
    if (!records.count(t)) continue;  // new
    std::vector<int32_t> now;
    g.dependency_record(t, now);
    const bool was_changed = std::find(changed.begin(), changed.end(), t) != changed.end();
    CHECK_MESSAGE((now != records[t]) == was_changed, t.x << "," << t.y << "," << t.z);
  }
  CHECK(std::find(changed.begin(), changed.end(), CellCoord{2, 1, 0}) != changed.end());
  CHECK(std::find(changed.begin(), changed.end(), CellCoord{2, 0, 0}) != changed.end());
  for (const CellCoord& t : changed) CHECK(g.find(t) == nullptr);

  // Regenerated where needed, the field is the one a generator built on the edited cells makes.
  REQUIRE(g.generate_all(Parallel{}).ok());
  std::vector<CellCoord> edited = strip;
  edited.erase(edited.begin(), edited.begin() + 3);  // (0..2, 0, 0) come first in (z, y, x) order
  edited.insert(edited.end(), added.begin(), added.end());
  LatticeCells final_cells;
  REQUIRE(final_cells.assign(edited).ok());
  CHECK(final_cells.cells() == g.cells().cells());
  TiledGenerator fresh;
  REQUIRE(fresh.init(tc.exemplar, final_cells, tc.config).ok());
  REQUIRE(fresh.generate_all(Parallel{}).ok());
  CHECK(fresh.tiles() == g.tiles());
  CHECK(digest_of(fresh) == digest_of(g));

  // Refused, changing nothing: an edit that empties the volume, a cell beyond the lattice's range.
  const size_t before = g.cells().size(), held = g.held();
  CHECK(g.edit_cells(g.cells().cells(), false, changed).message().find("last cell") != std::string::npos);
  CHECK(g.edit_cells({{kMaxLatticeCoord + 1, 0, 0}}, true, changed).message().find("beyond") != std::string::npos);
  CHECK(g.cells().size() == before);
  CHECK(g.held() == held);
}

TEST_CASE("tiles: excellgen tiles refuses bad volumes and bundles without a physical scale by name") {
  const std::string bundle = test::tiny_trained_bundle();
  const std::string terrain = std::string(EXG_SHARED_DATA) + "/meshes/terrain.glb";
  struct Case {
    std::string args, says;
  };
  const Case cases[] = {
      {bundle + " --box 0,0,0,1,1,1 --out /tmp/exg_test_tiles.ply", "physical scale"},
      {bundle + " --metres-per-unit 0.4 --out /tmp/exg_test_tiles.ply", "one of --box, --band or --mesh"},
      {bundle + " --metres-per-unit 0.4 --box 0,0,0,1,1,1 --band " + terrain + ",0.1 --out /tmp/exg_test_tiles.ply",
       "one of --box, --band or --mesh"},
      {bundle + " --metres-per-unit 0.4 --mesh /nonexistent.glb --out /tmp/exg_test_tiles.ply", "nonexistent"},
      {bundle + " --metres-per-unit 0.001 --mesh " + terrain + " --out /tmp/exg_test_tiles.ply", "more than 1023"},
      {bundle + " --metres-per-unit 0.4 --band " + terrain + ",abc --out /tmp/exg_test_tiles.ply", "is not a number"},
      {bundle + " --metres-per-unit 0.4 --band " + terrain + ",0.1,1,2 --out /tmp/exg_test_tiles.ply", "--band must be"},
      {bundle + " --metres-per-unit 0.4 --band /nonexistent.glb,0.1 --out /tmp/exg_test_tiles.ply", "nonexistent"},
      {bundle + " --metres-per-unit 0.4 --box 1,0,0,0,1,1 --out /tmp/exg_test_tiles.ply", "upper corner"},
      {bundle + " --metres-per-unit -1 --box 0,0,0,1,1,1 --out /tmp/exg_test_tiles.ply", "--metres-per-unit must be"},
      {bundle + " --metres-per-unit 0.4 --box 0,0,0,1,1,1 --margin 16 --out /tmp/exg_test_tiles.ply", "margin"},
      {bundle + " --metres-per-unit 0.4 --box 0,0,0,1,1,1 --order sideways --out /tmp/exg_test_tiles.ply", "--order"},
  };
  for (const Case& c : cases) {
    const test::RunResult r = test::run_cli("tiles " + c.args);
    CHECK_MESSAGE(r.exit_code == 1, c.args);
    CHECK_MESSAGE(r.out.find(c.says) != std::string::npos, std::string(c.args + " -> " + r.out));
  }
}
