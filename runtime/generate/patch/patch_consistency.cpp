#include "generate/patch/patch_consistency.h"

#include "generate/patch/source_balance.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>

namespace exg::patch {
namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

Status check_set(const VoxelSet& s, const char* what) {
  if (s.resolution == 0 || s.resolution > static_cast<uint32_t>(kMaxResolution))
    return Status(StatusCode::invalid_argument, std::string("patch consistency: ") + what + " resolution must be in 1.." +
                                                    std::to_string(kMaxResolution));
  if (s.features.size() != 8 * s.size())
    return Status(StatusCode::invalid_argument, std::string("patch consistency: ") + what + " needs 8 features per voxel");
  const uint64_t cells = static_cast<uint64_t>(s.resolution) * s.resolution * s.resolution;
  for (size_t i = 0; i < s.size(); ++i)
    if (s.keys[i] >= cells || (i > 0 && s.keys[i] <= s.keys[i - 1]))
      return Status(StatusCode::invalid_argument, std::string("patch consistency: ") + what +
                                                      " keys must be sorted, unique and inside its grid of " +
                                                      std::to_string(s.resolution) + "^3");
  return Status();
}

// Cells within squared distance < limit_sq of a voxel of `base` (sorted keys).
std::vector<uint32_t> dilate(const VoxelSet& base, float limit_sq) {
  const int32_t reach = static_cast<int32_t>(std::ceil(std::sqrt(limit_sq)));
  std::vector<std::array<int32_t, 3>> offsets;
  for (int32_t z = -reach; z <= reach; ++z)
    for (int32_t y = -reach; y <= reach; ++y)
      for (int32_t x = -reach; x <= reach; ++x)
        if (static_cast<float>(x * x + y * y + z * z) < limit_sq) offsets.push_back({x, y, z});
  const int32_t R = static_cast<int32_t>(base.resolution);
  std::vector<uint32_t> keys;
  keys.reserve(base.size() * offsets.size());
  for (uint32_t k : base.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, base.resolution, c);
    for (const auto& o : offsets) {
      const int32_t x = static_cast<int32_t>(c[0]) + o[0], y = static_cast<int32_t>(c[1]) + o[1],
                    z = static_cast<int32_t>(c[2]) + o[2];
      if (x < 0 || y < 0 || z < 0 || x >= R || y >= R || z >= R) continue;
      keys.push_back(VoxelSet::key_of(static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z), base.resolution));
    }
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

// The coverage guard (PatchParams::keep_coverage_cell): for every coarse cell
// that held voxels of `gen` and would hold none after the vote, keeps the
// allowed cell with the largest occupied share of its votes (ties: lower key).
void keep_coverage(const VoxelSet& gen, const std::vector<uint32_t>& allowed, const std::vector<uint16_t>& votes,
                   const std::vector<uint16_t>& occupied, uint32_t side, std::vector<uint8_t>& keep) {
  const uint32_t C = (gen.resolution + side - 1) / side;
  auto coarse_of = [&](uint32_t key) {
    uint32_t c[3];
    VoxelSet::coords_of(key, gen.resolution, c);
    return (c[0] / side) + C * ((c[1] / side) + C * (c[2] / side));
  };
  const size_t cells = static_cast<size_t>(C) * C * C;
  std::vector<uint8_t> had(cells, 0), kept(cells, 0);
  std::vector<int64_t> best(cells, -1);
  for (uint32_t k : gen.keys) had[coarse_of(k)] = 1;
  for (size_t i = 0; i < allowed.size(); ++i) {
    const uint32_t cc = coarse_of(allowed[i]);
    if (keep[i]) kept[cc] = 1;
    if (!had[cc] || kept[cc] || occupied[i] == 0) continue;
    const int64_t b = best[cc];
    // occupied / votes larger, compared without division.
    if (b < 0 || static_cast<uint32_t>(occupied[i]) * votes[static_cast<size_t>(b)] >
                     static_cast<uint32_t>(occupied[static_cast<size_t>(b)]) * votes[i])
      best[cc] = static_cast<int64_t>(i);
  }
  for (size_t cc = 0; cc < cells; ++cc)
    if (had[cc] && !kept[cc] && best[cc] >= 0) keep[static_cast<size_t>(best[cc])] = 1;
}

// One voting step: gathers, for every allowed cell, the votes of the matched
// exemplar patches of the generated voxels whose patch covers it (fixed order
// over the 125 offsets, so the sums are the same on any thread count).
void vote(const ExemplarPatches& ex, const VoxelSet& gen, const DenseIndex& gen_index,
          const std::vector<uint32_t>& match, const std::vector<uint32_t>& allowed, uint32_t keep_coverage_cell,
          const Parallel& par, VoxelSet& out) {
  const size_t n = allowed.size();
  std::vector<float> feat(8 * n);
  std::vector<uint8_t> keep(n, 0);
  std::vector<uint16_t> votes_at(n, 0), occupied_at(n, 0);
  int offsets[kPatchCells][3];
  int64_t linear[kPatchCells];
  for (int c = 0; c < kPatchCells; ++c) {
    patch_offset(c, offsets[c]);
    linear[c] = -gen_index.linear_offset(offsets[c][0], offsets[c][1], offsets[c][2]);
  }
  const float* ef = ex.voxels().features.data();
  constexpr uint32_t kBlock = 512;
  const uint32_t blocks = static_cast<uint32_t>((n + kBlock - 1) / kBlock);
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(n, static_cast<size_t>(b + 1) * kBlock);
    for (size_t i = static_cast<size_t>(b) * kBlock; i < end; ++i) {
      uint32_t r[3];
      VoxelSet::coords_of(allowed[i], gen.resolution, r);
      int votes = 0, occupied = 0;
      float sum[8] = {0, 0, 0, 0, 0, 0, 0, 0};
      const int32_t x = static_cast<int32_t>(r[0]), y = static_cast<int32_t>(r[1]), z = static_cast<int32_t>(r[2]);
      const bool inside = gen_index.interior(x, y, z, 2);  // most cells: no bounds checks
      const int32_t* at = gen_index.data() + allowed[i];
      for (int c = 0; c < kPatchCells; ++c) {
        const int32_t p = inside ? at[linear[c]] : gen_index.find(x - offsets[c][0], y - offsets[c][1], z - offsets[c][2]);
        if (p < 0) continue;
        ++votes;
        const int32_t q = ex.patches().table.cells(match[static_cast<size_t>(p)])[c];
        if (q < 0) continue;
        ++occupied;
        for (int k = 0; k < 8; ++k) sum[k] += ef[8 * static_cast<size_t>(q) + k];
      }
      votes_at[i] = static_cast<uint16_t>(votes);
      occupied_at[i] = static_cast<uint16_t>(occupied);
      keep[i] = 2 * occupied > votes;
      if (votes > 0)
        for (int k = 0; k < 8; ++k) feat[8 * i + k] = sum[k] / static_cast<float>(votes);
    }
  });
  if (keep_coverage_cell > 0) keep_coverage(gen, allowed, votes_at, occupied_at, keep_coverage_cell, keep);
  out.resolution = gen.resolution;
  out.keys.clear();
  out.features.clear();
  for (size_t i = 0; i < n; ++i)
    if (keep[i]) {
      out.keys.push_back(allowed[i]);
      out.features.insert(out.features.end(), &feat[8 * i], &feat[8 * i + 8]);
    }
}

