// The renderer's CPU depth sort: farthest first, ties by descending index (the
// reverse of the reference's front-to-back order), near/NaN depths left out,
// and the same order for any thread count.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "render/vulkan/depth_sort.h"
#include "util/thread_pool.h"

TEST_CASE("vulkan depth sort: order, ties, culling and thread counts") {
  std::mt19937 rng(5);
  std::vector<float> depth(50000);
  for (size_t i = 0; i < depth.size(); ++i) {
    const uint32_t r = static_cast<uint32_t>(rng() % 1000);
    depth[i] = r < 50 ? 0.1f : 0.2f + static_cast<float>(rng() % 3000) * 0.01f;  // many ties
    if (r == 7) depth[i] = std::numeric_limits<float>::quiet_NaN();
    if (r == 8) depth[i] = 0.2f;  // on the near plane: culled like the reference
  }
  std::vector<uint32_t> expect;
  for (uint32_t i = 0; i < depth.size(); ++i)
    if (depth[i] > 0.2f) expect.push_back(i);
  std::sort(expect.begin(), expect.end(), [&](uint32_t a, uint32_t b) {
    return depth[a] != depth[b] ? depth[a] > depth[b] : a > b;
  });
  exg::DepthSorter sorter;
  std::vector<uint32_t> serial;
  sorter.sort(depth.data(), static_cast<uint32_t>(depth.size()), 0.2f, exg::Parallel{}, serial);
  CHECK(serial == expect);
  for (int threads : {2, 3}) {
    exg::ThreadPool pool(threads);
    std::vector<uint32_t> par;
    sorter.sort(depth.data(), static_cast<uint32_t>(depth.size()), 0.2f, pool.parallel(), par);
    CHECK(par == serial);
  }
  std::vector<uint32_t> none;
  sorter.sort(depth.data(), 0, 0.2f, exg::Parallel{}, none);
  CHECK(none.empty());
}
