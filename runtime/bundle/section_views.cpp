#include "bundle/section_views.h"

namespace exg::bundle_decode {
namespace {

// Scalars in FlatBuffers vectors are stored little-endian and contiguous: on the
// little-endian hosts the runtime supports, the vector's bytes are the array.
static_assert(FLATBUFFERS_LITTLEENDIAN, "bundle views read FlatBuffers vectors in place (little-endian hosts)");

template <class T>
Span<T> span_of(const flatbuffers::Vector<T>* v) {
  return v ? Span<T>{v->data(), v->size()} : Span<T>{};
}

std::string_view text_of(const flatbuffers::String* s) {
  return s ? std::string_view(s->c_str(), s->size()) : std::string_view();
}

PcaBasisView pca_of(const schema::PcaBasis* p) {
  PcaBasisView out;
  if (!p) return out;
  out.present = true;
  out.input_dim = p->input_dim();
  out.output_dim = p->output_dim();
  out.mean = span_of(p->mean());
  out.basis = span_of(p->basis());
  out.explained_variance = span_of(p->explained_variance());
  return out;
}

}  // namespace

BundleMetadataView view_of(const schema::Metadata& m) {
  BundleMetadataView out;
  out.source_name = text_of(m.source_name());
  out.credit = text_of(m.credit());
  out.licence = text_of(m.licence());
  out.tool = text_of(m.tool());
  out.to_canonical = span_of(m.to_canonical());
  out.from_canonical = span_of(m.from_canonical());
  out.source_up = span_of(m.source_up());
  out.region_center = span_of(m.region_center());
  out.region_size = m.region_size();
  out.region_yaw_degrees = m.region_yaw_degrees();
  out.finest_resolution = m.finest_resolution();
  out.fine_resolution = m.fine_resolution();
  out.coarse_resolution = m.coarse_resolution();
  out.opacity_threshold = m.opacity_threshold();
  out.sh_degree = m.sh_degree();
  out.color_pca = pca_of(m.color_pca());
  out.semantic_source = text_of(m.semantic_source());
  out.semantic_pca = pca_of(m.semantic_pca());
  out.kmeans_clusters = m.kmeans_clusters();
  out.kmeans_iterations = m.kmeans_iterations();
  out.kmeans_seed = m.kmeans_seed();
  out.kept_clusters = span_of(m.kept_clusters());
  out.source_gaussians = m.source_gaussians();
  out.selected_gaussians = m.selected_gaussians();
  out.selection = text_of(m.selection());
  out.selection_features = text_of(m.selection_features());
  out.metres_per_unit = m.metres_per_unit();
  return out;
}

std::vector<VoxelLevelView> view_of(const schema::ExemplarVoxels& v) {
  std::vector<VoxelLevelView> out;
  if (!v.levels()) return out;
  for (const schema::VoxelLevel* l : *v.levels()) {
    VoxelLevelView level;
    level.resolution = l->resolution();
    level.keys = span_of(l->keys());
    level.features = span_of(l->features());
    out.push_back(level);
  }
  return out;
}

GaussianBankView view_of(const schema::GaussianBank& b) {
  GaussianBankView out;
  out.resolution = b.resolution();
  out.sh_degree = b.sh_degree();
  out.count = b.count();
  out.cell_offsets = span_of(b.cell_offsets());
  out.positions = span_of(b.positions());
  out.log_scales = span_of(b.log_scales());
  out.opacities = span_of(b.opacities());
  out.rotations = span_of(b.rotations());
  out.sh_dc = span_of(b.sh_dc());
  out.sh_rest = span_of(b.sh_rest());
  out.log_scale_min = b.log_scale_min();
  out.log_scale_max = b.log_scale_max();
  out.dc_min = b.dc_min();
  out.dc_max = b.dc_max();
  out.rest_min = b.rest_min();
  out.rest_max = b.rest_max();
  return out;
}

NetworkWeightsView view_of(const schema::NetworkWeights& w) {
  NetworkWeightsView out;
  out.trained = w.trained();
  out.architecture = text_of(w.architecture());
  out.iterations = w.iterations();
  if (w.tensors())
    for (const schema::Tensor* t : *w.tensors()) out.tensors.push_back({text_of(t->name()), span_of(t->shape()), span_of(t->data())});
  return out;
}

}  // namespace exg::bundle_decode
