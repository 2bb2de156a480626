// Patch consistency: the exact search against a brute-force oracle, the voting
// rule against an independent recomputation, PatchMatch against exact, and
// determinism across thread counts.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <map>
#include <set>

#include "bake/bundle_file.h"
#include "core/cpu_dispatch.h"
#include "core/random.h"
#include "reference/diagnostics/fast_exact_gap.h"
#include "generate/gca/bundle_weights.h"
#include "generate/patch/patch_consistency.h"
#include "support/plant_fixture.h"
#include "support/voxel_fixtures.h"
#include "util/thread_pool.h"

using namespace exg;
using namespace exg::patch;
using exg::test::random_voxels;

namespace {

// Brute force straight from the definition: dense loops over the 125 cells of
// both patches, cells looked up in std::map, the sum in ascending cell order.
struct Oracle {
  const VoxelSet& set;
  // Per voxel, per patch cell: the neighbour's features or null, looked up once in a std::map.
  std::vector<std::array<const float*, kPatchCells>> cells;
  explicit Oracle(const VoxelSet& s) : set(s), cells(s.size()) {
    std::map<std::array<int, 3>, size_t> where;
    for (size_t i = 0; i < s.size(); ++i) {
      uint32_t c[3];
      VoxelSet::coords_of(s.keys[i], s.resolution, c);
      where[{static_cast<int>(c[0]), static_cast<int>(c[1]), static_cast<int>(c[2])}] = i;
    }
    for (size_t i = 0; i < s.size(); ++i) {
      uint32_t c[3];
      VoxelSet::coords_of(s.keys[i], s.resolution, c);
      for (int cell = 0; cell < kPatchCells; ++cell) {
        int u[3];
        patch_offset(cell, u);
        auto it = where.find({static_cast<int>(c[0]) + u[0], static_cast<int>(c[1]) + u[1], static_cast<int>(c[2]) + u[2]});
        cells[i][static_cast<size_t>(cell)] = it == where.end() ? nullptr : &s.features[8 * it->second];
      }
    }
  }
  const float* at(size_t i, int cell) const { return cells[i][static_cast<size_t>(cell)]; }
};

float oracle_distance(const Oracle& e, size_t ie, const Oracle& g, size_t ig, float w) {
  // Independent of the searches' bit masks and index tables; the same summation
  // order as FeatureSum (alternating accumulators over co-occupied cells).
  float lanes[2][8] = {};
  int co = 0, cells = 0;
  for (int c = 0; c < kPatchCells; ++c) {
    const float* a = e.at(ie, c);
    const float* b = g.at(ig, c);
    cells += (a != nullptr) + (b != nullptr);
    if (!a || !b) continue;
    for (int k = 0; k < 8; ++k) lanes[co % 2][k] += a[k] * b[k];
    ++co;
  }
  float s = 0;
  for (int k = 0; k < 8; ++k) s += lanes[0][k] + lanes[1][k];
  return distance_from_terms(co, cells, s, w);
}

void oracle_argmin(const Oracle& e, const Oracle& g, size_t ig, float w, uint32_t& arg, float& best) {
  best = 1e30f;
  arg = 0;
  for (size_t ie = 0; ie < e.set.size(); ++ie) {
    const float d = oracle_distance(e, ie, g, ig, w);
    if (d < best) best = d, arg = static_cast<uint32_t>(ie);
  }
}


const VoxelSet& plant_fine() {
  static VoxelSet fine = [] {
    static std::vector<uint8_t> bytes = serialize_bundle(test::plant_bake().contents);
    Bundle b;
    REQUIRE(Bundle::load_memory(bytes.data(), bytes.size(), "plant", BundleLoadOptions(), b).ok());
    VoxelSet v;
    REQUIRE(gca::exemplar_level(b, 64, v).ok());
    return v;
  }();
  return fine;
}

// The plant's voxels moved by (1, 0, 1) with every 7th dropped: a generated set
// that is close to, but not a copy of, the exemplar.
VoxelSet perturbed(const VoxelSet& ex) {
  VoxelSet g;
  g.resolution = ex.resolution;
  for (size_t i = 0; i < ex.size(); ++i) {
    if (i % 7 == 3) continue;
    uint32_t c[3];
    VoxelSet::coords_of(ex.keys[i], ex.resolution, c);
    if (c[0] + 1 >= ex.resolution || c[2] + 1 >= ex.resolution) continue;
    g.keys.push_back(VoxelSet::key_of(c[0] + 1, c[1], c[2] + 1, ex.resolution));
    g.features.insert(g.features.end(), &ex.features[8 * i], &ex.features[8 * i + 8]);
  }
  std::vector<size_t> order(g.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return g.keys[a] < g.keys[b]; });
  VoxelSet s;
  s.resolution = g.resolution;
  for (size_t i : order) {
    s.keys.push_back(g.keys[i]);
    s.features.insert(s.features.end(), &g.features[8 * i], &g.features[8 * i + 8]);
  }
  return s;
}

}  // namespace

