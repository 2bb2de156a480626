// Spherical-harmonics colour of a Gaussian, in the real SH basis, ordering and
// signs the original 3DGS trainer uses (so trained captures display as trained).
// Coefficients are coefficient-major with RGB innermost: coeffs[k*3 + c].
#pragma once

#include "scene/gaussian_scene.h"  // kShC0, sh_coeff_count

namespace exg {

inline constexpr float kShC1 = 0.4886025119029199f;
inline constexpr float kShC2[5] = {1.0925484305920792f, -1.0925484305920792f, 0.31539156525252005f,
                                   -1.0925484305920792f, 0.5462742152960396f};
inline constexpr float kShC3[7] = {-0.5900435899266435f, 2.890611442640554f, -0.4570457994644658f,
                                   0.3731763325901154f,  -0.4570457994644658f, 1.445305721320277f,
                                   -0.5900435899266435f};

// Basis values Y_k(dir) for k < sh_coeff_count(degree), signs included (band 1 is
// -C1*y, C1*z, -C1*x). `dir` must be unit length; degree is clamped to 0..3.
void sh_basis(int degree, const float dir[3], float* out);

// Raw sum over k of Y_k(dir) * coeffs[k*3 + c]: no +0.5 offset, no clamp.
void eval_sh_sum(int degree, const float* coeffs, const float dir[3], float out_rgb[3]);

// Displayed colour: raw sum + 0.5, each channel clamped at 0 (no upper clamp).
void eval_sh_color(int degree, const float* coeffs, const float dir[3], float out_rgb[3]);

}  // namespace exg
