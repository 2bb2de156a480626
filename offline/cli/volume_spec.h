// The `--volume` argument of generate and eval: exemplar (the bundle's own
// coarse voxels), box:x0,y0,z0,x1,y1,z1 (canonical units), exemplar-box:...
// (the exemplar's own coarse voxels inside that box: a part of the exemplar),
// mesh:FILE.glb (the mesh fitted into the canonical cube and voxelised at its
// surface) or scene:FILE (another splat capture's occupancy, fitted and
// voxelised as the bake does: appearance transfer).
#pragma once

#include <string>

#include "bundle/bundle.h"
#include "grid/voxel_set.h"

namespace exg::cli {

Status parse_volume(const std::string& spec, const Bundle& bundle, VoxelSet& cond, bool& is_exemplar);

}  // namespace exg::cli
