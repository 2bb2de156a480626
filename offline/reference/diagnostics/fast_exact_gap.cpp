#include "reference/diagnostics/fast_exact_gap.h"

namespace exg::patch {
namespace {

Status measure(void* user, const ExemplarPatches& exemplar, const PatchSet& generated, float feature_weight,
               const std::vector<uint32_t>& match, const std::vector<float>& dist, const Parallel& par) {
  FastExactGap& gap = *static_cast<FastExactGap*>(user);
  const size_t n = match.size();
  if (n == 0 || dist.size() != n) return Status();
  std::vector<uint32_t> exact_match;
  std::vector<float> exact_dist;
  EXG_RETURN_IF_ERROR(search_exact(exemplar.patches(), generated, feature_weight, par, exact_match, exact_dist));
  size_t same = 0;
  double excess = 0;
  for (size_t g = 0; g < n; ++g) {
    same += dist[g] == exact_dist[g];
    excess += static_cast<double>(dist[g]) - exact_dist[g];
  }
  gap.exact_share = static_cast<double>(same) / static_cast<double>(n);
  gap.mean_excess = excess / static_cast<double>(n);
  ++gap.iterations;
  return Status();
}

}  // namespace

MatchObserver fast_exact_gap_observer(FastExactGap& gap) {
  MatchObserver o;
  o.on_matches = measure;
  o.user = &gap;
  return o;
}

}  // namespace exg::patch