Status check_frozen(const FrozenVoxels& f, uint32_t resolution) {
  auto bad = [](const std::string& m) { return Status(StatusCode::invalid_argument, "patch consistency: frozen voxels: " + m); };
  const size_t R = resolution;
  if (f.region.size() != R * R * R) return bad("the region mask needs one entry per cell of the generated grid");
  if (f.voxels.resolution != resolution) return bad("their resolution is not the generated set's");
  if (f.voxels.features.size() != 8 * f.voxels.size()) return bad("they need 8 features each");
  for (size_t i = 0; i < f.voxels.size(); ++i) {
    if (f.voxels.keys[i] >= R * R * R || !f.region[f.voxels.keys[i]]) return bad("a voxel lies outside the frozen region");
    if (i > 0 && f.voxels.keys[i] <= f.voxels.keys[i - 1]) return bad("keys must be sorted and unique");
  }
  return Status();
}

// `s` with its content inside the frozen region replaced by the frozen voxels (a sorted merge).
void apply_frozen(const FrozenVoxels& f, VoxelSet& s) {
  VoxelSet merged;
  merged.resolution = s.resolution;
  merged.keys.reserve(s.size() + f.voxels.size());
  merged.features.reserve(8 * (s.size() + f.voxels.size()));
  size_t j = 0;
  auto take_frozen = [&] {
    merged.keys.push_back(f.voxels.keys[j]);
    merged.features.insert(merged.features.end(), &f.voxels.features[8 * j], &f.voxels.features[8 * j + 8]);
    ++j;
  };
  for (size_t i = 0; i < s.size(); ++i) {
    while (j < f.voxels.size() && f.voxels.keys[j] < s.keys[i]) take_frozen();
    if (f.region[s.keys[i]]) continue;
    merged.keys.push_back(s.keys[i]);
    merged.features.insert(merged.features.end(), &s.features[8 * i], &s.features[8 * i + 8]);
  }
  while (j < f.voxels.size()) take_frozen();
  s = std::move(merged);
}

