// The 3D covariance of a Gaussian as the 3DGS preprocess computes it, shared by
// the Vulkan upload and the CPU reference rasterizer so both see the same bits.
#pragma once

namespace exg {

// Sigma = R S S^T R^T from log scales and a w-first quaternion (normalised
// here); sigma = xx, xy, xz, yy, yz, zz. False for a zero or non-finite
// quaternion or a non-finite result.
bool gaussian_covariance3d(const float* log_scale, const float* quat, float sigma[6]);

}  // namespace exg