TEST_CASE("patch: the exact search equals brute force on random small cases, ties to the lower index") {
  for (uint32_t seed = 1; seed <= 6; ++seed) {
    const VoxelSet ex = random_voxels(10, 0.25f + 0.1f * static_cast<float>(seed % 3), seed, seed == 4);
    const VoxelSet gen = random_voxels(10, 0.3f, seed + 100, false);
    DenseIndex ei, gi;
    const PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
    std::vector<uint32_t> match;
    std::vector<float> dist;
    SearchStats stats;
    const float w = seed == 5 ? 0.2f : 0.5f;
    REQUIRE(search_exact(ep, gp, w, Parallel{}, match, dist, &stats).ok());
    // Hints of any quality (random, "none", out of range) only change the speed.
    std::vector<uint32_t> hint(gen.size()), hinted_match;
    std::vector<float> hinted_dist;
    for (size_t g = 0; g < gen.size(); ++g)
      hint[g] = g % 5 == 0 ? 0xFFFFFFFFu : static_cast<uint32_t>(splitmix64(seed * 977 + g) % (ex.size() + 3));
    REQUIRE(search_exact(ep, gp, w, Parallel{}, hinted_match, hinted_dist, nullptr, nullptr, &hint).ok());
    const Oracle eo(ex), go(gen);
    size_t wrong = 0, wrong_hinted = 0;
    for (size_t g = 0; g < gen.size(); ++g) {
      uint32_t arg;
      float best;
      oracle_argmin(eo, go, g, w, arg, best);
      wrong += (arg != match[g] || best != dist[g]);
      wrong_hinted += (arg != hinted_match[g] || best != hinted_dist[g]);
    }
    CHECK(wrong == 0);
    CHECK(wrong_hinted == 0);
  }
}

// Coarse context straight from the definition: the coarse cells of the set
// in a std::set, then each voxel's 27 neighbours looked up in it.
std::vector<uint32_t> oracle_context(const VoxelSet& s, uint32_t cell) {
  std::set<std::array<int, 3>> coarse;
  for (uint32_t k : s.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, s.resolution, c);
    coarse.insert({static_cast<int>(c[0] / cell), static_cast<int>(c[1] / cell), static_cast<int>(c[2] / cell)});
  }
  std::vector<uint32_t> out;
  for (uint32_t k : s.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, s.resolution, c);
    uint32_t bits = 0;
    int bit = 0;
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx, ++bit)
          if (coarse.count({static_cast<int>(c[0] / cell) + dx, static_cast<int>(c[1] / cell) + dy,
                            static_cast<int>(c[2] / cell) + dz}))
            bits |= 1u << bit;
    out.push_back(bits);
  }
  return out;
}

