// Backward pass of the GCA U-Net over the tape its forward pass recorded
// (runtime/gca/unet.h), so the trainer differentiates exactly the network the
// runtime runs.
#pragma once

#include <vector>

#include "gca/unet.h"

namespace exg::gca {

// Expects tape.buffers[tape.output].grad = dL/d(output). Accumulates dL/d(weights)
// into `grad` (size w.data.size()).
void backward(const Weights& w, Tape& tape, std::vector<float>& grad, const Parallel& par);

}  // namespace exg::gca
