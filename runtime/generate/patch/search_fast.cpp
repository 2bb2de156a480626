#include <algorithm>
#include <atomic>

#include "core/cpu_dispatch.h"
#include "core/random.h"
#include "generate/patch/search.h"

namespace exg::patch {
namespace {

constexpr float kBoundSlack = 1e-5f;
constexpr int kFaceOffsets[6][3] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}, {0, 0, -1}, {0, 0, 1}};

uint64_t draw(uint64_t seed, uint64_t call, uint64_t round, uint64_t key, uint64_t j) {
  return splitmix64(seed ^ splitmix64(call * 0x10001ull + round) ^ splitmix64(key * 64 + j));
}

struct Candidate {
  float d = 3.0f;
  uint32_t e = 0xFFFFFFFFu;
};

// What a round reads (everything but cur is shared read-only) and writes (next).
struct Round {
  const PatchSet* ex;
  const PatchSet* gen;
  const DenseIndex* ex_index;
  const DenseIndex* gen_index;
  float w, feature_bound;
  const std::vector<float>* scale;  // candidates rank by d * scale[e] (1 without scales: the same bits as d)
  const FastSearchParams* params;
  uint32_t call, round;
  int32_t max_radius;
  const Candidate* cur;
  Candidate* next;
  // Grid coordinates of every voxel (3 each): a key's division by the resolution,
  // done once per search instead of a dozen times per patch and round.
  const int32_t* ex_xyz;
  const int32_t* gen_xyz;
  float scale_of(size_t e) const { return scale != nullptr ? (*scale)[e] : 1.0f; }
};

#define EXG_KERNEL_FILE "generate/patch/search_fast_kernels.inc"
#include "core/hot_kernels.inc"

}  // namespace

Status search_fast(const PatchSet& ex, const DenseIndex& ex_index, const PatchSet& gen, const DenseIndex& gen_index,
                   float w, const FastSearchParams& params, uint32_t call, const Parallel& par,
                   std::vector<uint32_t>& match, std::vector<float>& dist, SearchStats* stats,
                   const std::vector<float>* scale) {
  if (ex.set == nullptr || gen.set == nullptr || ex.table.size() != ex.set->size() || gen.table.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "patch search: patch tables do not match their sets");
  if ((!ex.context.empty() && ex.context.size() != ex.set->size()) ||
      (!gen.context.empty() && gen.context.size() != gen.set->size()))
    return Status(StatusCode::invalid_argument, "patch search: context signatures do not match their sets");
  if (ex.set->size() == 0) return Status(StatusCode::invalid_argument, "patch search: the exemplar has no voxels");
  if (!(w >= 0 && w <= 1)) return Status(StatusCode::invalid_argument, "patch search: weight w must be in [0, 1]");
  if (!match.empty() && match.size() != gen.set->size())
    return Status(StatusCode::invalid_argument, "patch search: the warm start needs one entry per generated voxel");
  if (scale != nullptr && scale->size() != ex.set->size())
    return Status(StatusCode::invalid_argument, "patch search: one scale per exemplar voxel");
  // Candidates rank by d * scale[e] (1 without scales: the same bits as d).
  auto scale_of = [scale](size_t e) { return scale != nullptr ? (*scale)[e] : 1.0f; };
  const size_t G = gen.set->size();
  const uint32_t E = static_cast<uint32_t>(ex.set->size());
  const uint32_t R = gen.set->resolution;
  const float feature_bound = ex.max_half_norm * gen.max_half_norm * (1.0f + 1e-5f);
  const bool warm = !match.empty();
  std::vector<Candidate> cur(G), next(G);
  std::atomic<uint64_t> bounded{0}, scored{0};

  constexpr uint32_t kBlock = 256;
  const uint32_t blocks = static_cast<uint32_t>((G + kBlock - 1) / kBlock);
  // Initial candidates: the warm start, else the exemplar voxel at the same cell, else a random one.
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(G, static_cast<size_t>(b + 1) * kBlock);
    for (size_t g = static_cast<size_t>(b) * kBlock; g < end; ++g) {
      uint32_t e = warm ? match[g] : 0xFFFFFFFFu;
      if (e >= E) {
        uint32_t c[3];
        VoxelSet::coords_of(gen.set->keys[g], R, c);
        const int32_t same = ex_index.find(static_cast<int32_t>(c[0]), static_cast<int32_t>(c[1]), static_cast<int32_t>(c[2]));
        e = same >= 0 ? static_cast<uint32_t>(same)
                      : static_cast<uint32_t>(draw(params.seed, call, 0xFFFF, gen.set->keys[g], 0) % E);
      }
      cur[g].e = e;
      cur[g].d = patch_distance(ex, e, gen, g, w) * scale_of(e);
    }
  });

  std::vector<int32_t> ex_xyz(3 * static_cast<size_t>(E)), gen_xyz(3 * G);
  auto fill_coords = [&](const VoxelSet& set, std::vector<int32_t>& xyz) {
    par.for_ranges(set.size(), 4096, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        uint32_t c[3];
        VoxelSet::coords_of(set.keys[i], set.resolution, c);
        for (int a = 0; a < 3; ++a) xyz[3 * i + static_cast<size_t>(a)] = static_cast<int32_t>(c[a]);
      }
    });
  };
  fill_coords(*ex.set, ex_xyz);
  fill_coords(*gen.set, gen_xyz);
  // The round's form, picked once per search from the CPU check (same bits either way).
  auto* round_kernel = hot_kernel_level() >= 1 ? kernel_hot::round_range : kernel_base::round_range;
  const uint32_t rounds = warm ? params.rounds : params.cold_rounds;
  const int32_t max_radius = static_cast<int32_t>(ex_index.resolution()) / 2;
  for (uint32_t round = 0; round < rounds; ++round) {
    const Round r{&ex, &gen, &ex_index, &gen_index, w, feature_bound, scale, &params, call, round, max_radius,
                  cur.data(), next.data(), ex_xyz.data(), gen_xyz.data()};
    par.for_each(blocks, [&](uint32_t b) {
      uint64_t local_bounded = 0, local_scored = 0;
      const size_t end = std::min(G, static_cast<size_t>(b + 1) * kBlock);
      round_kernel(r, static_cast<size_t>(b) * kBlock, end, local_bounded, local_scored);
      bounded.fetch_add(local_bounded, std::memory_order_relaxed);
      scored.fetch_add(local_scored, std::memory_order_relaxed);
    });
    cur.swap(next);
  }
  match.resize(G);
  dist.resize(G);
  for (size_t g = 0; g < G; ++g) match[g] = cur[g].e, dist[g] = cur[g].d;
  if (scale != nullptr)  // report plain distances
    par.for_each(blocks, [&](uint32_t b) {
      const size_t end = std::min(G, static_cast<size_t>(b + 1) * kBlock);
      for (size_t g = static_cast<size_t>(b) * kBlock; g < end; ++g) dist[g] = patch_distance(ex, match[g], gen, g, w);
    });
  if (stats) {
    stats->pairs_bounded += bounded.load() + G;
    stats->pairs_scored += scored.load() + G;
  }
  return Status();
}

}  // namespace exg::patch