TEST_CASE("patch: coarse context signatures and term match their definition") {
  const VoxelSet s = random_voxels(16, 0.05f, 3, false);
  CoarseOccupancy coarse;
  coarse.build(s, 4);
  std::vector<uint32_t> sig;
  context_signatures(s, coarse, sig);
  CHECK(sig == oracle_context(s, 4));
  CHECK(context_term(0x7u, 0x7u, 0.5f) == 0.0f);                   // the same context
  CHECK(context_term(0x3u, 0xCu, 0.5f) == 0.5f);                   // disjoint
  CHECK(context_term(0u, 0u, 0.5f) == 0.0f);                       // both empty
  CHECK(context_term(0x7u, 0x1Fu, 1.0f) == doctest::Approx(1.0f - 6.0f / 8.0f));  // 3 and 5 cells, 3 shared
  // A set whose voxels all sit in one coarse cell: only the centre bit (13).
  VoxelSet one;
  one.resolution = 16;
  one.keys = {VoxelSet::key_of(5, 5, 5, 16), VoxelSet::key_of(6, 7, 4, 16)};
  one.features.assign(16, 0.5f);
  coarse.build(one, 4);
  context_signatures(one, coarse, sig);
  CHECK(sig == std::vector<uint32_t>{1u << 13, 1u << 13});
}

TEST_CASE("patch: with coarse context the exact search equals brute force, and the fast search reports its distances") {
  for (uint32_t seed = 1; seed <= 4; ++seed) {
    const VoxelSet ex = random_voxels(12, 0.2f + 0.1f * static_cast<float>(seed % 3), seed, seed == 3);
    const VoxelSet gen = random_voxels(12, 0.25f, seed + 50, false);
    DenseIndex ei, gi;
    PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
    ep.context = oracle_context(ex, 4);
    gp.context = oracle_context(gen, 4);
    const float w = seed == 2 ? 0.2f : 0.5f;
    std::vector<uint32_t> match, fast_match;
    std::vector<float> dist, fast_dist;
    REQUIRE(search_exact(ep, gp, w, Parallel{}, match, dist).ok());
    REQUIRE(search_fast(ep, ei, gp, gi, w, FastSearchParams(), 1, Parallel{}, fast_match, fast_dist).ok());
    const Oracle eo(ex), go(gen);
    size_t wrong = 0, wrong_fast = 0, changed = 0;
    for (size_t g = 0; g < gen.size(); ++g) {
      float best = 1e30f, plain_best = 1e30f;
      uint32_t arg = 0, plain_arg = 0;
      for (size_t e = 0; e < ex.size(); ++e) {
        const float plain = oracle_distance(eo, e, go, g, w);
        const float d = plain + context_term(ep.context[e], gp.context[g], 1.0f - w);
        if (d < best) best = d, arg = static_cast<uint32_t>(e);
        if (plain < plain_best) plain_best = plain, plain_arg = static_cast<uint32_t>(e);
      }
      wrong += (arg != match[g] || best != dist[g]);
      wrong_fast += fast_dist[g] != oracle_distance(eo, fast_match[g], go, g, w) +
                                        context_term(ep.context[fast_match[g]], gp.context[g], 1.0f - w);
      changed += arg != plain_arg;
    }
    CHECK(wrong == 0);
    CHECK(wrong_fast == 0);
    CHECK(changed > 0);  // the term does change matches here, so the comparison means something
  }
  // Signatures of the wrong length are refused.
  const VoxelSet ex = random_voxels(8, 0.3f, 9, false);
  DenseIndex ei;
  PatchSet ep = test::patch_set_of(ex, ei);
  ep.context.assign(ex.size() + 1, 0);
  std::vector<uint32_t> match;
  std::vector<float> dist;
  const Status st = search_exact(ep, ep, 0.5f, Parallel{}, match, dist);
  CHECK(st.code() == StatusCode::invalid_argument);
  CHECK(st.message().find("context") != std::string::npos);
}

