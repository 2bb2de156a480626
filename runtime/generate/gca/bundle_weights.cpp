#include "generate/gca/bundle_weights.h"


namespace exg::gca {

Status weights_from_bundle(const Bundle& bundle, Weights& out) {
  const NetworkWeightsView& nw = bundle.weights();
  if (!bundle.trained() || !nw.trained)
    return Status(StatusCode::unsupported,
                  "the bundle has no trained GCA weights (baked with --iterations 0); re-bake it with training to generate");
  UNetConfig config;
  EXG_RETURN_IF_ERROR(UNetConfig::parse(std::string(nw.architecture), config));
  Weights w = declare_weights(config);
  if (nw.tensors.size() != w.tensors.size())
    return Status(StatusCode::malformed, "the bundle's weights do not match the architecture '" + config.describe() + "'");
  for (const TensorView& t : nw.tensors) {
    const std::string name(t.name);
    const TensorInfo* info = w.find(name);
    if (!info) return Status(StatusCode::malformed, "the bundle's weights hold an unknown tensor '" + name + "'");
    if (t.shape.size() != info->shape.size() || t.data.size() != info->size)
      return Status(StatusCode::malformed, "tensor '" + info->name + "' has the wrong shape");
    for (size_t d = 0; d < info->shape.size(); ++d)
      if (t.shape[d] != info->shape[d])
        return Status(StatusCode::malformed, "tensor '" + info->name + "' has the wrong shape");
    std::copy(t.data.begin(), t.data.end(), w.data.begin() + static_cast<std::ptrdiff_t>(info->offset));
  }
  out = std::move(w);
  return Status();
}

Status exemplar_level(const Bundle& bundle, uint32_t resolution, VoxelSet& out) {
  out = VoxelSet();
  if (const VoxelLevelView* l = bundle.voxel_level(resolution)) {
    out.resolution = resolution;
    out.keys.assign(l->keys.begin(), l->keys.end());
    out.features.resize(l->features.size());
    for (size_t i = 0; i < out.features.size(); ++i) out.features[i] = static_cast<float>(l->features[i]) / 127.0f;
    return Status();
  }
  return Status(StatusCode::invalid_argument, "the bundle has no voxel level at resolution " + std::to_string(resolution));
}

}  // namespace exg::gca
