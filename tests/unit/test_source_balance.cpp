// Source balancing (runtime/generate/patch/source_balance.h): the exact normalised
// search against brute force, the reverse search against brute force, thread
// independence, and that balancing spreads the use of the exemplar.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "core/cpu_dispatch.h"
#include "eval/structure.h"
#include "generate/patch/patch_consistency.h"
#include "generate/patch/source_balance.h"
#include "support/voxel_fixtures.h"
#include "util/thread_pool.h"

using namespace exg;
using namespace exg::patch;


TEST_CASE("source balance: exact reverse and normalised searches equal brute force, on any thread count and kernel form") {
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const VoxelSet ex = test::random_voxels(10, 0.3f, seed, seed == 3);
    const VoxelSet gen = test::random_voxels(10, 0.25f, seed + 50, false);
    DenseIndex ei, gi;
    PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
    if (seed >= 4) {  // with the coarse context term (patch_distance includes it)
      CoarseOccupancy ce, cg;
      ce.build(ex, 4);
      cg.build(gen, 4);
      context_signatures(ex, ce, ep.context);
      context_signatures(gen, cg, gp.context);
    }
    const float w = 0.5f;
    std::vector<float> r;
    REQUIRE(nearest_to_result(ep, gp, w, Parallel{}, r).ok());
    REQUIRE(r.size() == ex.size());
    for (size_t e = 0; e < ex.size(); ++e) {
      float best = 1e30f;
      for (size_t g = 0; g < gen.size(); ++g) best = std::min(best, patch_distance(ep, e, gp, g, w));
      CHECK(r[e] == best);
    }
    for (int level : {0, 1})
    for (float alpha : {0.05f, 0.3f, 3.0f}) {
      set_hot_kernel_level(level);  // capped by the CPU: level 1 may run the baseline again
      std::vector<uint32_t> match(gen.size(), 0), match2;
      for (size_t g = 0; g < gen.size(); ++g) match[g] = static_cast<uint32_t>((g * 7) % ex.size());  // any hint
      match2 = match;
      std::vector<float> dist, dist2;
      REQUIRE(balanced_sources(ep, gp, w, alpha, r, Parallel{}, match, dist).ok());
      ThreadPool pool(2);
      REQUIRE(balanced_sources(ep, gp, w, alpha, r, pool.parallel(), match2, dist2).ok());
      CHECK(match == match2);
      CHECK(dist == dist2);
      for (size_t g = 0; g < gen.size(); ++g) {
        uint32_t arg = 0;
        float best = 1e30f;
        for (size_t e = 0; e < ex.size(); ++e) {
          const float v = patch_distance(ep, e, gp, g, w) * (1.0f / (alpha + r[e]));
          if (v < best) best = v, arg = static_cast<uint32_t>(e);  // strict: ties stay with the lower index
        }
        CAPTURE(g);
        CHECK(match[g] == arg);
        CHECK(dist[g] == patch_distance(ep, arg, gp, g, w));
      }
    }
    set_hot_kernel_level(-1);
  }
}

TEST_CASE("source balance: PatchMatch with unit scales is PatchMatch; balancing spreads the sources") {
  const VoxelSet ex = test::random_voxels(14, 0.3f, 11, false);
  const VoxelSet gen = test::random_voxels(14, 0.3f, 12, false);
  DenseIndex ei, gi;
  const PatchSet ep = test::patch_set_of(ex, ei), gp = test::patch_set_of(gen, gi);
  FastSearchParams fp;
  std::vector<uint32_t> a, b;
  std::vector<float> da, db;
  REQUIRE(search_fast(ep, ei, gp, gi, 0.5f, fp, 3, Parallel{}, a, da).ok());
  const std::vector<float> ones(ex.size(), 1.0f);
  REQUIRE(search_fast(ep, ei, gp, gi, 0.5f, fp, 3, Parallel{}, b, db, nullptr, &ones).ok());
  CHECK(a == b);
  CHECK(da == db);
  // Balanced sources in both modes: thread-independent, and each exemplar voxel
  // supplies fewer results at the top than with the plain nearest neighbour.
  std::vector<uint32_t> plain;
  std::vector<float> plain_d;
  REQUIRE(search_exact(ep, gp, 0.5f, Parallel{}, plain, plain_d).ok());
  const double plain_top = source_use(ex, plain).top5_share;
  for (SearchMode mode : {SearchMode::exact, SearchMode::fast}) {
    std::vector<uint32_t> m1 = plain, m2 = plain;
    std::vector<float> d1, d2;
    REQUIRE(balance_sources(ep, ei, gp, gi, 0.5f, 0.5f, mode, fp, Parallel{}, m1, d1).ok());
    ThreadPool pool(2);
    REQUIRE(balance_sources(ep, ei, gp, gi, 0.5f, 0.5f, mode, fp, pool.parallel(), m2, d2).ok());
    CHECK(m1 == m2);
    CHECK(d1 == d2);
    const double top = source_use(ex, m1).top5_share;
    MESSAGE(std::string(mode == SearchMode::exact ? "exact" : "fast") << ": top-5% share " << plain_top << " -> " << top);
    CHECK(top < plain_top);
  }
  CHECK(balance_sources(ep, ei, gp, gi, 0.5f, 0.0f, SearchMode::exact, fp, Parallel{}, plain, plain_d).code() ==
        StatusCode::invalid_argument);
  PatchParams bad;
  bad.source_balance = -1;
  CHECK(!validate_patch_params(bad).ok());
}
