// Which tile decides the final content of a fine position (generate/tiles).
//
// Every position of a tile's core is owned by that tile, except within `band`
// fine voxels (Chebyshev distance) of the core of a neighbour of a higher
// colour: there the highest-colour such neighbour owns it. A tile generated
// next to finished lower-colour neighbours so regenerates a band of their
// cores (starting from their content there), with the rest of their cores
// frozen: the frozen boundary lies where the neighbour's own content already
// agrees with itself, and the meeting of the two tiles' content falls inside
// free voxels on both sides, which patch consistency can reconcile.
#pragma once

#include <cstdint>
#include <vector>

#include "generate/tiles/lattice.h"

namespace exg::tiles {

inline int32_t floor_div(int32_t a, int32_t b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// The order of a tile's parity class (x & 1, y & 1, z & 1): a Gray code, so
// along any chain of lower-colour neighbours z parity changes once and x and y
// parity three times. A tile's dependency cone (what generating it needs
// first) then reaches 1 tile in z and 3 in x and y; with the plain x + 2y + 4z
// order x changed 7 times, and the cone of a 3 x 3 patch of a 2-layer band was
// 62 tiles, 30 with this one.
inline uint32_t tile_colour(const CellCoord& t) {
  static constexpr uint32_t kGrayRank[8] = {0, 1, 3, 2, 5, 6, 4, 7};  // by class x + 2y + 4z
  return kGrayRank[static_cast<uint32_t>(t.x & 1) + 2u * static_cast<uint32_t>(t.y & 1) + 4u * static_cast<uint32_t>(t.z & 1)];
}

// Owners around one centre tile: which tiles of the 5^3 block around it hold
// cells (the owners of positions in its window are among them), so a lookup
// costs no search.
class OwnerLookup {
 public:
  // `listed(tile)`: whether the volume has that tile. `tile_fine`: the core's side in fine voxels.
  template <class Listed>
  OwnerLookup(const CellCoord& centre, int32_t tile_fine, int32_t band, Listed listed)
      : centre_(centre), tf_(tile_fine), band_(band) {
    for (int32_t dz = -2; dz <= 2; ++dz)
      for (int32_t dy = -2; dy <= 2; ++dy)
        for (int32_t dx = -2; dx <= 2; ++dx)
          listed_[index(dx, dy, dz)] = listed(CellCoord{centre.x + dx, centre.y + dy, centre.z + dz});
  }

  // The owner of fine position p, given relative to the centre core's corner
  // (within 1.5 tiles of the centre core); false where no tile owns it.
  bool owner(const int32_t p[3], CellCoord& out) const {
    int32_t d[3], l[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = floor_div(p[a], tf_);
      l[a] = p[a] - d[a] * tf_;
    }
    for (int a = 0; a < 3; ++a)
      if (d[a] < -2 || d[a] > 2) return false;
    if (!listed_[index(d[0], d[1], d[2])]) return false;
    CellCoord best{centre_.x + d[0], centre_.y + d[1], centre_.z + d[2]};
    uint32_t best_colour = tile_colour(best);
    // Offsets per axis a neighbour can claim from: -1 near the low face, +1 near the high face.
    int32_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = l[a] < band_ ? -1 : 0;
      hi[a] = l[a] >= tf_ - band_ ? 1 : 0;
    }
    for (int32_t ez = lo[2]; ez <= hi[2]; ++ez)
      for (int32_t ey = lo[1]; ey <= hi[1]; ++ey)
        for (int32_t ex = lo[0]; ex <= hi[0]; ++ex) {
          if ((ex | ey | ez) == 0) continue;
          const int32_t nx = d[0] + ex, ny = d[1] + ey, nz = d[2] + ez;
          if (nx < -2 || nx > 2 || ny < -2 || ny > 2 || nz < -2 || nz > 2 || !listed_[index(nx, ny, nz)]) continue;
          const CellCoord n{centre_.x + nx, centre_.y + ny, centre_.z + nz};
          if (tile_colour(n) > best_colour) best = n, best_colour = tile_colour(n);
        }
    out = best;
    return true;
  }

 private:
  static size_t index(int32_t dx, int32_t dy, int32_t dz) {
    return static_cast<size_t>((dx + 2) + 5 * (dy + 2) + 25 * (dz + 2));
  }
  CellCoord centre_;
  int32_t tf_, band_;
  bool listed_[125] = {};
};

}  // namespace exg::tiles
