#include "eval/tile_seams.h"

#include <algorithm>
#include <map>

#include "generate/patch/patch_consistency.h"
#include "generate/patch/search.h"

namespace exg {

Status measure_tile_seams(const PreparedExemplar& ex, const tiles::TiledGenerator& gen, const tiles::LatticeCells& cells,
                          float w, uint32_t band, const Parallel& par, TileSeamReport& out) {
  out = TileSeamReport();
  const int32_t T = static_cast<int32_t>(gen.tile_cells()), r = static_cast<int32_t>(gen.fine_per_cell());
  const int32_t Tf = T * r, pad = patch::kPatchSide / 2;  // the patch radius
  const int32_t L = Tf + 2 * pad;
  const int32_t B = static_cast<int32_t>(band);
  std::map<tiles::CellCoord, tiles::CoreVoxels> field;
  for (const tiles::CellCoord& t : gen.tiles()) EXG_RETURN_IF_ERROR(gen.final_core(t, field[t]));
  double sum[3] = {0, 0, 0};
  uint64_t occupied[3] = {0, 0, 0};
  SeamClass* classes[3] = {&out.border, &out.seam, &out.inside};
  for (const tiles::CellCoord& t : gen.tiles()) {
    const tiles::OwnerLookup owners = gen.owners_around(t);
    auto listed = [&](int32_t dx, int32_t dy, int32_t dz) { return gen.has_tile({t.x + dx, t.y + dy, t.z + dz}); };
    const bool face[6] = {listed(-1, 0, 0), listed(1, 0, 0), listed(0, -1, 0), listed(0, 1, 0), listed(0, 0, -1), listed(0, 0, 1)};
    // The profile layer and side of a core-local position (-1: farther than the profile reaches).
    auto layer_of = [&](const int32_t l[3], SeamProfile*& side) {
      int32_t best = kSeamProfileLayers;
      for (int a = 0; a < 3; ++a)
        for (int s = 0; s < 2; ++s) {
          if (!face[2 * a + s]) continue;
          const int32_t d = s == 0 ? l[a] : Tf - 1 - l[a];
          if (d >= best) continue;
          tiles::CellCoord n = t;
          (a == 0 ? n.x : a == 1 ? n.y : n.z) += s == 0 ? -1 : 1;
          best = d;
          side = tiles::tile_colour(t) > tiles::tile_colour(n) ? &out.later : &out.earlier;
        }
      return best < kSeamProfileLayers ? best : -1;
    };
    // 0 border, 1 seam, 2 inside, for a core-local position.
    auto class_of = [&](const int32_t l[3]) {
      for (int a = 0; a < 3; ++a)
        if ((l[a] < B && face[2 * a]) || (l[a] >= Tf - B && face[2 * a + 1])) return 0;
      const int32_t reach = static_cast<int32_t>(gen.band()) + B;  // owners change only this close to a face
      bool near = false;
      for (int a = 0; a < 3; ++a) near |= l[a] < reach || l[a] >= Tf - reach;
      if (!near) return 2;
      tiles::CellCoord mine, other;
      if (!owners.owner(l, mine)) return 2;
      for (int32_t dz = -B; dz <= B; ++dz)
        for (int32_t dy = -B; dy <= B; ++dy)
          for (int32_t dx = -B; dx <= B; ++dx) {
            const int32_t q[3] = {l[0] + dx, l[1] + dy, l[2] + dz};
            if (owners.owner(q, other) && other != mine) return 1;
          }
      return 2;
    };
    // The core with `pad` voxels of the neighbouring cores around it, from the field.
    std::vector<std::pair<uint32_t, const float*>> voxels;
    for (int32_t dz = -1; dz <= 1; ++dz)
      for (int32_t dy = -1; dy <= 1; ++dy)
        for (int32_t dx = -1; dx <= 1; ++dx) {
          const auto it = field.find({t.x + dx, t.y + dy, t.z + dz});
          if (it == field.end()) continue;
          const VoxelSet& s = it->second.voxels;
          for (size_t i = 0; i < s.size(); ++i) {
            uint32_t v[3];
            VoxelSet::coords_of(s.keys[i], s.resolution, v);
            const int32_t x = dx * Tf + static_cast<int32_t>(v[0]) + pad, y = dy * Tf + static_cast<int32_t>(v[1]) + pad,
                          z = dz * Tf + static_cast<int32_t>(v[2]) + pad;
            if (x < 0 || y < 0 || z < 0 || x >= L || y >= L || z >= L) continue;
            voxels.push_back({VoxelSet::key_of(static_cast<uint32_t>(x), static_cast<uint32_t>(y), static_cast<uint32_t>(z),
                                               static_cast<uint32_t>(L)),
                              &s.features[8 * i]});
          }
        }
    std::sort(voxels.begin(), voxels.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
    VoxelSet local;
    local.resolution = static_cast<uint32_t>(L);
    for (const auto& v : voxels) {
      local.keys.push_back(v.first);
      local.features.insert(local.features.end(), v.second, v.second + 8);
    }
    patch::IndexedPatches ip;
    EXG_RETURN_IF_ERROR(ip.build(local, par));
    if (local.size() > 0) {
      std::vector<uint32_t> match;
      std::vector<float> dist;
      EXG_RETURN_IF_ERROR(patch::search_exact(ex.patches().patches(), ip.patches, w, par, match, dist));
      for (size_t i = 0; i < local.size(); ++i) {
        uint32_t v[3];
        VoxelSet::coords_of(local.keys[i], local.resolution, v);
        const int32_t l[3] = {static_cast<int32_t>(v[0]) - pad, static_cast<int32_t>(v[1]) - pad, static_cast<int32_t>(v[2]) - pad};
        if (l[0] < 0 || l[1] < 0 || l[2] < 0 || l[0] >= Tf || l[1] >= Tf || l[2] >= Tf) continue;
        const int k = class_of(l);
        ++classes[k]->voxels;
        sum[k] += dist[i];
        SeamProfile* side = nullptr;
        const int layer = layer_of(l, side);
        if (layer >= 0) side->coherence[layer] += dist[i], ++side->voxels[layer];
      }
    }
    // Density over the fine cells of the tile's conditioning cells.
    std::vector<tiles::CellCoord> own_cells;
    cells.cells_in({t.x * T, t.y * T, t.z * T}, {(t.x + 1) * T, (t.y + 1) * T, (t.z + 1) * T}, own_cells);
    for (const tiles::CellCoord& c : own_cells)
      for (int32_t z = 0; z < r; ++z)
        for (int32_t y = 0; y < r; ++y)
          for (int32_t x = 0; x < r; ++x) {
            const int32_t l[3] = {(c.x - t.x * T) * r + x, (c.y - t.y * T) * r + y, (c.z - t.z * T) * r + z};
            const int k = class_of(l);
            const bool filled = ip.index.find(l[0] + pad, l[1] + pad, l[2] + pad) >= 0;
            ++classes[k]->cells;
            occupied[k] += filled;
            SeamProfile* side = nullptr;
            const int layer = layer_of(l, side);
            if (layer >= 0) side->density[layer] += filled, ++side->cells[layer];
          }
  }
  for (int k = 0; k < 3; ++k) {
    SeamClass& s = *classes[k];
    s.density = s.cells ? static_cast<double>(occupied[k]) / static_cast<double>(s.cells) : 0;
    s.coherence = s.voxels ? sum[k] / static_cast<double>(s.voxels) : 0;
  }
  for (SeamProfile* p : {&out.later, &out.earlier})
    for (int i = 0; i < kSeamProfileLayers; ++i) {
      if (p->voxels[i]) p->coherence[i] /= static_cast<double>(p->voxels[i]);
      if (p->cells[i]) p->density[i] /= static_cast<double>(p->cells[i]);
    }
  return Status();
}

}  // namespace exg