constexpr uint32_t kNoHint = 0xFFFFFFFFu;

// Hints for an exact search without a previous iteration: a cold PatchMatch
// (a few percent of the exact search's time) lands on or near the optimum for
// most patches, which lets the exact search prune from its first candidate.
Status patchmatch_hints(const PatchSet& ex, const DenseIndex& ex_index, const PatchSet& gp, const DenseIndex& gen_index,
                        float w, const Parallel& par, std::vector<uint32_t>& hint) {
  hint.clear();
  std::vector<float> unused;
  return search_fast(ex, ex_index, gp, gen_index, w, FastSearchParams(), 0, par, hint, unused);
}

// Marks generated patches identical (occupancy and every feature bit) to a patch
// of the previous iteration and carries that patch's exact match over.
// Every other voxel still at a previous cell gets that cell's match as its hint.
uint64_t carry_unchanged(const PatchSet& gp, const VoxelSet& prev, const DenseIndex& prev_index,
                         const PatchTable& prev_table, const std::vector<uint32_t>& prev_match,
                         const std::vector<float>& prev_dist, std::vector<uint8_t>& known,
                         std::vector<uint32_t>& match, std::vector<float>& dist, std::vector<uint32_t>& hint) {
  const VoxelSet& gen = *gp.set;
  known.assign(gen.size(), 0);
  match.assign(gen.size(), 0);
  dist.assign(gen.size(), 0);
  hint.assign(gen.size(), kNoHint);
  if (prev.size() == 0 || prev_match.size() != prev.size()) return 0;
  uint64_t reused = 0;
  for (size_t g = 0; g < gen.size(); ++g) {
    uint32_t c[3];
    VoxelSet::coords_of(gen.keys[g], gen.resolution, c);
    const int32_t j = prev_index.find(static_cast<int32_t>(c[0]), static_cast<int32_t>(c[1]), static_cast<int32_t>(c[2]));
    if (j < 0) continue;
    const size_t pj = static_cast<size_t>(j);
    hint[g] = prev_match[pj];
    if (gp.table.mask[2 * g] != prev_table.mask[2 * pj] || gp.table.mask[2 * g + 1] != prev_table.mask[2 * pj + 1]) continue;
    const int32_t* a = gp.table.cells(g);
    const int32_t* b = prev_table.cells(pj);
    bool same = true;
    for (int cell = 0; cell < kPatchCells && same; ++cell)
      if (a[cell] >= 0)
        same = std::memcmp(&gen.features[8 * static_cast<size_t>(a[cell])], &prev.features[8 * static_cast<size_t>(b[cell])],
                           8 * sizeof(float)) == 0;
    if (!same) continue;
    known[g] = 1;
    match[g] = prev_match[pj];
    dist[g] = prev_dist[pj];
    ++reused;
  }
  return reused;
}

}  // namespace

