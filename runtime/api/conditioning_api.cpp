// Conditioning builders through the C API. Besides the builders' own checks,
// an empty volume and a volume that misses the grid get their own result codes.
#include <cmath>
#include <string>

#include "api/api_internal.h"
#include "grid/conditioning.h"

namespace {

// Does the axis-aligned box [lo, hi] touch the canonical cube [-1, 1]^3?
bool touches_grid(const float lo[3], const float hi[3]) {
  for (int a = 0; a < 3; ++a)
    if (hi[a] < -1.0f || lo[a] > 1.0f) return false;
  return true;
}

exg_result finish(exg_context* ctx, const exg::Status& st, exg::VoxelSet&& cells, const char* fn, exg_conditioning** out) {
  if (!st.ok()) {
    if (st.message().find("covers no cell") != std::string::npos)
      return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, std::string(fn) + ": " + st.message());
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_CONDITIONING_INVALID, std::string(fn) + ": " + st.message());
  }
  exg_conditioning* c = ctx->make<exg_conditioning>();
  if (!c) return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, std::string(fn) + ": allocation failed");
  c->ctx = ctx;
  c->cells = std::move(cells);
  c->xyz.reserve(3 * c->cells.size());
  for (uint32_t k : c->cells.keys) {
    uint32_t xyz[3];
    exg::VoxelSet::coords_of(k, c->cells.resolution, xyz);
    c->xyz.insert(c->xyz.end(), xyz, xyz + 3);
  }
  *out = c;
  return EXG_OK;
}

#define EXG_CONDITIONING_PROLOGUE(fn)                                                                      \
  if (!ctx) return EXG_ERROR_NULL_POINTER;                                                                 \
  if (!bundle || !out) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, fn ": NULL argument"); \
  *out = nullptr;                                                                                          \
  const uint32_t coarse = bundle->bundle.metadata().coarse_resolution

}  // namespace

extern "C" {

exg_result exg_conditioning_from_cells(exg_context* ctx, const exg_bundle* bundle, const uint32_t* cells_xyz, size_t count,
                                       exg_conditioning** out) {
  EXG_CONDITIONING_PROLOGUE("exg_conditioning_from_cells");
  if (count == 0)
    return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, "exg_conditioning_from_cells: no cells given");
  if (!cells_xyz) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_conditioning_from_cells: cells_xyz is NULL");
  try {
    for (size_t i = 0; i < 3 * count; ++i)
      if (cells_xyz[i] >= coarse)
        return ctx->fail(EXG_ERROR_OUTSIDE_GRID, EXG_MSG_CONDITIONING_OUTSIDE_GRID,
                         "exg_conditioning_from_cells: cell " + std::to_string(i / 3) + " has coordinate " +
                             std::to_string(cells_xyz[i]) + ", outside the " + std::to_string(coarse) + "^3 grid");
    exg::VoxelSet v;
    const exg::Status st = exg::conditioning_from_cells(std::vector<uint32_t>(cells_xyz, cells_xyz + 3 * count), coarse, v);
    return finish(ctx, st, std::move(v), "exg_conditioning_from_cells", out);
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_conditioning_from_cells: out of memory");
  }
}

exg_result exg_conditioning_from_points(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                        size_t count, exg_conditioning** out) {
  EXG_CONDITIONING_PROLOGUE("exg_conditioning_from_points");
  if (count == 0)
    return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, "exg_conditioning_from_points: no points given");
  if (!positions) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_conditioning_from_points: positions is NULL");
  if (count > (size_t{1} << 32))
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_CONDITIONING_INVALID, "exg_conditioning_from_points: more than 2^32 points");
  try {
    exg::VoxelSet v;
    const exg::Status st = exg::conditioning_from_points(std::vector<float>(positions, positions + 3 * count), coarse, v);
    if (!st.ok() && st.message().find("covers no cell") != std::string::npos)  // finite points, none inside
      return ctx->fail(EXG_ERROR_OUTSIDE_GRID, EXG_MSG_CONDITIONING_OUTSIDE_GRID,
                       "exg_conditioning_from_points: every point lies outside the canonical cube [-1, 1)^3");
    return finish(ctx, st, std::move(v), "exg_conditioning_from_points", out);
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_conditioning_from_points: out of memory");
  }
}

