// Structure metrics for `excellgen eval` (issue 14): does a result keep its
// exemplar's parts in their places, and how does it compare with chance?
// Every figure has a baseline beside it in eval's output, so a number can be read
// without knowing the exemplar.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "grid/voxel_set.h"

namespace exg {

// Mean over the voxels of `from` of the Euclidean distance (in voxels of their
// grid) to the nearest voxel of `to` (exact: a separable squared distance
// transform of `to`). Empty `from`: 0; empty `to` (from not empty): NaN; sets of
// different resolutions: NaN.
double chamfer(const VoxelSet& from, const VoxelSet& to);

// `count` fine voxels (resolution `fine_resolution`) drawn uniformly without
// replacement from the fine cells inside the cells of `conditioning` (all of
// them when count exceeds that), a pure function of `seed`. No features.
VoxelSet random_fill(const VoxelSet& conditioning, uint32_t fine_resolution, size_t count, uint64_t seed);

// For each cell of `conditioning`: the distance between the mean feature of the
// result's fine voxels in it and the mean feature of the exemplar's fine voxels
// in it (a cell without voxels has mean feature 0); averaged over the cells that
// hold exemplar voxels. Both sets need features.
struct LayoutError {
  double result = 0;    // the figure for the result
  double shuffled = 0;  // the same with the exemplar's cell means shuffled among the cells (8 shuffles)
  double ratio() const { return shuffled > 0 ? result / shuffled : 0.0; }  // 1 = no better than shuffled
};
LayoutError layout_error(const VoxelSet& result, const VoxelSet& exemplar, const VoxelSet& conditioning);

// Total variation distance between the histogram of the exemplar's voxels over
// `bands` equal bands along y (up in canonical space) and the histogram of the
// exemplar voxels that the result copies: each result voxel counts its source
// (an index into exemplar.keys). 0 = the result draws on every height in the
// exemplar's proportions; 1 = on heights the exemplar does not have.
double height_profile_tv(const VoxelSet& exemplar, const std::vector<uint32_t>& source, uint32_t bands = 8);

// How the result uses the exemplar's voxels (each result voxel counts its
// source): the mean number of occupied cells in the sources' 5x5x5 patches
// against the mean over all exemplar voxels (below: the search prefers sparse
// patches, above: dense ones), the share of exemplar voxels used at all, and
// the share of the result supplied by the most used 5% of exemplar voxels
// (0.05 when every voxel is used equally; large: a few "hub" patches win most
// searches).
struct SourceUse {
  double sources = 0, exemplar = 0;
  double distinct_share = 0, top5_share = 0;
};
SourceUse source_use(const VoxelSet& exemplar, const std::vector<uint32_t>& source);

}  // namespace exg