Status ExemplarPatches::build(const VoxelSet& fine, const Parallel& par, uint32_t context_cell) {
  EXG_RETURN_IF_ERROR(check_set(fine, "the exemplar's"));
  if (fine.size() == 0) return Status(StatusCode::invalid_argument, "patch consistency: the exemplar has no voxels");
  voxels_ = fine;
  index_.build(voxels_);
  patches_.set = &voxels_;
  patches_.max_half_norm = max_feature_half_norm(voxels_);
  build_patch_table(voxels_, index_, par, patches_.table);
  context_cell_ = context_cell;
  patches_.context.clear();
  if (context_cell > 0) {
    CoarseOccupancy coarse;
    coarse.build(voxels_, context_cell);
    context_signatures(voxels_, coarse, patches_.context);
  }
  return Status();
}

Status validate_patch_params(const PatchParams& p) {
  auto bad = [](const std::string& m) { return Status(StatusCode::invalid_argument, "patch consistency: " + m); };
  if (p.iterations == 0 || p.iterations > 64) return bad("iterations must be in 1..64");
  if (p.vote_iterations > p.iterations) return bad("vote_iterations must not exceed iterations");
  if (!(p.feature_weight >= 0 && p.feature_weight <= 1)) return bad("feature_weight must be in [0, 1]");
  if (!(p.geometry_limit_sq >= 1 && p.geometry_limit_sq <= 27)) return bad("geometry_limit_sq must be in [1, 27]");
  if (!(p.source_balance >= 0 && p.source_balance <= 1000)) return bad("source_balance must be in [0, 1000]");
  if (p.context_cell > static_cast<uint32_t>(kMaxResolution))
    return bad("context_cell must be at most " + std::to_string(kMaxResolution));
  if (p.keep_coverage_cell > static_cast<uint32_t>(kMaxResolution))
    return bad("keep_coverage_cell must be at most " + std::to_string(kMaxResolution));
  if (p.mode == SearchMode::fast && (p.fast.rounds == 0 || p.fast.rounds > 64 || p.fast.cold_rounds == 0 ||
                                     p.fast.cold_rounds > 64 || p.fast.random_global > 64))
    return bad("fast search rounds must be in 1..64 and random_global in 0..64");
  return Status();
}

