// The `--volume` argument of generate and eval: exemplar (the bundle's own
// coarse voxels), box:x0,y0,z0,x1,y1,z1 (canonical units) or mesh:FILE.glb
// (the mesh fitted into the canonical cube and voxelised at its surface).
#pragma once

#include <string>

#include "bundle/bundle.h"
#include "grid/voxel_set.h"

namespace exg::cli {

Status parse_volume(const std::string& spec, const Bundle& bundle, VoxelSet& cond, bool& is_exemplar);

}  // namespace exg::cli
