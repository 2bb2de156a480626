// Coarser levels of detail for a splat set: the Gaussians inside each cell of a
// regular grid merged into one that keeps their weighted mean and covariance
// (the second moment of the mixture), their coverage (alpha times area, with
// the rasterizer's screen dilation where the level is drawn, capped by their
// optical depth over the merged footprint) and their colour weighted by
// opacity times projected area. Used
// by the renderer for sets whose cells project to about a pixel, where the
// mixture and its moment-matched Gaussian render alike.
#pragma once

#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg {

// A renderer's lod_pixels that keeps every level's picture within 35 dB of
// full detail where it is first chosen (tests/unit/test_lod.cpp measures it).
constexpr float kSuggestedLodPixels = 1.0f;

// One level: the Gaussians of `scene` merged per cube of side `cell` (the grid
// anchored at the origin of the scene's space). Gaussians with a non-finite
// position or scale, or a zero rotation, are left out; SH degree and axes are
// kept; features are dropped.
// `dilation` (a variance in the scene's units, 0: none) widens every member's
// and the result's footprint where coverage is counted, as a rasterizer's
// screen-space dilation does where the level is drawn.
GaussianScene merge_cells(const GaussianScene& scene, float cell, double dilation = 0.0);

struct LodLevel {
  float cell = 0;  // side of the cells merged
  GaussianScene scene;
};

// Levels with cells finest_cell * 2^k, k = 0 .. max_levels - 1, each kept only
// when it has at most 2/3 the Gaussians of the level kept before it (the full
// scene first); invalid_argument for a cell that is not finite and positive.
// The levels are merged in parallel through `par` (the same result for any
// thread count), each for being drawn where its cell spans `lod_pixels` pixels.
Status build_lod_levels(const GaussianScene& scene, float finest_cell, int max_levels, std::vector<LodLevel>& out,
                        const Parallel& par = Parallel{}, float lod_pixels = kSuggestedLodPixels);

// Symmetric 3x3 (xx xy xz yy yz zz) as eigenvalues and unit eigenvectors
// (columns of `vectors`, row-major, a proper rotation) by cyclic Jacobi sweeps.
void symmetric_eigen3(const double sigma[6], double values[3], double vectors[9]);

}  // namespace exg
