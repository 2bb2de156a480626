// The offline bake: exemplar scene -> selection (select/selection.h) -> region ->
// canonical Gaussians -> voxel hierarchy and 8-d features -> quantised Gaussian
// bank -> bundle contents. Deterministic: the same scene and options give the
// same bytes with any thread count.
#pragma once

#include <string>
#include <vector>

#include "bake/bundle_file.h"
#include "core/parallel.h"
#include "select/region.h"
#include "select/selection_spec.h"

namespace exg {

struct BakeOptions {
  RegionOptions region;
  float opacity_threshold = 0.1f;
  uint32_t finest_resolution = 128;
  uint32_t fine_resolution = 64;
  uint32_t coarse_resolution = 16;
  SelectionSpec selection;  // clustering and steps (select/selection_spec.h); default: everything
  // The capture's physical scale (at most one of the two; neither: not recorded):
  // metres per source unit, or the height in metres of what the bake keeps
  // (the kept Gaussians' centres along up), from which it is derived.
  float metres_per_unit = 0;
  float height_m = 0;
  std::string source_name;
  std::string credit;
  std::string licence;
};

struct BakeReport {
  size_t source_gaussians = 0;
  size_t selected_gaussians = 0;   // in kept clusters and inside the region
  size_t bank_gaussians = 0;       // in occupied fine voxels
  std::vector<std::pair<uint32_t, size_t>> voxels;  // (resolution, occupied) finest first
  std::vector<uint64_t> cluster_sizes;
  double features_ms = 0, kmeans_ms = 0, voxelize_ms = 0, bank_ms = 0, total_ms = 0;
};

struct BakeResult {
  BundleContents contents;
  BakeReport report;
  std::vector<uint32_t> cluster_of;   // per source Gaussian
  GaussianScene bank_reference;       // the unquantised bank (canonical), for quality checks
};

Status bake_exemplar(const GaussianScene& scene, const BakeOptions& options, const Parallel& par, BakeResult& out);

}  // namespace exg
