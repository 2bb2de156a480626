// The generation methods `excellgen eval` compares (the paper's ablations), each
// producing fine voxels with features from a coarse conditioning, all from one
// GenerationConfig and through the runtime's pipeline (generate_voxels) where
// they share its stages:
//   full        the pipeline as `generate` runs it: GCA, then patch consistency
//   full-strict the same with the paper's strict vote and plain nearest-neighbour sources
//   gca         GCA output alone (features as the network predicts them)
//   voxel-nn    GCA, then each voxel takes its nearest exemplar voxel by feature (patch size 1)
//   patch-nn    GCA, then one nearest-patch matching without voting
//   patch-only  no GCA: coarse-to-fine patch synthesis from the conditioning (16 -> 32 -> 64)
#pragma once

#include <string>
#include <vector>

#include "generate/scene_generator.h"

namespace exg {

enum class Method { full, full_strict, gca, voxel_nn, patch_nn, patch_only };

const char* method_name(Method m);
Status parse_method(const std::string& name, Method& out);

struct MethodResult {
  VoxelSet voxels;
  std::vector<uint32_t> source;  // exemplar fine voxel per voxel (empty for gca)
  double ms = 0;
};

Status run_method(Method m, const PreparedExemplar& ex, const VoxelSet& conditioning, const GenerationConfig& config,
                  const Parallel& par, MethodResult& out);

// An exemplar level at a coarser resolution: a voxel wherever a child is
// occupied, features the mean of the children's with each half re-normalised.
VoxelSet downsample_voxels(const VoxelSet& fine, uint32_t factor);

}  // namespace exg
