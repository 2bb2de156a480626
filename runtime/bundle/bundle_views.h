// What a loaded bundle holds, decoded into plain views of its sections
// (schema sdk/schema/bundle.fbs): numbers copied out, arrays and strings
// pointing into the bundle's bytes (zero-copy; valid while the Bundle and its
// bytes are). Only runtime/bundle/ sees the FlatBuffers types behind them.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "core/span.h"

namespace exg {

struct PcaBasisView {
  bool present = false;
  uint32_t input_dim = 0, output_dim = 0;
  Span<float> mean, basis, explained_variance;  // basis: output_dim rows of input_dim
};

struct BundleMetadataView {
  std::string_view source_name, credit, licence, tool;
  Span<float> to_canonical, from_canonical;  // 4x4 row-major, or empty
  Span<float> source_up, region_center;      // 3 each
  float region_size = 0, region_yaw_degrees = 0;
  uint32_t finest_resolution = 0, fine_resolution = 0, coarse_resolution = 0;
  float opacity_threshold = 0;
  uint32_t sh_degree = 0;
  PcaBasisView color_pca;
  std::string_view semantic_source;
  PcaBasisView semantic_pca;
  uint32_t kmeans_clusters = 0, kmeans_iterations = 0;
  uint64_t kmeans_seed = 0;
  Span<uint32_t> kept_clusters;
  uint64_t source_gaussians = 0, selected_gaussians = 0;
  std::string_view selection, selection_features;  // empty in bundles from before selection files
  float metres_per_unit = 0;  // metres per source unit; 0: not recorded
  // The exemplar's coarse cell in metres (0 when the scale is not recorded):
  // the canonical cube spans region_size source units in coarse_resolution cells.
  double coarse_cell_metres() const {
    return coarse_resolution == 0 ? 0.0 : static_cast<double>(metres_per_unit) * region_size / coarse_resolution;
  }
};

struct VoxelLevelView {
  uint32_t resolution = 0;
  Span<uint32_t> keys;     // sorted x + R (y + R z)
  Span<int8_t> features;   // 8 per voxel, value / 127
};

struct GaussianBankView {
  uint32_t resolution = 0, sh_degree = 0, count = 0;
  Span<uint32_t> cell_offsets;  // fine voxels + 1
  Span<uint8_t> positions, log_scales, opacities, rotations, sh_dc, sh_rest;  // bank_codec.h encodings
  float log_scale_min = 0, log_scale_max = 0, dc_min = 0, dc_max = 0, rest_min = 0, rest_max = 0;
};

struct TensorView {
  std::string_view name;
  Span<uint32_t> shape;
  Span<float> data;
};

struct NetworkWeightsView {
  bool trained = false;
  std::string_view architecture;
  uint32_t iterations = 0;
  std::vector<TensorView> tensors;
};

}  // namespace exg
