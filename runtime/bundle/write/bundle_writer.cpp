#include "bundle/write/bundle_writer.h"

#include <cstring>
#include <memory>

#include "bundle_generated.h"
#include "core/crc32.h"

namespace exg {
namespace {

template <class T, class F>
std::vector<uint8_t> pack_section(const T& object, F&& pack) {
  flatbuffers::FlatBufferBuilder fbb(1 << 16);
  fbb.Finish(pack(fbb, &object));
  return std::vector<uint8_t>(fbb.GetBufferPointer(), fbb.GetBufferPointer() + fbb.GetSize());
}

size_t align_up(size_t v) { return (v + bundle::kSectionAlignment - 1) / bundle::kSectionAlignment * bundle::kSectionAlignment; }

// Plain contents -> the FlatBuffers object API, whose Pack writes absent fields
// for empty strings, empty vectors and missing tables.
std::unique_ptr<schema::PcaBasisT> to_schema(const std::optional<contents::PcaBasis>& p) {
  if (!p) return nullptr;
  auto o = std::make_unique<schema::PcaBasisT>();
  o->input_dim = p->input_dim;
  o->output_dim = p->output_dim;
  o->mean = p->mean;
  o->basis = p->basis;
  o->explained_variance = p->explained_variance;
  return o;
}

schema::MetadataT to_schema(const contents::Metadata& m) {
  schema::MetadataT o;
  o.source_name = m.source_name;
  o.credit = m.credit;
  o.licence = m.licence;
  o.tool = m.tool;
  o.to_canonical = m.to_canonical;
  o.from_canonical = m.from_canonical;
  o.source_up = m.source_up;
  o.region_center = m.region_center;
  o.region_size = m.region_size;
  o.region_yaw_degrees = m.region_yaw_degrees;
  o.finest_resolution = m.finest_resolution;
  o.fine_resolution = m.fine_resolution;
  o.coarse_resolution = m.coarse_resolution;
  o.opacity_threshold = m.opacity_threshold;
  o.sh_degree = m.sh_degree;
  o.color_pca = to_schema(m.color_pca);
  o.semantic_source = m.semantic_source;
  o.semantic_pca = to_schema(m.semantic_pca);
  o.kmeans_clusters = m.kmeans_clusters;
  o.kmeans_iterations = m.kmeans_iterations;
  o.kmeans_seed = m.kmeans_seed;
  o.kept_clusters = m.kept_clusters;
  o.source_gaussians = m.source_gaussians;
  o.selected_gaussians = m.selected_gaussians;
  o.selection = m.selection;
  o.selection_features = m.selection_features;
  o.metres_per_unit = m.metres_per_unit;
  return o;
}

schema::ExemplarVoxelsT to_schema(const contents::ExemplarVoxels& v) {
  schema::ExemplarVoxelsT o;
  for (const contents::VoxelLevel& l : v.levels) {
    auto level = std::make_unique<schema::VoxelLevelT>();
    level->resolution = l.resolution;
    level->keys = l.keys;
    level->features = l.features;
    o.levels.push_back(std::move(level));
  }
  return o;
}

schema::GaussianBankT to_schema(const contents::GaussianBank& b) {
  schema::GaussianBankT o;
  o.resolution = b.resolution;
  o.sh_degree = b.sh_degree;
  o.cell_offsets = b.cell_offsets;
  o.count = b.count;
  o.positions = b.positions;
  o.log_scales = b.log_scales;
  o.opacities = b.opacities;
  o.rotations = b.rotations;
  o.sh_dc = b.sh_dc;
  o.sh_rest = b.sh_rest;
  o.log_scale_min = b.log_scale_min;
  o.log_scale_max = b.log_scale_max;
  o.dc_min = b.dc_min;
  o.dc_max = b.dc_max;
  o.rest_min = b.rest_min;
  o.rest_max = b.rest_max;
  return o;
}

schema::NetworkWeightsT to_schema(const contents::NetworkWeights& w) {
  schema::NetworkWeightsT o;
  o.trained = w.trained;
  o.architecture = w.architecture;
  o.iterations = w.iterations;
  for (const contents::Tensor& t : w.tensors) {
    auto tensor = std::make_unique<schema::TensorT>();
    tensor->name = t.name;
    tensor->shape = t.shape;
    tensor->data = t.data;
    o.tensors.push_back(std::move(tensor));
  }
  return o;
}

template <class T>
std::vector<T> copy_of(const Span<T>& s) {
  return std::vector<T>(s.begin(), s.end());
}

std::optional<contents::PcaBasis> pca_of(const PcaBasisView& p) {
  if (!p.present) return std::nullopt;
  contents::PcaBasis o;
  o.input_dim = p.input_dim;
  o.output_dim = p.output_dim;
  o.mean = copy_of(p.mean);
  o.basis = copy_of(p.basis);
  o.explained_variance = copy_of(p.explained_variance);
  return o;
}

}  // namespace

std::vector<uint8_t> assemble_bundle(const std::vector<RawSection>& sections, uint32_t header_flags,
                                     uint32_t minor_version) {
  const uint32_t count = static_cast<uint32_t>(sections.size());
  const size_t table_end = sizeof(bundle::BundleHeader) + count * sizeof(bundle::SectionEntry);
  std::vector<bundle::SectionEntry> entries(count);
  std::memset(entries.data(), 0, count * sizeof(bundle::SectionEntry));
  size_t offset = align_up(table_end), total = table_end;
  for (uint32_t s = 0; s < count; ++s) {
    entries[s].kind = sections[s].kind;
    entries[s].flags = sections[s].flags;
    entries[s].offset = offset;
    entries[s].size = sections[s].bytes.size();
    entries[s].crc32 = crc32(sections[s].bytes.data(), sections[s].bytes.size());
    total = offset + sections[s].bytes.size();
    offset = align_up(total);
  }
  bundle::BundleHeader h;
  std::memset(&h, 0, sizeof h);
  std::memcpy(h.magic, bundle::kMagic, 4);
  h.format_version = bundle::kFormatVersion;
  h.minor_version = minor_version;
  h.header_size = static_cast<uint32_t>(table_end);
  h.flags = header_flags;
  h.file_size = total;
  h.section_count = count;
  uint32_t crc = crc32(&h, sizeof h);
  crc = crc32(entries.data(), count * sizeof(bundle::SectionEntry), crc);
  h.header_crc = crc;

  std::vector<uint8_t> out(total, 0);
  std::memcpy(out.data(), &h, sizeof h);
  std::memcpy(out.data() + sizeof h, entries.data(), count * sizeof(bundle::SectionEntry));
  for (uint32_t s = 0; s < count; ++s)
    if (!sections[s].bytes.empty())
      std::memcpy(out.data() + entries[s].offset, sections[s].bytes.data(), sections[s].bytes.size());
  return out;
}

std::vector<RawSection> bundle_sections(const BundleContents& c) {
  using bundle::SectionKind;
  const schema::MetadataT metadata = to_schema(c.metadata);
  const schema::ExemplarVoxelsT voxels = to_schema(c.voxels);
  const schema::GaussianBankT bank = to_schema(c.bank);
  const schema::NetworkWeightsT weights = to_schema(c.weights);
  return {
      {static_cast<uint32_t>(SectionKind::metadata), 0,
       pack_section(metadata, [](auto& fbb, auto* o) { return schema::Metadata::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::voxels), 0,
       pack_section(voxels, [](auto& fbb, auto* o) { return schema::ExemplarVoxels::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::bank), 0,
       pack_section(bank, [](auto& fbb, auto* o) { return schema::GaussianBank::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::weights), 0,
       pack_section(weights, [](auto& fbb, auto* o) { return schema::NetworkWeights::Pack(fbb, o); })},
  };
}

std::vector<uint8_t> serialize_bundle(const BundleContents& c) {
  return assemble_bundle(bundle_sections(c), c.weights.trained ? static_cast<uint32_t>(bundle::kFlagTrained) : 0u,
                         bundle::kFormatMinorVersion);
}

void unpack_bundle(const Bundle& b, BundleContents& out) {
  out = BundleContents();
  const BundleMetadataView& m = b.metadata();
  contents::Metadata& o = out.metadata;
  o.source_name = std::string(m.source_name);
  o.credit = std::string(m.credit);
  o.licence = std::string(m.licence);
  o.tool = std::string(m.tool);
  o.to_canonical = copy_of(m.to_canonical);
  o.from_canonical = copy_of(m.from_canonical);
  o.source_up = copy_of(m.source_up);
  o.region_center = copy_of(m.region_center);
  o.region_size = m.region_size;
  o.region_yaw_degrees = m.region_yaw_degrees;
  o.finest_resolution = m.finest_resolution;
  o.fine_resolution = m.fine_resolution;
  o.coarse_resolution = m.coarse_resolution;
  o.opacity_threshold = m.opacity_threshold;
  o.sh_degree = m.sh_degree;
  o.color_pca = pca_of(m.color_pca);
  o.semantic_source = std::string(m.semantic_source);
  o.semantic_pca = pca_of(m.semantic_pca);
  o.kmeans_clusters = m.kmeans_clusters;
  o.kmeans_iterations = m.kmeans_iterations;
  o.kmeans_seed = m.kmeans_seed;
  o.kept_clusters = copy_of(m.kept_clusters);
  o.source_gaussians = m.source_gaussians;
  o.selected_gaussians = m.selected_gaussians;
  o.selection = std::string(m.selection);
  o.selection_features = std::string(m.selection_features);
  o.metres_per_unit = m.metres_per_unit;
  for (const VoxelLevelView& l : b.voxel_levels()) out.voxels.levels.push_back({l.resolution, copy_of(l.keys), copy_of(l.features)});
  const GaussianBankView& k = b.bank();
  contents::GaussianBank& bank = out.bank;
  bank.resolution = k.resolution;
  bank.sh_degree = k.sh_degree;
  bank.cell_offsets = copy_of(k.cell_offsets);
  bank.count = k.count;
  bank.positions = copy_of(k.positions);
  bank.log_scales = copy_of(k.log_scales);
  bank.opacities = copy_of(k.opacities);
  bank.rotations = copy_of(k.rotations);
  bank.sh_dc = copy_of(k.sh_dc);
  bank.sh_rest = copy_of(k.sh_rest);
  bank.log_scale_min = k.log_scale_min;
  bank.log_scale_max = k.log_scale_max;
  bank.dc_min = k.dc_min;
  bank.dc_max = k.dc_max;
  bank.rest_min = k.rest_min;
  bank.rest_max = k.rest_max;
  const NetworkWeightsView& w = b.weights();
  out.weights.trained = w.trained;
  out.weights.architecture = std::string(w.architecture);
  out.weights.iterations = w.iterations;
  for (const TensorView& t : w.tensors) out.weights.tensors.push_back({std::string(t.name), copy_of(t.shape), copy_of(t.data)});
}

}  // namespace exg
