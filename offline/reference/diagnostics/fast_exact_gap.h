// How far the fast search (PatchMatch) is from the exact one: on every
// iteration's matching, the exact search runs on the same generated patches and
// the gap is recorded (the last iteration's is kept). For the patch benchmark and
// tests; costs an exact search per iteration.
#pragma once

#include "generate/patch/patch_consistency.h"

namespace exg::patch {

struct FastExactGap {
  double exact_share = -1;  // fraction of matches whose distance equals the exact optimum
  double mean_excess = -1;  // mean distance above the optimum
  uint32_t iterations = 0;  // matchings measured
};

// An observer for PatchParams::observer writing into `gap` (which must outlive the run).
MatchObserver fast_exact_gap_observer(FastExactGap& gap);

}  // namespace exg::patch