TEST_CASE("patch: consistency refuses a context cell the exemplar patches were not built with") {
  const VoxelSet ex = random_voxels(12, 0.3f, 5, false);
  ExemplarPatches plain, with_context;
  REQUIRE(plain.build(ex, Parallel{}).ok());
  REQUIRE(with_context.build(ex, Parallel{}, 4).ok());
  PatchParams p;
  p.context_cell = 4;
  VoxelSet out;
  std::vector<uint32_t> source;
  const Status st = patch_consistency(plain, ex, p, Parallel{}, out, source);
  CHECK(st.code() == StatusCode::invalid_argument);
  CHECK(st.message().find("context cell 0") != std::string::npos);
  REQUIRE(patch_consistency(with_context, ex, p, Parallel{}, out, source).ok());
  CHECK(out.size() > 0);
}

TEST_CASE("patch: the exact search equals brute force on the plant (sampled queries)") {
  const VoxelSet& ex = plant_fine();
  REQUIRE(ex.size() > 5000);
  const VoxelSet gen = perturbed(ex);
  DenseIndex ei, gi;
  const PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
  ThreadPool pool(2);
  std::vector<uint32_t> match;
  std::vector<float> dist;
  SearchStats stats;
  REQUIRE(search_exact(ep, gp, 0.5f, pool.parallel(), match, dist).ok());
  // As patch consistency runs it: PatchMatch's matches as hints.
  std::vector<uint32_t> hint, hinted_match;
  std::vector<float> fast_dist, hinted_dist;
  REQUIRE(search_fast(ep, ei, gp, gi, 0.5f, FastSearchParams(), 0, pool.parallel(), hint, fast_dist).ok());
  REQUIRE(search_exact(ep, gp, 0.5f, pool.parallel(), hinted_match, hinted_dist, &stats, nullptr, &hint).ok());
  MESSAGE("plant: " << gen.size() << " queries x " << ex.size() << " patches, scored "
                    << 100.0 * static_cast<double>(stats.pairs_scored) / static_cast<double>(stats.pairs_bounded) << "% of pairs");
  CHECK(hinted_match == match);
  CHECK(hinted_dist == dist);
  const Oracle eo(ex), go(gen);
  size_t wrong = 0;
  for (size_t g = 0; g < gen.size(); g += gen.size() / 40) {
    uint32_t arg;
    float best;
    oracle_argmin(eo, go, g, 0.5f, arg, best);
    wrong += (arg != match[g] || best != dist[g]);
  }
  CHECK(wrong == 0);
  CHECK(stats.pairs_scored < stats.pairs_bounded / 10);  // the co-occupancy bound prunes most pairs
}

// The plant's patches and a perturbed copy's, as both searches take them.
struct PlantSearchSets {
  const VoxelSet& ex = plant_fine();
  const VoxelSet gen = perturbed(ex);
  DenseIndex ei, gi;
  const PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
};

// Runs `search` once per kernel form this CPU has, baseline first; returns the forms run.
template <class F>
std::vector<int> for_each_kernel_form(F&& search) {
  std::vector<int> levels;
  for (int level : {0, 1}) {
    set_hot_kernel_level(level);
    if (hot_kernel_level() != level) continue;  // the CPU lacks that form
    levels.push_back(level);
    search();
  }
  set_hot_kernel_level(-1);
  return levels;
}

TEST_CASE("patch: the exact search's baseline and AVX2-class kernels give the same bits on the plant") {
  const PlantSearchSets sets;
  ThreadPool pool(2);
  std::vector<std::vector<uint32_t>> matches;
  std::vector<std::vector<float>> dists;
  const std::vector<int> levels = for_each_kernel_form([&] {
    matches.emplace_back();
    dists.emplace_back();
    REQUIRE(search_exact(sets.ep, sets.gp, 0.5f, pool.parallel(), matches.back(), dists.back()).ok());
  });
  MESSAGE("kernel forms this CPU runs: " << levels.size());
  REQUIRE(!levels.empty());
  CHECK(levels[0] == 0);
  for (size_t i = 1; i < levels.size(); ++i) {
    CHECK(matches[i] == matches[0]);
    CHECK(std::memcmp(dists[i].data(), dists[0].data(), dists[0].size() * sizeof(float)) == 0);
  }
}

