// Previews of a k-means clustering of a scene's Gaussians (issue 3, item 3), so a
// user can see what each cluster is before keeping or dropping it: every Gaussian
// is drawn in its cluster's palette colour by the CPU reference rasterizer, from
// one of the documented orbit views, on a black background.
#pragma once

#include <cstdint>
#include <vector>

#include "core/parallel.h"
#include "core/status.h"
#include "scene/gaussian_scene.h"
#include "select/kmeans.h"

namespace exg {

// Cluster c is drawn in kClusterPalette[c % kClusterPaletteSize] (sRGB8): the 20
// "simple distinct colours" of Sasha Trubetskoy, ordered so the first ones are the
// most distinct from each other (the default 10 clusters use red, green, yellow,
// blue, orange, purple, cyan, magenta, lime, pink); navy is replaced by white
// because it vanishes on the black background. Colours repeat beyond 20 clusters.
inline constexpr uint32_t kClusterPaletteSize = 20;
inline constexpr uint8_t kClusterPalette[kClusterPaletteSize][3] = {
    {0xe6, 0x19, 0x4b},  //  0 red
    {0x3c, 0xb4, 0x4b},  //  1 green
    {0xff, 0xe1, 0x19},  //  2 yellow
    {0x43, 0x63, 0xd8},  //  3 blue
    {0xf5, 0x82, 0x31},  //  4 orange
    {0x91, 0x1e, 0xb4},  //  5 purple
    {0x42, 0xd4, 0xf4},  //  6 cyan
    {0xf0, 0x32, 0xe6},  //  7 magenta
    {0xbf, 0xef, 0x45},  //  8 lime
    {0xfa, 0xbe, 0xd4},  //  9 pink
    {0x46, 0x99, 0x90},  // 10 teal
    {0xdc, 0xbe, 0xff},  // 11 lavender
    {0x9a, 0x63, 0x24},  // 12 brown
    {0xff, 0xfa, 0xc8},  // 13 beige
    {0x80, 0x00, 0x00},  // 14 maroon
    {0xaa, 0xff, 0xc3},  // 15 mint
    {0x80, 0x80, 0x00},  // 16 olive
    {0xff, 0xd8, 0xb1},  // 17 apricot
    {0xff, 0xff, 0xff},  // 18 white
    {0xa9, 0xa9, 0xa9},  // 19 grey
};

inline const uint8_t* cluster_colour(uint32_t cluster) { return kClusterPalette[cluster % kClusterPaletteSize]; }

// The selection's clustering, the same as the baker's (offline/bake/bake.cpp), so
// the cluster numbers a preview shows are the ones `bake --keep/--drop` means:
// k-means over the features (`dim` per Gaussian, e.g. selection_features.h) of the
// Gaussians with sigmoid(opacity) > opacity_threshold (they define what the exemplar looks like),
// clusters capped at their count, then every Gaussian assigned to its nearest
// centroid (`cluster_of`). invalid_argument when no Gaussian is opaque enough or
// the features do not match the scene.
Status cluster_gaussians(const GaussianScene& scene, const std::vector<float>& features, uint32_t dim,
                         float opacity_threshold,
                         const KMeansOptions& options, const Parallel& par, KMeansResult& model,
                         std::vector<uint32_t>& cluster_of);

// Renders `scene` with every Gaussian's colour replaced by its cluster's palette
// colour (DC only: f_dc = (colour - 0.5) / C0, sh_degree 0; geometry and opacity
// unchanged) through orbit_view(robust_bounds(scene), scene.axes, view, width,
// height). `assignment` has one cluster index < clusters per Gaussian. Output:
// width x height RGB8, rows top to bottom. invalid_argument on bad inputs.
Status render_cluster_preview(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t clusters,
                              int view, int width, int height, const Parallel& par, std::vector<uint8_t>& rgb_out);

// A contact sheet: tile 0 is the full preview, tile 1 + c shows only cluster c's
// Gaussians in its colour (the others removed), all through the full scene's
// camera so a cluster appears where it sits in the whole. Layout:
//   columns = ceil(sqrt(clusters + 1)), rows = ceil((clusters + 1) / columns),
//   tiles row-major, kSheetGap grey pixels around and between cells; each cluster's
//   tile is labelled at its top-left "#id gaussians share%"; each cell is
//   a kSheetBar-pixel colour bar (the cluster's colour; for tile 0 the palette
//   colours of all clusters side by side) above the tile_width x tile_height render.
// An empty cluster's tile is background but for its label.
inline constexpr int kSheetGap = 4;
inline constexpr int kSheetBar = 8;
inline constexpr uint8_t kSheetGapGrey = 64;

struct ClusterSheet {
  int width = 0;
  int height = 0;
  int columns = 0;
  int rows = 0;
  int tile_width = 0;
  int tile_height = 0;
  std::vector<uint8_t> rgb;  // width x height RGB8
  // Top-left pixel of tile t's render (below its bar).
  int tile_x(int t) const { return kSheetGap + (t % columns) * (tile_width + kSheetGap); }
  int tile_y(int t) const { return kSheetGap + (t / columns) * (tile_height + kSheetBar + kSheetGap) + kSheetBar; }
};

Status render_cluster_sheet(const GaussianScene& scene, const std::vector<uint32_t>& assignment, uint32_t clusters,
                            int view, int tile_width, int tile_height, const Parallel& par, ClusterSheet& out);

}  // namespace exg
