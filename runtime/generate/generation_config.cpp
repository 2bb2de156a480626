#include "generate/generation_config.h"

#include <cmath>
#include <string>

namespace exg {

Status validate_generation_config(const GenerationConfig& c) {
  auto bad = [](const std::string& m) { return Status(StatusCode::invalid_argument, m); };
  const uint32_t max = defaults::kMaxSteps;
  if (c.gca_steps > max || c.gca_mode_steps > max) return bad("GCA steps must be at most " + std::to_string(max));
  if (c.max_gca_voxels == 0) return bad("max GCA voxels must be positive");
  if (c.search != patch::SearchMode::exact && c.search != patch::SearchMode::fast) return bad("unknown search mode");
  if (!(c.max_scale_voxels > 0 && std::isfinite(c.max_scale_voxels))) return bad("max_scale_voxels must be positive");
  if (!(c.placement.scale > 0 && std::isfinite(c.placement.scale)))
    return bad("the placement's scale must be positive and finite");
  return patch::validate_patch_params(patch_stage(c, 1));
}

gca::GenerateParams gca_stage(const GenerationConfig& c) {
  gca::GenerateParams g;
  g.stochastic_steps = c.gca_steps;
  g.mode_steps = c.gca_mode_steps;
  g.seed = c.seed;
  g.max_voxels = c.max_gca_voxels;
  return g;
}

patch::PatchParams patch_stage(const GenerationConfig& c, uint32_t coverage_cell) {
  patch::PatchParams p;
  p.iterations = c.patch_iterations;
  p.vote_iterations = c.vote_iterations;
  p.feature_weight = c.feature_weight;
  p.geometry_limit_sq = c.geometry_limit_sq;
  p.mode = c.search;
  p.fast.rounds = c.fast_rounds;
  p.fast.cold_rounds = c.fast_cold_rounds;
  p.fast.random_global = c.fast_random;
  p.fast.seed = c.seed;
  p.keep_coverage_cell = c.keep_coverage ? coverage_cell : 0;
  p.context_cell = c.coarse_context ? coverage_cell : 0;
  p.source_balance = c.source_balance;
  return p;
}

}  // namespace exg