TEST_CASE("patch: the fast search's baseline and AVX2-class rounds give the same bits on the plant") {
  const PlantSearchSets sets;
  ThreadPool pool(2);
  std::vector<std::vector<uint32_t>> matches;
  std::vector<std::vector<float>> dists;
  std::vector<float> scale(sets.ex.size());
  for (size_t e = 0; e < scale.size(); ++e) scale[e] = 1.0f + 0.01f * static_cast<float>(e % 7);
  const std::vector<float>* no_scale = nullptr;
  const std::vector<float>* with_scale = &scale;
  const std::vector<int> levels = for_each_kernel_form([&] {
    for (const std::vector<float>* sc : {no_scale, with_scale}) {
      matches.emplace_back();
      dists.emplace_back();
      REQUIRE(search_fast(sets.ep, sets.ei, sets.gp, sets.gi, 0.5f, FastSearchParams(), 3, pool.parallel(),
                          matches.back(), dists.back(), nullptr, sc).ok());
    }
  });
  REQUIRE(!levels.empty());
  CHECK(levels[0] == 0);
  for (size_t i = 2; i < matches.size(); ++i) {  // the same scale (i % 2) under each form
    CHECK(matches[i] == matches[i % 2]);
    CHECK(std::memcmp(dists[i].data(), dists[i % 2].data(), dists[i % 2].size() * sizeof(float)) == 0);
  }
  CHECK(matches[0] != matches[1]);  // the scales change the ranking, so both paths ran
}

TEST_CASE("patch: voting follows the majority and mean rule (independent recomputation)") {
  const VoxelSet ex = random_voxels(12, 0.35f, 7, false);
  const VoxelSet gen = random_voxels(12, 0.3f, 8, false);
  ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  // One voting iteration; the output geometry is that vote.
  PatchParams p;
  p.iterations = 1;
  p.vote_iterations = 1;
  VoxelSet out;
  std::vector<uint32_t> source;
  REQUIRE(patch_consistency(patches, gen, p, Parallel{}, out, source).ok());
  // The matches of the first iteration, then a scatter-style vote over std::map.
  DenseIndex ei, gi;
  const PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
  std::vector<uint32_t> match;
  std::vector<float> dist;
  REQUIRE(search_exact(ep, gp, 0.5f, Parallel{}, match, dist).ok());
  const Oracle eo(ex);
  struct Tally { int votes = 0, occupied = 0; double sum[8] = {0, 0, 0, 0, 0, 0, 0, 0}; };
  std::map<uint32_t, Tally> tally;
  const int R = static_cast<int>(gen.resolution);
  auto near_gca = [&](int x, int y, int z) {
    for (const auto& o : std::vector<std::array<int, 3>>{{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}}) {
      const int a = x + o[0], b = y + o[1], c = z + o[2];
      if (a >= 0 && b >= 0 && c >= 0 && a < R && b < R && c < R &&
          gen.contains(VoxelSet::key_of(static_cast<uint32_t>(a), static_cast<uint32_t>(b), static_cast<uint32_t>(c), gen.resolution)))
        return true;
    }
    return false;
  };
  for (size_t g = 0; g < gen.size(); ++g) {
    uint32_t c[3];
    VoxelSet::coords_of(gen.keys[g], gen.resolution, c);
    for (int cell = 0; cell < kPatchCells; ++cell) {
      int u[3];
      patch_offset(cell, u);
      const int x = static_cast<int>(c[0]) + u[0], y = static_cast<int>(c[1]) + u[1], z = static_cast<int>(c[2]) + u[2];
      if (x < 0 || y < 0 || z < 0 || x >= R || y >= R || z >= R || !near_gca(x, y, z)) continue;
      Tally& t = tally[VoxelSet::key_of(static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z), gen.resolution)];
      ++t.votes;
      if (const float* f = eo.at(match[g], cell)) {
        ++t.occupied;
        for (int k = 0; k < 8; ++k) t.sum[k] += f[k];
      }
    }
  }
  std::vector<uint32_t> expect_keys;
  std::vector<float> expect_features;
  for (const auto& [key, t] : tally)
    if (2 * t.occupied > t.votes) {
      expect_keys.push_back(key);
      for (int k = 0; k < 8; ++k) expect_features.push_back(static_cast<float>(t.sum[k] / t.votes));
    }
  REQUIRE(out.keys == expect_keys);
  REQUIRE(out.features.size() == expect_features.size());
  double worst = 0;
  for (size_t i = 0; i < expect_features.size(); ++i)
    worst = std::max(worst, static_cast<double>(std::fabs(out.features[i] - expect_features[i])));
  CHECK(worst < 1e-5);
}