Status patch_consistency(const ExemplarPatches& ex, const VoxelSet& gca_output, const PatchParams& params,
                         const Parallel& par, VoxelSet& out, std::vector<uint32_t>& source, PatchStats* stats,
                         PatchWorkspace* workspace) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!ex.built()) return Status(StatusCode::invalid_argument, "patch consistency: the exemplar patches are not built");
  EXG_RETURN_IF_ERROR(validate_patch_params(params));
  EXG_RETURN_IF_ERROR(check_set(gca_output, "the generated set's"));
  if (params.frozen != nullptr) EXG_RETURN_IF_ERROR(check_frozen(*params.frozen, gca_output.resolution));
  PatchWorkspace local;
  PatchWorkspace& ws = workspace ? *workspace : local;
  PatchStats st;

  // The coarse context (coarse_context.h): the generated side's coarse cells are
  // those of the GCA output (with any frozen content), fixed for all iterations, like the exemplar's.
  CoarseOccupancy gen_coarse;
  if (params.context_cell > 0) {
    if (ex.context_cell() != params.context_cell)
      return Status(StatusCode::invalid_argument, "patch consistency: the exemplar patches have context cell " +
                                                      std::to_string(ex.context_cell()) + ", the parameters " +
                                                      std::to_string(params.context_cell));
  }
  VoxelSet gen = gca_output, voted;
  if (params.frozen != nullptr) apply_frozen(*params.frozen, gen);
  if (params.context_cell > 0) gen_coarse.build(gen, params.context_cell);
  std::vector<uint32_t> allowed = dilate(gen, params.geometry_limit_sq);
  if (params.vote_envelope != nullptr) {
    if (params.vote_envelope->resolution != gen.resolution)
      return Status(StatusCode::invalid_argument, "patch consistency: the vote envelope's resolution is not the generated set's");
    allowed = dilate(*params.vote_envelope, params.geometry_limit_sq);
  }
  std::vector<uint32_t> match;
  std::vector<float> dist;
  std::vector<uint8_t> known;
  std::vector<uint32_t> hint;
  ws.prev = VoxelSet();
  // The generated side's patches (and context signatures) for the current geometry.
  auto generated_patches = [&](PatchSet& gp) {
    ws.gen_index.build(gen);
    gp.set = &gen;
    gp.max_half_norm = max_feature_half_norm(gen);
    build_patch_table(gen, ws.gen_index, par, gp.table);
    if (params.context_cell > 0) context_signatures(gen, gen_coarse, gp.context);
  };
  bool matched_current = false;
  for (uint32_t it = 0; it < params.iterations; ++it) {
    const auto ti = std::chrono::steady_clock::now();
    if (gen.size() == 0) break;
    PatchSet gp;
    gp.table.mask.swap(ws.gen_table.mask);
    gp.table.neighbour.swap(ws.gen_table.neighbour);
    generated_patches(gp);
    if (params.mode == SearchMode::exact) {
      if (it > 0) {
        std::vector<uint32_t> prev_match = std::move(match);
        std::vector<float> prev_dist = std::move(dist);
        st.patches_reused += carry_unchanged(gp, ws.prev, ws.prev_index, ws.prev_table, prev_match, prev_dist, known,
                                             match, dist, hint);
        EXG_RETURN_IF_ERROR(
            search_exact(ex.patches(), gp, params.feature_weight, par, match, dist, &st.search, &known, &hint));
      } else {
        EXG_RETURN_IF_ERROR(patchmatch_hints(ex.patches(), ex.index(), gp, ws.gen_index, params.feature_weight, par, hint));
        EXG_RETURN_IF_ERROR(search_exact(ex.patches(), gp, params.feature_weight, par, match, dist, &st.search, nullptr, &hint));
      }
      // Keep this iteration's patches to recognise unchanged ones next time.
      ws.prev.resolution = gen.resolution;
      ws.prev.keys = gen.keys;
      ws.prev.features = gen.features;
      ws.prev_table.mask = gp.table.mask;
      ws.prev_table.neighbour = gp.table.neighbour;
      ws.prev_index.build(ws.prev);
    } else {
      if (match.size() != gen.size()) match.clear();  // geometry changed: the warm start was remapped below
      EXG_RETURN_IF_ERROR(search_fast(ex.patches(), ex.index(), gp, ws.gen_index, params.feature_weight, params.fast, it,
                                      par, match, dist, &st.search));
    }
    if (params.observer.on_matches)
      EXG_RETURN_IF_ERROR(params.observer.on_matches(params.observer.user, ex, gp, params.feature_weight, match, dist, par));
    matched_current = true;
    if (it < params.vote_iterations) {
      vote(ex, gen, ws.gen_index, match, allowed, params.keep_coverage_cell, par, voted);
      if (params.frozen != nullptr) apply_frozen(*params.frozen, voted);
      if (voted.size() > 0) {
        if (params.mode == SearchMode::fast) {
          // Warm start for the new geometry: a voxel that stays keeps its match.
          std::vector<uint32_t> warm(voted.size(), 0xFFFFFFFFu);
          for (size_t i = 0; i < voted.size(); ++i) {
            uint32_t c[3];
            VoxelSet::coords_of(voted.keys[i], voted.resolution, c);
            const int32_t old = ws.gen_index.find(static_cast<int32_t>(c[0]), static_cast<int32_t>(c[1]), static_cast<int32_t>(c[2]));
            if (old >= 0) warm[i] = match[static_cast<size_t>(old)];
          }
          match.swap(warm);
        }
        gen.keys.swap(voted.keys);
        gen.features.swap(voted.features);
        matched_current = false;
      }
    } else {
      const float* ef = ex.voxels().features.data();
      for (size_t g = 0; g < gen.size(); ++g) std::copy_n(ef + 8 * static_cast<size_t>(match[g]), 8, &gen.features[8 * g]);
      if (params.frozen != nullptr) apply_frozen(*params.frozen, gen);
    }
    ws.gen_table.mask.swap(gp.table.mask);
    ws.gen_table.neighbour.swap(gp.table.neighbour);
    st.iteration_ms.push_back(ms_since(ti));
    st.voxels_per_iteration.push_back(static_cast<uint32_t>(gen.size()));
  }
  if (!matched_current && gen.size() > 0) {
    // The last iteration voted: match the final geometry once more for the sources.
    PatchSet gp;
    generated_patches(gp);
    EXG_RETURN_IF_ERROR(patchmatch_hints(ex.patches(), ex.index(), gp, ws.gen_index, params.feature_weight, par, hint));
    EXG_RETURN_IF_ERROR(search_exact(ex.patches(), gp, params.feature_weight, par, match, dist, &st.search, nullptr, &hint));
  }
  if (params.source_balance > 0 && gen.size() > 0) {
    PatchSet gp;
    generated_patches(gp);
    const auto tb = std::chrono::steady_clock::now();
    EXG_RETURN_IF_ERROR(balance_sources(ex.patches(), ex.index(), gp, ws.gen_index, params.feature_weight,
                                        params.source_balance, params.mode, params.fast, par, match, dist));
    if (params.vote_iterations < params.iterations) {
      const float* ef = ex.voxels().features.data();
      for (size_t g = 0; g < gen.size(); ++g) std::copy_n(ef + 8 * static_cast<size_t>(match[g]), 8, &gen.features[8 * g]);
      if (params.frozen != nullptr) apply_frozen(*params.frozen, gen);
    }
    st.balance_ms = ms_since(tb);
  }
  double sum = 0;
  for (float d : dist) sum += d;
  st.mean_distance = dist.empty() ? 0 : sum / static_cast<double>(dist.size());
  if (stats) st.voxel_distance = dist;
  out = std::move(gen);
  source = std::move(match);
  st.ms = ms_since(t0);
  if (stats) *stats = std::move(st);
  return Status();
}

