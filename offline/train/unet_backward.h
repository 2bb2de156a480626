// Backward pass of the GCA U-Net over the tape its forward pass recorded
// (runtime/generate/gca/unet.h), so the trainer differentiates exactly the network the
// runtime runs.
#pragma once

#include <vector>

#include "generate/gca/unet.h"

namespace exg::gca {

// Expects tape.buffers[tape.output].grad = dL/d(output). Accumulates dL/d(weights)
// into `grad` (size w.data.size()).
void backward(const Weights& w, Tape& tape, std::vector<float>& grad, const Parallel& par);

// Gives the tape's head map (candidates reading level 0 through the L1 ball)
// the transpose its backward pass needs, looked up the other way (the ball is
// symmetric: input i reads candidate i + offset k' through weight kernel-1-k')
// in parallel. Optional; without it backward builds the transpose from the map,
// serially (the largest single step of a training iteration's backward pass).
void attach_head_transpose(const NetworkInput& input, Tape& tape, const Parallel& par);

}  // namespace exg::gca
