// De-quantises a bundle's Gaussian bank into a scene in canonical space
// (used by assembly and by the quality checks of the baker).
#pragma once

#include "bundle/bundle.h"
#include "scene/gaussian_scene.h"

namespace exg {

// Every Gaussian of the bank, in bank order (voxel by voxel).
void decode_bank(const Bundle& bundle, GaussianScene& out);

// Decodes Gaussian `index` whose cell is the fine voxel (x, y, z); writes into
// slot `slot` of an already sized scene.
void decode_bank_gaussian(const Bundle& bundle, uint32_t index, uint32_t x, uint32_t y, uint32_t z,
                          GaussianScene& out, size_t slot);

}  // namespace exg