Status IndexedPatches::build(const VoxelSet& set, const Parallel& par) {
  EXG_RETURN_IF_ERROR(check_set(set, "the indexed set's"));
  index.build(set);
  patches = PatchSet();
  patches.set = &set;
  patches.max_half_norm = max_feature_half_norm(set);
  build_patch_table(set, index, par, patches.table);
  return Status();
}

Status mean_nearest_patch_distance(const IndexedPatches& queries, const IndexedPatches& targets, float w,
                                   const Parallel& par, double& out) {
  const PatchSet& qp = queries.patches;
  const PatchSet& tp = targets.patches;
  if (qp.set == nullptr || tp.set == nullptr) return Status(StatusCode::invalid_argument, "patch distance: sets not built");
  if (qp.set->resolution != tp.set->resolution)
    return Status(StatusCode::invalid_argument, "patch distance: sets of different resolutions");
  out = 0;
  if (qp.set->size() == 0) return Status();
  std::vector<uint32_t> match, hint;
  std::vector<float> dist;
  EXG_RETURN_IF_ERROR(patchmatch_hints(tp, targets.index, qp, queries.index, w, par, hint));
  EXG_RETURN_IF_ERROR(search_exact(tp, qp, w, par, match, dist, nullptr, nullptr, &hint));
  double sum = 0;
  for (float d : dist) sum += d;
  out = sum / static_cast<double>(dist.size());
  return Status();
}

Status mean_nearest_patch_distance(const VoxelSet& queries, const VoxelSet& targets, float w, const Parallel& par,
                                   double& out) {
  IndexedPatches q, t;
  EXG_RETURN_IF_ERROR(q.build(queries, par));
  EXG_RETURN_IF_ERROR(t.build(targets, par));
  return mean_nearest_patch_distance(q, t, w, par, out);
}

}  // namespace exg::patch
