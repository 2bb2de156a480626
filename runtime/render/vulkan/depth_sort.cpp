#include "render/vulkan/depth_sort.h"

#include <algorithm>
#include <cstring>

namespace exg {
namespace {

constexpr uint32_t kChunks = 16;  // fixed: the work split never depends on the thread count
constexpr uint32_t kDigitBits = 11;
constexpr uint32_t kBuckets = 1u << kDigitBits;
constexpr int kPasses = 3;  // 33 bits cover the 31 bits of a positive float

uint32_t chunk_begin(uint32_t n, uint32_t c) { return static_cast<uint32_t>(static_cast<uint64_t>(n) * c / kChunks); }

}  // namespace

void DepthSorter::sort(const float* depth, uint32_t n, float near_z, const Parallel& par, std::vector<uint32_t>& order) {
  // Compact the kept splats in index order: count per chunk, then scatter.
  counts_.assign(static_cast<size_t>(kChunks) * kBuckets, 0);
  par.for_each(kChunks, [&](uint32_t c) {
    uint32_t kept = 0;
    for (uint32_t i = chunk_begin(n, c); i < chunk_begin(n, c + 1); ++i) kept += depth[i] > near_z ? 1u : 0u;
    counts_[c] = kept;
  });
  uint32_t total = 0;
  std::vector<uint32_t> start(kChunks);
  for (uint32_t c = 0; c < kChunks; ++c) {
    start[c] = total;
    total += counts_[c];
  }
  for (auto* v : {&keys_[0], &keys_[1], &vals_[0], &vals_[1]}) v->resize(total);
  par.for_each(kChunks, [&](uint32_t c) {
    uint32_t at = start[c];
    for (uint32_t i = chunk_begin(n, c); i < chunk_begin(n, c + 1); ++i) {
      if (!(depth[i] > near_z)) continue;
      uint32_t bits;
      std::memcpy(&bits, &depth[i], sizeof bits);
      keys_[0][at] = bits;
      vals_[0][at] = i;
      ++at;
    }
  });

  int src = 0;
  for (int pass = 0; pass < kPasses; ++pass) {
    const uint32_t shift = static_cast<uint32_t>(pass) * kDigitBits;
    const uint32_t* k_in = keys_[src].data();
    const uint32_t* v_in = vals_[src].data();
    uint32_t* k_out = keys_[1 - src].data();
    uint32_t* v_out = vals_[1 - src].data();
    std::fill(counts_.begin(), counts_.end(), 0u);
    par.for_each(kChunks, [&](uint32_t c) {
      uint32_t* h = &counts_[static_cast<size_t>(c) * kBuckets];
      for (uint32_t i = chunk_begin(total, c); i < chunk_begin(total, c + 1); ++i) ++h[(k_in[i] >> shift) & (kBuckets - 1)];
    });
    // Bucket-major, chunk-minor offsets keep the pass stable.
    uint32_t sum = 0;
    for (uint32_t b = 0; b < kBuckets; ++b)
      for (uint32_t c = 0; c < kChunks; ++c) {
        uint32_t& slot = counts_[static_cast<size_t>(c) * kBuckets + b];
        const uint32_t count = slot;
        slot = sum;
        sum += count;
      }
    par.for_each(kChunks, [&](uint32_t c) {
      uint32_t* next = &counts_[static_cast<size_t>(c) * kBuckets];
      for (uint32_t i = chunk_begin(total, c); i < chunk_begin(total, c + 1); ++i) {
        const uint32_t at = next[(k_in[i] >> shift) & (kBuckets - 1)]++;
        k_out[at] = k_in[i];
        v_out[at] = v_in[i];
      }
    });
    src = 1 - src;
  }
  // Ascending (depth, index) reversed: farthest first, ties by descending index.
  order.resize(total);
  const uint32_t* v = vals_[src].data();
  for (uint32_t i = 0; i < total; ++i) order[i] = v[total - 1 - i];
}

}  // namespace exg
