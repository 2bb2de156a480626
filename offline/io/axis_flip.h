// RUB <-> RDF: the flip F = diag(1,-1,-1), a 180 degree rotation about x, between
// the +y-up convention (SPZ, glTF-style, canonical bundle space) and the y-down
// convention of PLY captures (3DGS/COLMAP, what every PLY reader assumes).
// Position -> (x,-y,-z), quaternion (w,x,y,z) -> (w,x,-y,-z), and each real SH
// basis function picks up (-1)^(number of y and z factors of its monomial); in
// the 3DGS coefficient order:
//   degree 1 (y, z, x):                                  - - +
//   degree 2 (xy, yz, 3z^2-1, xz, x^2-y^2):              - + + - +
//   degree 3 (y(3x^2-y^2), xyz, y(5z^2-1), z(5z^2-3),
//             x(5z^2-1), z(x^2-y^2), x(x^2-3y^2)):       - + - - + - +
// F is its own inverse, so the same signs convert either way.
#pragma once

#include "scene/gaussian_scene.h"

namespace exg::io {

// Sign of SH coefficient k = 1..15 (index k - 1) under F.
constexpr float kFlipShSign[15] = {-1, -1, 1, -1, 1, 1, -1, 1, -1, 1, -1, -1, 1, -1, 1};

// The same Gaussians in RDF / RUB axes (a copy; a scene already there, or of
// unknown axes, is returned as is).
GaussianScene in_rdf_axes(const GaussianScene& scene);
GaussianScene in_rub_axes(const GaussianScene& scene);

// glTF (+y up) from and to an RDF capture the way PlayCanvas's splat-transform
// and SuperSplat convert PLY to GLB: a 180 degree turn about z, G = diag(-1,-1,1)
// (x,y -> -x,-y; quaternion (w,x,y,z) -> (w,-x,-y,z); SH signs (-1)^(x and y
// factors)). It differs from F by a half turn about the up axis (SPZ's
// convention is F, glTF tools' is G), so a capture faces the same way in both
// tools' GLB. rdf_to_gltf takes an RDF scene to glTF axes (tagged RUB, +y up);
// gltf_to_rdf undoes it (G is its own inverse).
constexpr float kTurnZShSign[15] = {-1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1, 1, -1};
GaussianScene rdf_to_gltf(const GaussianScene& rdf);
GaussianScene gltf_to_rdf(const GaussianScene& gltf);

}  // namespace exg::io
