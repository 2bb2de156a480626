#include "generate/gca/bundle_weights.h"

#include "bundle_generated.h"

namespace exg::gca {

Status weights_from_bundle(const Bundle& bundle, Weights& out) {
  const schema::NetworkWeights& nw = bundle.weights();
  if (!bundle.trained() || !nw.trained())
    return Status(StatusCode::unsupported,
                  "the bundle has no trained GCA weights (baked with --iterations 0); re-bake it with training to generate");
  UNetConfig config;
  EXG_RETURN_IF_ERROR(UNetConfig::parse(nw.architecture() ? nw.architecture()->str() : "", config));
  Weights w = declare_weights(config);
  if (!nw.tensors() || nw.tensors()->size() != w.tensors.size())
    return Status(StatusCode::malformed, "the bundle's weights do not match the architecture '" + config.describe() + "'");
  for (const schema::Tensor* t : *nw.tensors()) {
    const TensorInfo* info = w.find(t->name()->str());
    if (!info) return Status(StatusCode::malformed, "the bundle's weights hold an unknown tensor '" + t->name()->str() + "'");
    if (t->shape()->size() != info->shape.size() || t->data()->size() != info->size)
      return Status(StatusCode::malformed, "tensor '" + info->name + "' has the wrong shape");
    for (size_t d = 0; d < info->shape.size(); ++d)
      if (t->shape()->Get(static_cast<flatbuffers::uoffset_t>(d)) != info->shape[d])
        return Status(StatusCode::malformed, "tensor '" + info->name + "' has the wrong shape");
    std::copy(t->data()->begin(), t->data()->end(), w.data.begin() + static_cast<std::ptrdiff_t>(info->offset));
  }
  out = std::move(w);
  return Status();
}

Status exemplar_level(const Bundle& bundle, uint32_t resolution, VoxelSet& out) {
  out = VoxelSet();
  for (const schema::VoxelLevel* l : *bundle.voxels().levels()) {
    if (l->resolution() != resolution) continue;
    out.resolution = resolution;
    out.keys.assign(l->keys()->begin(), l->keys()->end());
    out.features.resize(l->features()->size());
    for (size_t i = 0; i < out.features.size(); ++i)
      out.features[i] = static_cast<float>(l->features()->Get(static_cast<flatbuffers::uoffset_t>(i))) / 127.0f;
    return Status();
  }
  return Status(StatusCode::invalid_argument, "the bundle has no voxel level at resolution " + std::to_string(resolution));
}

}  // namespace exg::gca
