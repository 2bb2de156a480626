// Rotation of real spherical-harmonics colour coefficients (bands 1..3) so that a
// Gaussian rotated by R shows, in direction R d, the colour it showed in d.
#pragma once

#include "core/math3.h"

namespace exg {

struct ShRotation {
  float band1[3 * 3];
  float band2[5 * 5];
  float band3[7 * 7];
};

// Per-band matrices for rotation R (proper, orthonormal).
ShRotation make_sh_rotation(const Mat3& R);

// Rotates coefficients in place; coeffs is K*3 floats, coefficient-major with RGB
// innermost (GaussianScene layout), K = (degree+1)^2. Band 0 is unchanged.
void rotate_sh(const ShRotation& rot, int degree, float* coeffs);

}  // namespace exg
