#include "eval/methods.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "generate/assemble/voxel_nn.h"
#include "core/random.h"
#include "voxelize/features.h"

namespace exg {
namespace {

// Each cell of `coarse` becomes its 2x2x2 children, with the parent's features.
VoxelSet upsample(const VoxelSet& coarse) {
  const uint32_t r = coarse.resolution * 2;
  std::map<uint32_t, size_t> children;
  for (size_t i = 0; i < coarse.size(); ++i) {
    uint32_t c[3];
    VoxelSet::coords_of(coarse.keys[i], coarse.resolution, c);
    for (uint32_t d = 0; d < 8; ++d)
      children[VoxelSet::key_of(2 * c[0] + (d & 1), 2 * c[1] + ((d >> 1) & 1), 2 * c[2] + (d >> 2), r)] = i;
  }
  VoxelSet out;
  out.resolution = r;
  for (const auto& [key, parent] : children) {
    out.keys.push_back(key);
    out.features.insert(out.features.end(), &coarse.features[8 * parent], &coarse.features[8 * parent + 8]);
  }
  return out;
}

Status patch_only(const PreparedExemplar& ex, const VoxelSet& cond, uint64_t seed, const patch::PatchParams& pp,
                  const Parallel& par, MethodResult& out) {
  const VoxelSet& fine = ex.patches().voxels();
  if (fine.resolution % cond.resolution != 0) return Status(StatusCode::invalid_argument, "patch-only: grids do not nest");
  // Start: every conditioning cell takes the features of a random exemplar voxel.
  VoxelSet state = cond;
  state.features.resize(8 * state.size());
  for (size_t i = 0; i < state.size(); ++i) {
    const size_t e = splitmix64(seed * 0x9E3779B97F4A7C15ull + state.keys[i]) % fine.size();
    std::copy_n(&fine.features[8 * e], 8, &state.features[8 * i]);
  }
  while (state.resolution < fine.resolution) {
    state = upsample(state);
    const VoxelSet level = downsample_voxels(fine, fine.resolution / state.resolution);
    patch::ExemplarPatches patches;
    EXG_RETURN_IF_ERROR(patches.build(level, par));
    VoxelSet next;
    EXG_RETURN_IF_ERROR(patch::patch_consistency(patches, state, pp, par, next, out.source));
    state = std::move(next);
  }
  out.voxels = std::move(state);
  return Status();
}

}  // namespace

const char* method_name(Method m) {
  switch (m) {
    case Method::full: return "full";
    case Method::full_strict: return "full-strict";
    case Method::gca: return "gca";
    case Method::voxel_nn: return "voxel-nn";
    case Method::patch_nn: return "patch-nn";
    case Method::patch_only: return "patch-only";
  }
  return "?";
}

Status parse_method(const std::string& name, Method& out) {
  for (Method m : {Method::full, Method::full_strict, Method::gca, Method::voxel_nn, Method::patch_nn, Method::patch_only})
    if (name == method_name(m)) {
      out = m;
      return Status();
    }
  return Status(StatusCode::invalid_argument, "unknown method '" + name + "' (full, full-strict, gca, voxel-nn, patch-nn, patch-only)");
}

VoxelSet downsample_voxels(const VoxelSet& fine, uint32_t factor) {
  if (factor <= 1) return fine;
  const uint32_t r = fine.resolution / factor;
  std::map<uint32_t, std::vector<double>> sums;
  for (size_t i = 0; i < fine.size(); ++i) {
    uint32_t c[3];
    VoxelSet::coords_of(fine.keys[i], fine.resolution, c);
    std::vector<double>& s = sums[VoxelSet::key_of(c[0] / factor, c[1] / factor, c[2] / factor, r)];
    s.resize(8, 0.0);
    for (int k = 0; k < 8; ++k) s[static_cast<size_t>(k)] += fine.features[8 * i + static_cast<size_t>(k)];
  }
  VoxelSet out;
  out.resolution = r;
  for (const auto& [key, s] : sums) {
    float f[8];
    for (int k = 0; k < 8; ++k) f[k] = static_cast<float>(s[static_cast<size_t>(k)]);
    normalize_halves(f);
    out.keys.push_back(key);
    out.features.insert(out.features.end(), f, f + 8);
  }
  return out;
}

Status run_method(Method m, const PreparedExemplar& ex, const VoxelSet& cond, const gca::GenerateParams& gp,
                  const patch::PatchParams& pp, const Parallel& par, MethodResult& out) {
  const auto t0 = std::chrono::steady_clock::now();
  out = MethodResult();
  if (m == Method::patch_only) {
    patch::PatchParams p = pp;
    p.source_balance = 0;
    EXG_RETURN_IF_ERROR(patch_only(ex, cond, gp.seed, p, par, out));
  } else {
    VoxelSet gca_out;
    EXG_RETURN_IF_ERROR(gca::generate(ex.weights(), cond, ex.fine_resolution(), gp, par, gca_out));
    if (m == Method::gca) {
      out.voxels = std::move(gca_out);
    } else if (m == Method::voxel_nn) {
      EXG_RETURN_IF_ERROR(match_voxels_nn(ex.patches().voxels(), gca_out, par, out.source));
      out.voxels = std::move(gca_out);
      for (size_t i = 0; i < out.voxels.size(); ++i)
        std::copy_n(&ex.patches().voxels().features[8 * static_cast<size_t>(out.source[i])], 8, &out.voxels.features[8 * i]);
    } else {
      patch::PatchParams p = pp;
      if (m == Method::patch_nn) p.iterations = 1, p.vote_iterations = 0;
      // full: the product's coverage guard, as generate_scene sets it; full-strict: METHOD's vote alone.
      if (m == Method::full && p.keep_coverage_cell == 0) p.keep_coverage_cell = ex.fine_resolution() / ex.coarse_resolution();
      if (m == Method::full_strict) p.keep_coverage_cell = 0;
      if (m != Method::full) p.source_balance = 0;  // the paper's variants match plainly
      EXG_RETURN_IF_ERROR(patch::patch_consistency(ex.patches(), gca_out, p, par, out.voxels, out.source));
    }
  }
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return Status();
}

}  // namespace exg
