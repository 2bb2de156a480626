// libFuzzer target: the conditioning builders (box, oriented box, mesh surface
// and solid, height field, cell list) and the exemplar-scale lattice builders
// (box, surface band, mesh) on floats and indices taken from the input.
#include <vector>

#include "fuzz_support.h"
#include "generate/tiles/lattice.h"
#include "grid/conditioning.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::fuzz::Input in{data, size};
  const uint32_t resolution = 1 + in.take<uint8_t>() % 64;
  const uint8_t which = in.take<uint8_t>() % 8;
  exg::VoxelSet out;
  if (which >= 5) {
    // Lattices (metres): a small cell limit keeps every input cheap; the output must be sorted and unique.
    const float cell = in.take<float>();
    exg::tiles::LatticeCells lattice;
    if (which == 5) {
      float lo[3], hi[3];
      for (float& v : lo) v = in.take<float>();
      for (float& v : hi) v = in.take<float>();
      (void)exg::tiles::lattice_from_box(lo, hi, cell, lattice, 1u << 16);
    } else if (which == 7) {
      const uint32_t verts = in.take<uint8_t>() % 32, tris = in.take<uint8_t>() % 32;
      std::vector<float> pos(3 * verts);
      for (float& v : pos) v = in.take<float>();
      std::vector<uint32_t> idx(3 * tris);
      for (uint32_t& v : idx) v = in.take<uint8_t>();
      (void)exg::tiles::lattice_from_mesh(pos, idx, in.take<uint8_t>() & 1, cell, lattice, 1u << 16);
    } else {
      const uint32_t verts = in.take<uint8_t>() % 32, tris = in.take<uint8_t>() % 32;
      std::vector<float> pos(3 * verts);
      for (float& v : pos) v = in.take<float>();
      std::vector<uint32_t> idx(3 * tris);
      for (uint32_t& v : idx) v = in.take<uint8_t>();
      float plo[2], phi[2];
      for (float& v : plo) v = in.take<float>();
      for (float& v : phi) v = in.take<float>();
      (void)exg::tiles::lattice_from_surface_band(pos, idx, plo, phi, in.take<float>(), cell, lattice, 1u << 16);
    }
    const auto& c = lattice.cells();
    for (size_t i = 1; i < c.size(); ++i)
      if (!(c[i - 1] < c[i])) __builtin_trap();
    return 0;
  }
  if (which == 0) {
    float lo[3], hi[3];
    for (float& v : lo) v = in.take<float>();
    for (float& v : hi) v = in.take<float>();
    (void)exg::conditioning_from_box(lo, hi, resolution, out);
  } else if (which == 1) {
    float c[3], h[3], r[9];
    for (float& v : c) v = in.take<float>();
    for (float& v : h) v = in.take<float>();
    for (float& v : r) v = in.take<float>();
    (void)exg::conditioning_from_oriented_box(c, h, r, resolution, out);
  } else if (which == 2 || which == 3) {
    const uint32_t verts = in.take<uint8_t>() % 32, tris = in.take<uint8_t>() % 32;
    std::vector<float> pos(3 * verts);
    for (float& v : pos) v = in.take<float>();
    std::vector<uint32_t> idx(3 * tris);
    for (uint32_t& v : idx) v = in.take<uint8_t>();
    (void)exg::conditioning_from_mesh(pos, idx, which == 2 ? exg::MeshFill::surface : exg::MeshFill::solid, resolution,
                                      out);
  } else {
    const uint32_t sx = in.take<uint8_t>() % 16, sz = in.take<uint8_t>() % 16, thick = in.take<uint8_t>() % 8;
    std::vector<float> h(static_cast<size_t>(sx) * sz);
    for (float& v : h) v = in.take<float>();
    (void)exg::conditioning_from_height_field(h, sx, sz, thick, resolution, out);
  }
  for (size_t i = 1; i < out.keys.size(); ++i)
    if (out.keys[i] <= out.keys[i - 1]) __builtin_trap();  // sorted and unique
  return 0;
}