TEST_CASE("patch: a copy of the exemplar is its own consistent result") {
  const VoxelSet ex = random_voxels(12, 0.4f, 21, false);
  ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  VoxelSet out;
  std::vector<uint32_t> source;
  PatchStats stats;
  REQUIRE(patch_consistency(patches, ex, PatchParams(), Parallel{}, out, source, &stats).ok());
  CHECK(out.keys == ex.keys);
  // Every patch is its own unique best match (random features: no other patch ties).
  size_t self = 0;
  for (size_t i = 0; i < source.size(); ++i) self += source[i] == i;
  CHECK(self == source.size());
  CHECK(stats.iteration_ms.size() == 7);
}

TEST_CASE("patch: PatchMatch is close to exact on the plant and identical with 1 and 2 threads") {
  const VoxelSet& ex = plant_fine();
  const VoxelSet gen = perturbed(ex);
  ExemplarPatches patches;
  ThreadPool pool(2);
  REQUIRE(patches.build(ex, pool.parallel()).ok());
  PatchParams p;
  p.mode = SearchMode::fast;
  FastExactGap gap;
  p.observer = fast_exact_gap_observer(gap);
  VoxelSet a, b;
  std::vector<uint32_t> sa, sb;
  PatchStats stats;
  REQUIRE(patch_consistency(patches, gen, p, pool.parallel(), a, sa, &stats).ok());
  CHECK(gap.iterations == p.iterations);
  p.observer = MatchObserver();
  REQUIRE(patch_consistency(patches, gen, p, Parallel{}, b, sb).ok());
  CHECK(a.keys == b.keys);
  CHECK(a.features == b.features);
  CHECK(sa == sb);
  MESSAGE("fast: exact share " << gap.exact_share << ", mean excess " << gap.mean_excess << " (mean distance "
                                 << stats.mean_distance << ")");
  CHECK(gap.exact_share > 0.6);
  // A perturbed copy of the exemplar matches it almost perfectly (mean exact
  // distance about 0.01 with the Dice occupancy term), so the excess is judged
  // against the distance's range [0, 1.5] at w = 0.5: under 1% of it.
  CHECK(gap.mean_excess < 0.015);
}

TEST_CASE("patch: exact mode is identical with 1 and 2 threads; bad parameters are refused") {
  const VoxelSet ex = random_voxels(12, 0.3f, 31, false);
  const VoxelSet gen = random_voxels(12, 0.3f, 32, false);
  ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  ThreadPool pool(2);
  VoxelSet a, b;
  std::vector<uint32_t> sa, sb;
  REQUIRE(patch_consistency(patches, gen, PatchParams(), Parallel{}, a, sa).ok());
  REQUIRE(patch_consistency(patches, gen, PatchParams(), pool.parallel(), b, sb).ok());
  CHECK(a.keys == b.keys);
  CHECK(a.features == b.features);
  CHECK(sa == sb);
  PatchParams bad;
  bad.vote_iterations = 9;
  Status st = patch_consistency(patches, gen, bad, Parallel{}, a, sa);
  CHECK(st.code() == StatusCode::invalid_argument);
  CHECK(st.message().find("vote_iterations") != std::string::npos);
  bad = PatchParams();
  bad.feature_weight = 2;
  CHECK(!patch_consistency(patches, gen, bad, Parallel{}, a, sa).ok());
  VoxelSet other = gen;  // keys beyond a smaller grid (a grid of another size is allowed: tile windows)
  other.resolution = 8;
  st = patch_consistency(patches, other, PatchParams(), Parallel{}, a, sa);
  CHECK(st.message().find("inside its grid") != std::string::npos);
  ExemplarPatches empty;
  CHECK(!patch_consistency(empty, gen, PatchParams(), Parallel{}, a, sa).ok());
}

