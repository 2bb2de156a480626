// The generation's documented defaults, written once. The stage parameter
// structs, the whole-volume configuration, the C API's "0 means default"
// translation and the CLI's option defaults all read them from here.
#pragma once

#include <cstdint>

namespace exg::defaults {

constexpr uint64_t kSeed = 1;                // seeds start at 1 (a zero C descriptor field means this one)
constexpr uint32_t kGcaSteps = 7;            // stochastic GCA steps
constexpr uint32_t kGcaModeSteps = 1;        // mode-seeking GCA steps
constexpr uint32_t kMaxGcaVoxels = 2000000;  // a GCA state never grows beyond this (memory bound)
constexpr uint32_t kPatchIterations = 7;
constexpr uint32_t kVoteIterations = 5;      // of the patch iterations (capped by them)
constexpr float kFeatureWeight = 0.5f;       // w of the patch distance
constexpr float kGeometryLimitSq = 2.0f;     // a voted cell's squared distance to the GCA output, voxels
constexpr uint32_t kFastRounds = 4;          // PatchMatch rounds with a warm start
constexpr uint32_t kFastColdRounds = 8;      // and without one
constexpr uint32_t kFastRandom = 2;          // uniformly drawn exemplar candidates per patch and round
constexpr float kSourceBalance = 0.5f;       // the product's source balancing strength (0: plain nearest neighbour)
constexpr float kMaxScaleVoxels = 2.0f;      // exported Gaussian scales clamped to this many fine voxels
constexpr uint32_t kMaxSteps = 64;           // upper bound of the step and iteration counts a caller may ask for

}  // namespace exg::defaults
