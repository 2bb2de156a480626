// Everything that decides what one generation makes, in one place: the C API,
// `excellgen generate` and `eval`, the cache key and the sample host all start
// from GenerationConfig{} (generation_defaults.h) and hand it to the pipeline,
// which derives each stage's parameters from it (gca_stage, patch_stage).
//
// One seed: the GCA keys its noise by (seed, step, voxel) and PatchMatch its
// candidates by (seed, iteration, round, patch), each with its own mixing, so
// the two stages draw independent streams from the same seed.
#pragma once

#include <cstddef>
#include <cstdint>

#include "core/math3.h"
#include "core/status.h"
#include "generate/gca/generate.h"
#include "generate/generation_defaults.h"
#include "generate/patch/patch_consistency.h"

namespace exg {

struct GenerationConfig {
  uint64_t seed = defaults::kSeed;
  // GCA
  uint32_t gca_steps = defaults::kGcaSteps;
  uint32_t gca_mode_steps = defaults::kGcaModeSteps;
  uint32_t max_gca_voxels = defaults::kMaxGcaVoxels;
  // Patch consistency
  uint32_t patch_iterations = defaults::kPatchIterations;
  uint32_t vote_iterations = defaults::kVoteIterations;
  float feature_weight = defaults::kFeatureWeight;
  float geometry_limit_sq = defaults::kGeometryLimitSq;
  patch::SearchMode search = patch::SearchMode::exact;
  uint32_t fast_rounds = defaults::kFastRounds;
  uint32_t fast_cold_rounds = defaults::kFastColdRounds;
  uint32_t fast_random = defaults::kFastRandom;
  // Beyond the paper (README): voting never empties a conditioning cell the GCA
  // filled (false: the paper's strict majority), and final sources are balanced
  // against hub patches with this strength (0: the paper's plain nearest neighbour).
  bool keep_coverage = true;
  float source_balance = defaults::kSourceBalance;
  // Beyond the paper: the patch distance also compares the patches' coarse
  // context, the occupied conditioning cells around them (patch/coarse_context.h),
  // so sources come from the exemplar's parts where the coarse shape says
  // (false: the paper's fine patch alone).
  bool coarse_context = true;
  // Assembly and result
  Similarity placement;  // canonical -> world (applied after the cache)
  float max_scale_voxels = defaults::kMaxScaleVoxels;
  size_t memory_budget_bytes = 0;  // 0: no limit; else refuse (out_of_memory) a larger result
};

// invalid_argument naming the field and its range, else ok.
Status validate_generation_config(const GenerationConfig& c);

// The stages' parameters from the configuration. `coverage_cell` is the
// fine/coarse ratio of the bundle (the conditioning cell in fine voxels).
gca::GenerateParams gca_stage(const GenerationConfig& c);
patch::PatchParams patch_stage(const GenerationConfig& c, uint32_t coverage_cell);

}  // namespace exg