TEST_CASE("patch: the coverage guard keeps every coarse cell the input filled; the strict vote alone does not") {
  const VoxelSet ex = random_voxels(16, 0.3f, 51, false);
  const VoxelSet gen = random_voxels(16, 0.08f, 52, false);  // sparse: the strict majority drops thin parts
  ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  auto coarse_cells = [](const VoxelSet& v) {
    std::set<uint32_t> cells;
    for (uint32_t k : v.keys) {
      uint32_t c[3];
      VoxelSet::coords_of(k, v.resolution, c);
      cells.insert(VoxelSet::key_of(c[0] / 4, c[1] / 4, c[2] / 4, v.resolution / 4));
    }
    return cells;
  };
  const std::set<uint32_t> before = coarse_cells(gen);
  size_t lost_strict = 0, lost_guarded = 0;
  for (uint32_t side : {0u, 4u}) {
    PatchParams p;
    p.keep_coverage_cell = side;
    VoxelSet out;
    std::vector<uint32_t> source;
    REQUIRE(patch_consistency(patches, gen, p, Parallel{}, out, source).ok());
    const std::set<uint32_t> after = coarse_cells(out);
    size_t lost = 0;
    for (uint32_t c : before) lost += after.count(c) == 0;
    (side == 0 ? lost_strict : lost_guarded) = lost;
  }
  MESSAGE("coarse cells " << before.size() << ", lost by the strict vote " << lost_strict);
  CHECK(lost_strict > 0);
  CHECK(lost_guarded == 0);
  PatchParams bad;
  bad.keep_coverage_cell = 1000;
  CHECK(validate_patch_params(bad).code() == StatusCode::invalid_argument);
}

TEST_CASE("patch: golden hash of a fixed case (exact and fast), the same in every build") {
  // Any change of these hashes changes generated content for every user: it must
  // be deliberate (then update them and say why in the commit).
  const VoxelSet ex = random_voxels(14, 0.3f, 41, false);
  const VoxelSet gen = random_voxels(14, 0.25f, 42, false);
  ExemplarPatches patches;
  REQUIRE(patches.build(ex, Parallel{}).ok());
  auto hash = [](const VoxelSet& v, const std::vector<uint32_t>& s) {
    uint64_t h = 1469598103934665603ull;
    auto eat = [&h](const void* p, size_t n) {
      const uint8_t* b = static_cast<const uint8_t*>(p);
      for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    };
    eat(v.keys.data(), v.keys.size() * 4);
    eat(v.features.data(), v.features.size() * 4);
    eat(s.data(), s.size() * 4);
    return h;
  };
  ThreadPool pool(2);
  for (SearchMode mode : {SearchMode::exact, SearchMode::fast}) {
    PatchParams p;
    p.mode = mode;
    VoxelSet out;
    std::vector<uint32_t> source;
    REQUIRE(patch_consistency(patches, gen, p, pool.parallel(), out, source).ok());
    const uint64_t h = hash(out, source);
    // Changed deliberately on 2026-12-22 with the Dice occupancy term.
    CHECK_MESSAGE(h == (mode == SearchMode::exact ? 8046759472166494743ull : 1878924583174320080ull),
                  (mode == SearchMode::exact ? "exact" : "fast"), " hash ", h);
  }
}
