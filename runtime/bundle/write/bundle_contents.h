// A bundle's contents as plain, owned C++ values: what the baker fills and the
// writer serialises (schema sdk/schema/bundle.fbs, field for field). Readers use
// the zero-copy views of bundle/bundle_views.h instead.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace exg {
namespace contents {

struct PcaBasis {
  uint32_t input_dim = 0, output_dim = 0;
  std::vector<float> mean, basis, explained_variance;  // basis: output_dim rows of input_dim
};

struct Metadata {
  std::string source_name, credit, licence, tool;
  std::vector<float> to_canonical, from_canonical, source_up, region_center;
  float region_size = 0, region_yaw_degrees = 0;
  uint32_t finest_resolution = 0, fine_resolution = 0, coarse_resolution = 0;
  float opacity_threshold = 0;
  uint32_t sh_degree = 0;
  std::optional<PcaBasis> color_pca;
  std::string semantic_source;
  std::optional<PcaBasis> semantic_pca;
  uint32_t kmeans_clusters = 0, kmeans_iterations = 0;
  uint64_t kmeans_seed = 0;
  float metres_per_unit = 0;  // 0: the physical scale is not recorded
  std::vector<uint32_t> kept_clusters;
  uint64_t source_gaussians = 0, selected_gaussians = 0;
  std::string selection, selection_features;
};

struct VoxelLevel {
  uint32_t resolution = 0;
  std::vector<uint32_t> keys;
  std::vector<int8_t> features;
};

struct ExemplarVoxels {
  std::vector<VoxelLevel> levels;  // the fine level, then the coarse level
};

struct GaussianBank {
  uint32_t resolution = 0, sh_degree = 0;
  std::vector<uint32_t> cell_offsets;
  uint32_t count = 0;
  std::vector<uint8_t> positions, log_scales, opacities, rotations, sh_dc, sh_rest;
  float log_scale_min = 0, log_scale_max = 0, dc_min = 0, dc_max = 0, rest_min = 0, rest_max = 0;
};

struct Tensor {
  std::string name;
  std::vector<uint32_t> shape;
  std::vector<float> data;
};

struct NetworkWeights {
  bool trained = false;
  std::string architecture;
  uint32_t iterations = 0;
  std::vector<Tensor> tensors;
};

}  // namespace contents

struct BundleContents {
  contents::Metadata metadata;
  contents::ExemplarVoxels voxels;
  contents::GaussianBank bank;
  contents::NetworkWeights weights;
};

}  // namespace exg
