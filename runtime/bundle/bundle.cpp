#include "bundle/bundle.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "bundle/section_views.h"
#include "core/crc32.h"

namespace exg {
namespace {

using bundle::BundleHeader;
using bundle::SectionEntry;

const char* section_name(uint32_t kind) {
  switch (kind) {
    case 1: return "metadata";
    case 2: return "voxels";
    case 3: return "bank";
    case 4: return "weights";
    default: return "unknown";
  }
}

template <class V>
bool all_finite(const V* v) {
  if (!v) return true;
  for (float x : *v)
    if (!std::isfinite(x)) return false;
  return true;
}

bool is_pow2(uint32_t v) { return v != 0 && (v & (v - 1)) == 0; }

// Semantic checks, each returning "" or the reason.
std::string check_pca(const schema::PcaBasis* p, uint32_t expected_input, const char* what) {
  const std::string w = what;
  if (!p) return w + " PCA basis is missing";
  if (expected_input != 0 && p->input_dim() != expected_input)
    return w + " PCA input dimension " + std::to_string(p->input_dim()) + " != expected " + std::to_string(expected_input);
  if (p->input_dim() == 0 || p->input_dim() > 4096 || p->output_dim() != 4) return w + " PCA has bad dimensions";
  if (!p->mean() || p->mean()->size() != p->input_dim()) return w + " PCA mean has the wrong length";
  if (!p->basis() || p->basis()->size() != static_cast<size_t>(p->input_dim()) * p->output_dim())
    return w + " PCA basis has the wrong length";
  if (p->explained_variance() && p->explained_variance()->size() != p->output_dim())
    return w + " PCA variance has the wrong length";
  if (!all_finite(p->mean()) || !all_finite(p->basis()) || !all_finite(p->explained_variance()))
    return w + " PCA holds a non-finite value";
  return "";
}

std::string check_metadata(const schema::Metadata& m) {
  const uint32_t finest = m.finest_resolution(), fine = m.fine_resolution(), coarse = m.coarse_resolution();
  if (!is_pow2(finest) || !is_pow2(fine) || !is_pow2(coarse) || finest > 1024 || fine > finest || coarse >= fine)
    return "resolutions " + std::to_string(finest) + "/" + std::to_string(fine) + "/" + std::to_string(coarse) +
           " are not powers of two with 1024 >= finest >= fine > coarse";
  if (!m.to_canonical() || m.to_canonical()->size() != 16 || !all_finite(m.to_canonical()))
    return "to_canonical is not 16 finite floats";
  if (!m.from_canonical() || m.from_canonical()->size() != 16 || !all_finite(m.from_canonical()))
    return "from_canonical is not 16 finite floats";
  if (!m.source_up() || m.source_up()->size() != 3 || !all_finite(m.source_up())) return "source_up is not 3 finite floats";
  if (!m.region_center() || m.region_center()->size() != 3 || !all_finite(m.region_center()))
    return "region_center is not 3 finite floats";
  if (!(m.region_size() > 0) || !std::isfinite(m.region_size())) return "region_size is not positive";
  if (!(m.metres_per_unit() >= 0) || !std::isfinite(m.metres_per_unit())) return "metres_per_unit is not a finite number >= 0";
  if (!(m.opacity_threshold() >= 0 && m.opacity_threshold() < 1)) return "opacity_threshold outside [0, 1)";
  if (m.sh_degree() > 3) return "sh_degree " + std::to_string(m.sh_degree()) + " > 3";
  const uint32_t k = (m.sh_degree() + 1) * (m.sh_degree() + 1);
  std::string bad = check_pca(m.color_pca(), 3 * k, "colour");
  if (!bad.empty()) return bad;
  if (m.semantic_pca()) {
    bad = check_pca(m.semantic_pca(), 0, "semantic");
    if (!bad.empty()) return bad;
  }
  if (m.kept_clusters())
    for (uint32_t c : *m.kept_clusters())
      if (c >= m.kmeans_clusters()) return "kept cluster " + std::to_string(c) + " >= cluster count";
  return "";
}

std::string check_keys(const flatbuffers::Vector<uint32_t>* keys, uint32_t resolution, const std::string& what) {
  if (!keys) return what + " has no keys";
  const uint64_t limit = static_cast<uint64_t>(resolution) * resolution * resolution;
  uint64_t prev = 0;
  for (size_t i = 0; i < keys->size(); ++i) {
    const uint64_t k = keys->Get(static_cast<flatbuffers::uoffset_t>(i));
    if (k >= limit) return what + " voxel " + std::to_string(i) + " key " + std::to_string(k) + " outside the grid";
    if (i > 0 && k <= prev) return what + " voxel keys are not strictly increasing at " + std::to_string(i);
    prev = k;
  }
  return "";
}

std::string check_voxels(const schema::ExemplarVoxels& v, const schema::Metadata& m) {
  // Exactly two levels: the fine (generation) grid, then the coarse (conditioning) grid.
  if (!v.levels() || v.levels()->size() != 2) return "voxels section must hold the fine and the coarse level";
  const uint32_t expected[2] = {m.fine_resolution(), m.coarse_resolution()};
  for (flatbuffers::uoffset_t l = 0; l < 2; ++l) {
    const schema::VoxelLevel* level = v.levels()->Get(l);
    const std::string what = l == 0 ? "fine voxel level" : "coarse voxel level";
    if (level->resolution() != expected[l])
      return what + " has resolution " + std::to_string(level->resolution()) + ", expected " + std::to_string(expected[l]);
    std::string bad = check_keys(level->keys(), expected[l], what);
    if (!bad.empty()) return bad;
    if (level->keys()->size() == 0) return what + " is empty";
    if (!level->features() || level->features()->size() != 8 * static_cast<size_t>(level->keys()->size()))
      return what + " features do not hold 8 values per voxel";
  }
  return "";
}

const schema::VoxelLevel* find_level(const schema::ExemplarVoxels& v, uint32_t resolution) {
  for (const schema::VoxelLevel* l : *v.levels())
    if (l->resolution() == resolution) return l;
  return nullptr;
}

template <class V>
bool has_len(const V* v, size_t n) {
  return n == 0 ? (!v || v->size() == 0) : (v && v->size() == n);
}

std::string check_bank(const schema::GaussianBank& b, const schema::Metadata& m, const schema::ExemplarVoxels& v) {
  if (b.resolution() != m.fine_resolution()) return "bank resolution differs from the fine resolution";
  if (b.sh_degree() != m.sh_degree()) return "bank SH degree differs from the metadata";
  const schema::VoxelLevel* fine = find_level(v, m.fine_resolution());
  const size_t cells = fine->keys()->size();
  const auto* off = b.cell_offsets();
  if (!off || off->size() != cells + 1) return "bank cell_offsets does not have one entry per fine voxel + 1";
  if (off->Get(0) != 0 || off->Get(static_cast<flatbuffers::uoffset_t>(cells)) != b.count())
    return "bank cell_offsets do not span [0, count]";
  for (size_t i = 0; i < cells; ++i)
    if (off->Get(static_cast<flatbuffers::uoffset_t>(i + 1)) <= off->Get(static_cast<flatbuffers::uoffset_t>(i)))
      return "bank cell " + std::to_string(i) + " is empty or its offsets decrease";
  const size_t n = b.count();
  const size_t rest = 3 * ((b.sh_degree() + 1) * (b.sh_degree() + 1) - 1);
  if (!has_len(b.positions(), 3 * n) || !has_len(b.log_scales(), 3 * n) || !has_len(b.opacities(), n) ||
      !has_len(b.rotations(), 3 * n) || !has_len(b.sh_dc(), 3 * n) || !has_len(b.sh_rest(), rest * n))
    return "bank attribute arrays do not match the Gaussian count " + std::to_string(n);
  const float ranges[6] = {b.log_scale_min(), b.log_scale_max(), b.dc_min(), b.dc_max(), b.rest_min(), b.rest_max()};
  for (int r = 0; r < 6; r += 2)
    if (!std::isfinite(ranges[r]) || !std::isfinite(ranges[r + 1]) || ranges[r] > ranges[r + 1])
      return "bank quantisation ranges are not finite and ordered";
  return "";
}

std::string check_weights(const schema::NetworkWeights& w, bool header_trained) {
  if (w.trained() != header_trained) return "weights 'trained' flag disagrees with the header";
  if (!w.tensors()) return w.trained() ? "trained weights hold no tensors" : "";
  for (size_t i = 0; i < w.tensors()->size(); ++i) {
    const schema::Tensor* t = w.tensors()->Get(static_cast<flatbuffers::uoffset_t>(i));
    const std::string what = "weights tensor " + std::to_string(i);
    if (!t->name() || t->name()->size() == 0) return what + " has no name";
    if (!t->shape() || !t->data()) return what + " (" + t->name()->str() + ") has no shape or data";
    uint64_t count = 1;
    for (uint32_t d : *t->shape()) {
      count *= d;
      if (count > (1ull << 32)) return what + " shape is absurd";
    }
    if (count != t->data()->size()) return what + " (" + t->name()->str() + ") data length disagrees with its shape";
    if (!all_finite(t->data())) return what + " (" + t->name()->str() + ") holds a non-finite value";
  }
  return "";
}

}  // namespace

Status Bundle::load_memory(const uint8_t* data, size_t size, const std::string& name, const BundleLoadOptions& options,
                           Bundle& out) {
  out = Bundle();
  if (data == nullptr && size != 0) return make_error(StatusCode::invalid_argument, name, "null bundle bytes");
  if (reinterpret_cast<uintptr_t>(data) % 8 != 0)
    return make_error(StatusCode::invalid_argument, name, "bundle bytes must be 8-byte aligned for zero-copy loading");
  Bundle b;
  b.data_ = data;
  b.size_ = size;
  EXG_RETURN_IF_ERROR(b.verify(name, options));
  out = std::move(b);
  return Status();
}

Status Bundle::load_file(const std::string& path, const BundleLoadOptions& options, Bundle& out) {
  out = Bundle();
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return make_error(StatusCode::io_error, path, "cannot open bundle file");
  std::fseek(f, 0, SEEK_END);
  const long len = std::ftell(f);
  std::fseek(f, 0, SEEK_SET);
  if (len < 0) {
    std::fclose(f);
    return make_error(StatusCode::io_error, path, "cannot determine the file size");
  }
  auto storage = std::make_shared<std::vector<uint64_t>>((static_cast<size_t>(len) + 7) / 8);
  const size_t got = len == 0 ? 0 : std::fread(storage->data(), 1, static_cast<size_t>(len), f);
  std::fclose(f);
  if (got != static_cast<size_t>(len)) return make_error(StatusCode::io_error, path, "read failed");
  Bundle b;
  EXG_RETURN_IF_ERROR(
      load_memory(reinterpret_cast<const uint8_t*>(storage->data()), static_cast<size_t>(len), path, options, b));
  b.owned_ = storage;
  out = std::move(b);
  return Status();
}

Status Bundle::verify(const std::string& name, const BundleLoadOptions& options) {
  auto malformed = [&](const std::string& why) { return make_error(StatusCode::malformed, name, why); };
  // Tier 1: header and section table.
  if (size_ == 0) return malformed("empty file");
  if (size_ < sizeof(BundleHeader)) return malformed("file of " + std::to_string(size_) + " bytes is shorter than the bundle header (truncated?)");
  BundleHeader h;
  std::memcpy(&h, data_, sizeof h);
  if (std::memcmp(h.magic, bundle::kMagic, 4) != 0) return malformed("not an excellgen bundle (bad magic)");
  if (h.format_version != bundle::kFormatVersion)
    return make_error(StatusCode::version_mismatch, name,
                      "bundle format version " + std::to_string(h.format_version) + "." + std::to_string(h.minor_version) +
                          " is not supported by this runtime (it reads version " + std::to_string(bundle::kFormatVersion) +
                          ".x); " + (h.format_version > bundle::kFormatVersion ? "use a newer runtime" : "re-bake the exemplar"));
  if (h.section_count < bundle::kRequiredSectionKinds || h.section_count > bundle::kMaxSections)
    return malformed("header: section count " + std::to_string(h.section_count) + " outside 4..16");
  const size_t table_end = sizeof(BundleHeader) + h.section_count * sizeof(SectionEntry);
  if (h.header_size != table_end) return malformed("header: header_size disagrees with the section count");
  if (size_ < table_end) return malformed("file ends inside the section table (truncated)");
  if (h.file_size != size_)
    return malformed("header says " + std::to_string(h.file_size) + " bytes, file has " + std::to_string(size_) +
                     (size_ < h.file_size ? " (truncated)" : " (trailing bytes)"));
  {
    BundleHeader zeroed = h;
    zeroed.header_crc = 0;
    uint32_t crc = crc32(&zeroed, sizeof zeroed);
    crc = crc32(data_ + sizeof(BundleHeader), table_end - sizeof(BundleHeader), crc);
    if (crc != h.header_crc) return make_error(StatusCode::corrupt, name, "header checksum mismatch (damaged file)");
  }
  for (uint8_t r : h.reserved)
    if (r != 0) return malformed("header: reserved bytes are not zero");
  flags_ = h.flags;
  if ((flags_ & ~static_cast<uint32_t>(bundle::kFlagTrained)) != 0) return malformed("header: unknown flags");

  std::vector<SectionEntry> entries(h.section_count);
  std::memcpy(entries.data(), data_ + sizeof(BundleHeader), h.section_count * sizeof(SectionEntry));
  const SectionEntry* by_kind[5] = {nullptr, nullptr, nullptr, nullptr, nullptr};
  for (size_t i = 0; i < entries.size(); ++i) {
    const SectionEntry& e = entries[i];
    const std::string what = "section " + std::to_string(i) + " (" + section_name(e.kind) + ")";
    const bool known = e.kind >= 1 && e.kind <= 4;
    if ((e.flags & ~static_cast<uint32_t>(bundle::kSectionOptional)) != 0 || e.reserved != 0)
      return malformed(what + ": unknown flags");
    if (!known && !(e.flags & bundle::kSectionOptional))
      return make_error(StatusCode::version_mismatch, name,
                        what + ": kind " + std::to_string(e.kind) + " is required by bundle version " +
                            std::to_string(h.format_version) + "." + std::to_string(h.minor_version) +
                            " and unknown to this runtime (it reads " + std::to_string(bundle::kFormatVersion) + "." +
                            std::to_string(bundle::kFormatMinorVersion) + "); use a newer runtime");
    if (known && by_kind[e.kind]) return malformed(what + ": appears twice");
    if (e.offset % bundle::kSectionAlignment != 0 || e.offset < table_end || e.offset > size_ || e.size > size_ - e.offset)
      return malformed(what + ": offset " + std::to_string(e.offset) + " size " + std::to_string(e.size) +
                       " outside the file or misaligned");
    for (size_t j = 0; j < i; ++j) {
      const SectionEntry& o = entries[j];
      if (e.offset < o.offset + o.size && o.offset < e.offset + e.size) return malformed(what + ": overlaps another section");
    }
    if (known) by_kind[e.kind] = &entries[i];
  }
  for (uint32_t k = 1; k <= 4; ++k)
    if (!by_kind[k]) return malformed(std::string("missing the ") + section_name(k) + " section");
  // Bytes outside every section (alignment padding) must be zero: no checksum
  // covers them, and a damaged file must never load as if it were intact.
  {
    std::vector<const SectionEntry*> sorted;
    for (const SectionEntry& e : entries) sorted.push_back(&e);
    std::sort(sorted.begin(), sorted.end(), [](auto* x, auto* y) { return x->offset < y->offset; });
    size_t gap = table_end;
    auto zero_until = [&](size_t end) {
      for (; gap < end; ++gap)
        if (data_[gap] != 0) return false;
      return true;
    };
    for (const SectionEntry* e : sorted) {
      if (!zero_until(static_cast<size_t>(e->offset)))
        return malformed("non-zero padding byte at offset " + std::to_string(gap));
      gap = static_cast<size_t>(e->offset + e->size);
    }
    if (!zero_until(size_)) return malformed("non-zero padding byte at offset " + std::to_string(gap));
  }

  // Tier 2: FlatBuffers verifier.
  auto verify_section = [&](uint32_t kind, auto* type_tag, auto*& root) -> Status {
    using T = std::remove_pointer_t<decltype(type_tag)>;
    const SectionEntry& e = *by_kind[kind];
    const uint8_t* p = data_ + e.offset;
    flatbuffers::Verifier v(p, static_cast<size_t>(e.size), 64, 10000000);
    if (!v.VerifyBuffer<T>(nullptr))
      return malformed(std::string(section_name(kind)) + " section fails FlatBuffers verification");
    root = flatbuffers::GetRoot<T>(p);
    return Status();
  };
  const schema::Metadata* metadata = nullptr;
  const schema::ExemplarVoxels* voxels = nullptr;
  const schema::GaussianBank* bank = nullptr;
  const schema::NetworkWeights* weights = nullptr;
  EXG_RETURN_IF_ERROR(verify_section(1, static_cast<schema::Metadata*>(nullptr), metadata));
  EXG_RETURN_IF_ERROR(verify_section(2, static_cast<schema::ExemplarVoxels*>(nullptr), voxels));
  EXG_RETURN_IF_ERROR(verify_section(3, static_cast<schema::GaussianBank*>(nullptr), bank));
  EXG_RETURN_IF_ERROR(verify_section(4, static_cast<schema::NetworkWeights*>(nullptr), weights));

  // Tier 3: semantics.
  std::string bad = check_metadata(*metadata);
  if (bad.empty()) bad = check_voxels(*voxels, *metadata);
  if (bad.empty()) bad = check_bank(*bank, *metadata, *voxels);
  if (bad.empty()) bad = check_weights(*weights, trained());
  if (!bad.empty()) return malformed(bad);

  // Tier 4: checksums of the section bytes.
  // Skipped sections too: a damaged file must not load as intact.
  if (options.verify_checksums) {
    for (const SectionEntry& e : entries) {
      if (crc32(data_ + e.offset, static_cast<size_t>(e.size)) != e.crc32) {
        return make_error(StatusCode::corrupt, name,
                          std::string(section_name(e.kind)) + " section checksum mismatch (damaged file)");
      }
    }
  }
  minor_version_ = h.minor_version;
  metadata_ = bundle_decode::view_of(*metadata);
  levels_ = bundle_decode::view_of(*voxels);
  bank_ = bundle_decode::view_of(*bank);
  weights_ = bundle_decode::view_of(*weights);
  loaded_ = true;
  content_id_ = 1469598103934665603ull;  // FNV-1a over header and section table
  for (size_t i = 0; i < table_end; ++i) content_id_ = (content_id_ ^ data_[i]) * 1099511628211ull;
  return Status();
}

const VoxelLevelView* Bundle::voxel_level(uint32_t resolution) const {
  for (const VoxelLevelView& l : levels_)
    if (l.resolution == resolution) return &l;
  return nullptr;
}

}  // namespace exg
