// The GCA network's starting weights for training, a pure function of the seed:
// He-uniform convs, zero biases, unit GN scales; the last conv of each residual
// block starts at zero so blocks start as identity; a low occupancy prior.
#pragma once

#include <cstdint>

#include "generate/gca/unet.h"

namespace exg::gca {

void initialize_weights(Weights& w, uint64_t seed);

}  // namespace exg::gca
