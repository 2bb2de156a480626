// The network weights stored in a bundle's weights section, checked against the
// architecture they claim (every tensor present with the declared shape).
#pragma once

#include "bundle/bundle.h"
#include "generate/gca/unet.h"
#include "grid/voxel_set.h"

namespace exg::gca {

// Fails with StatusCode::unsupported when the bundle is untrained.
Status weights_from_bundle(const Bundle& bundle, Weights& out);

// The exemplar's voxels of one stored level (fine or coarse) with features as floats.
Status exemplar_level(const Bundle& bundle, uint32_t resolution, VoxelSet& out);

}  // namespace exg::gca
