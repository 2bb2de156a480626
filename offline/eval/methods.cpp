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
    const size_t e = splitmix64(seed * kGoldenGamma + state.keys[i]) % fine.size();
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

Status run_method(Method m, const PreparedExemplar& ex, const VoxelSet& cond, const GenerationConfig& config,
                  const Parallel& par, MethodResult& out) {
  const auto t0 = std::chrono::steady_clock::now();
  out = MethodResult();
  // The paper's variants: strict majority votes and plain nearest-neighbour sources.
  GenerationConfig paper = config;
  paper.keep_coverage = false;
  paper.coarse_context = false;
  paper.source_balance = 0;
  GeneratedVoxels g;
  if (m == Method::patch_only) {
    EXG_RETURN_IF_ERROR(patch_only(ex, cond, config.seed, patch_stage(paper, 0), par, out));
  } else if (m == Method::full || m == Method::full_strict) {
    EXG_RETURN_IF_ERROR(generate_voxels(ex, cond, m == Method::full ? config : paper, PipelineStage::patch, par, g));
  } else if (m == Method::patch_nn) {
    paper.patch_iterations = 1, paper.vote_iterations = 0;  // one matching, no vote
    EXG_RETURN_IF_ERROR(generate_voxels(ex, cond, paper, PipelineStage::patch, par, g));
  } else {
    EXG_RETURN_IF_ERROR(generate_voxels(ex, cond, config, PipelineStage::gca, par, g));
    if (m == Method::voxel_nn) {
      EXG_RETURN_IF_ERROR(match_voxels_nn(ex.patches().voxels(), g.voxels, par, g.source));
      for (size_t i = 0; i < g.voxels.size(); ++i)
        std::copy_n(&ex.patches().voxels().features[8 * static_cast<size_t>(g.source[i])], 8, &g.voxels.features[8 * i]);
    }
  }
  if (m != Method::patch_only) {
    out.voxels = std::move(g.voxels);
    out.source = std::move(g.source);
  }
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return Status();
}

}  // namespace exg
