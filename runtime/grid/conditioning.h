// Conditioning builders: turn a level designer's volume into the coarse voxels
// (a VoxelSet at the bundle's coarse resolution, canonical space) that GCA
// generation is conditioned on. Every builder validates its input and returns a
// Status naming what is wrong (invalid_argument); `out` is written only on
// success. Common rules: resolution in 1..1024; coordinates finite and within
// +-1000 canonical units (larger ones are a units mistake; the part of a volume
// outside [-1, 1)^3 is clipped); a volume that covers no cell is an error.
// Output keys are sorted, features empty.
#pragma once

#include <cstdint>
#include <vector>

#include "core/status.h"
#include "grid/voxel_set.h"

namespace exg {

// Cells whose centres lie inside the axis-aligned box [lo, hi] (canonical units).
Status conditioning_from_box(const float lo[3], const float hi[3], uint32_t coarse_resolution, VoxelSet& out);

// Cells whose centres lie inside the box centre + rotation * [-h, h]^3: the
// columns of the row-major `rotation` (orthonormal within 1e-3) are the box's
// axes in canonical space, `half_extents` h > 0 its half sizes along them.
Status conditioning_from_oriented_box(const float center[3], const float half_extents[3],
                                      const float rotation_row_major[9], uint32_t coarse_resolution, VoxelSet& out);

// An explicit list of coarse cells, 3 coordinates (x, y, z) per cell, each in
// [0, coarse_resolution); duplicates are merged.
Status conditioning_from_cells(const std::vector<uint32_t>& cell_xyz, uint32_t coarse_resolution, VoxelSet& out);

// Cells holding at least one point (canonical units, 3 floats each; points
// outside [-1, 1)^3 are skipped): the bake's own rule for an exemplar's coarse
// level (a cell is occupied iff a kept Gaussian's centre lies in it, the same
// float arithmetic), so the kept Gaussians of another capture condition a
// generation on that capture's shape (appearance transfer).
Status conditioning_from_points(const std::vector<float>& positions, uint32_t coarse_resolution, VoxelSet& out);

enum class MeshFill { surface, solid };

// A triangle mesh (positions in canonical units, 3 floats per vertex; 3 indices
// per triangle) voxelised into the coarse grid: `surface` marks every cell a
// triangle overlaps (exact triangle/box overlap test); `solid` also fills the
// cells inside a closed mesh (parity of ray crossings along +x per cell centre).
// Cells are closed boxes in the overlap test, so a face lying exactly on a cell
// boundary marks the cells on both sides. Zero-area triangles are skipped.
Status conditioning_from_mesh(const std::vector<float>& positions, const std::vector<uint32_t>& indices,
                              MeshFill fill, uint32_t coarse_resolution, VoxelSet& out);

// A height field over the x-z plane of canonical space: `heights` is
// samples_x x samples_z row-major (z outer), values in canonical y, sample (i, k)
// at x = -1 + 2i/(samples_x-1), z = -1 + 2k/(samples_z-1) (one sample along an
// axis: constant along it). A cell is marked where the surface y = h(x, z)
// (bilinear) passes through it, plus `thickness` cells below it.
Status conditioning_from_height_field(const std::vector<float>& heights, uint32_t samples_x, uint32_t samples_z,
                                      uint32_t thickness, uint32_t coarse_resolution, VoxelSet& out);

// Maps the mesh's bounding box uniformly (aspect kept) into [-1+margin, 1-margin]^3,
// centred: for evaluating meshes of any units against an exemplar.
void fit_positions_to_canonical(std::vector<float>& positions, float margin);

}  // namespace exg