exg_result exg_conditioning_from_box(exg_context* ctx, const exg_bundle* bundle, const float center[3],
                                     const float half_extents[3], const float* rotation, exg_conditioning** out) {
  EXG_CONDITIONING_PROLOGUE("exg_conditioning_from_box");
  if (!center || !half_extents)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_conditioning_from_box: center and half_extents must not be NULL");
  static const float identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const float* r = rotation ? rotation : identity;
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(center[a]) || !std::isfinite(half_extents[a]) || !(half_extents[a] > 0))
      return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_CONDITIONING_INVALID,
                       "exg_conditioning_from_box: centre must be finite and half extents positive");
  float lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    float reach = 0;
    for (int b = 0; b < 3; ++b) reach += std::fabs(r[3 * a + b]) * half_extents[b];
    lo[a] = center[a] - reach;
    hi[a] = center[a] + reach;
  }
  if (!touches_grid(lo, hi))
    return ctx->fail(EXG_ERROR_OUTSIDE_GRID, EXG_MSG_CONDITIONING_OUTSIDE_GRID,
                     "exg_conditioning_from_box: the box lies outside the canonical cube [-1, 1]^3");
  try {
    exg::VoxelSet v;
    const exg::Status st = exg::conditioning_from_oriented_box(center, half_extents, r, coarse, v);
    return finish(ctx, st, std::move(v), "exg_conditioning_from_box", out);
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_conditioning_from_box: out of memory");
  }
}

exg_result exg_conditioning_from_mesh(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                      size_t vertex_count, const uint32_t* indices, size_t index_count, exg_mesh_fill fill,
                                      exg_conditioning** out) {
  EXG_CONDITIONING_PROLOGUE("exg_conditioning_from_mesh");
  if (index_count == 0 || vertex_count == 0)
    return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, "exg_conditioning_from_mesh: the mesh has no triangles");
  if (!positions || !indices)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_conditioning_from_mesh: positions and indices must not be NULL");
  const uint32_t fill_bits = exg::api::enum_bits(fill);  // any 32-bit value may come from C
  if (fill_bits != static_cast<uint32_t>(EXG_MESH_SURFACE) && fill_bits != static_cast<uint32_t>(EXG_MESH_SOLID))
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_CONDITIONING_INVALID, "exg_conditioning_from_mesh: unknown fill mode");
  try {
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < 3 * vertex_count; ++i) {
      lo[i % 3] = std::fmin(lo[i % 3], positions[i]);
      hi[i % 3] = std::fmax(hi[i % 3], positions[i]);
    }
    std::vector<float> p(positions, positions + 3 * vertex_count);
    std::vector<uint32_t> idx(indices, indices + index_count);
    exg::VoxelSet v;
    exg::Status st = exg::conditioning_from_mesh(p, idx, fill_bits == static_cast<uint32_t>(EXG_MESH_SOLID) ? exg::MeshFill::solid : exg::MeshFill::surface,
                                                 coarse, v);
    if (!st.ok() && st.message().find("covers no cell") != std::string::npos && !touches_grid(lo, hi))
      return ctx->fail(EXG_ERROR_OUTSIDE_GRID, EXG_MSG_CONDITIONING_OUTSIDE_GRID,
                       "exg_conditioning_from_mesh: the mesh lies outside the canonical cube [-1, 1]^3");
    return finish(ctx, st, std::move(v), "exg_conditioning_from_mesh", out);
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_conditioning_from_mesh: out of memory");
  }
}

exg_result exg_conditioning_from_height_field(exg_context* ctx, const exg_bundle* bundle, const float* heights,
                                              uint32_t samples_x, uint32_t samples_z, uint32_t thickness,
                                              exg_conditioning** out) {
  EXG_CONDITIONING_PROLOGUE("exg_conditioning_from_height_field");
  if (!heights) return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_conditioning_from_height_field: heights is NULL");
  if (samples_x == 0 || samples_z == 0 || static_cast<uint64_t>(samples_x) * samples_z > (1u << 26))
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_CONDITIONING_INVALID,
                     "exg_conditioning_from_height_field: samples_x and samples_z must be positive (at most 2^26 samples)");
  try {
    std::vector<float> h(heights, heights + static_cast<size_t>(samples_x) * samples_z);
    exg::VoxelSet v;
    exg::Status st = exg::conditioning_from_height_field(h, samples_x, samples_z, thickness, coarse, v);
    if (!st.ok() && st.message().find("covers no cell") != std::string::npos)
      return ctx->fail(EXG_ERROR_OUTSIDE_GRID, EXG_MSG_CONDITIONING_OUTSIDE_GRID,
                       "exg_conditioning_from_height_field: the surface lies outside the canonical cube [-1, 1]^3");
    return finish(ctx, st, std::move(v), "exg_conditioning_from_height_field", out);
  } catch (...) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_conditioning_from_height_field: out of memory");
  }
}

exg_result exg_conditioning_cells(const exg_conditioning* c, const uint32_t** cells_xyz, size_t* count) {
  if (!c || !cells_xyz || !count) return EXG_ERROR_NULL_POINTER;
  *cells_xyz = c->xyz.data();
  *count = c->cells.size();
  return EXG_OK;
}

void exg_conditioning_destroy(exg_conditioning* c) {
  if (c) c->ctx->destroy(c);
}

}  // extern "C"
