#include "bake/bundle_writer.h"

#include <cstring>

#include "core/crc32.h"
#include "util/file.h"

namespace exg {
namespace {

template <class T, class F>
std::vector<uint8_t> pack_section(const T& object, F&& pack) {
  flatbuffers::FlatBufferBuilder fbb(1 << 16);
  fbb.Finish(pack(fbb, &object));
  return std::vector<uint8_t>(fbb.GetBufferPointer(), fbb.GetBufferPointer() + fbb.GetSize());
}

size_t align_up(size_t v) { return (v + bundle::kSectionAlignment - 1) / bundle::kSectionAlignment * bundle::kSectionAlignment; }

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

std::vector<uint8_t> serialize_bundle(const BundleContents& c) {
  using bundle::SectionKind;
  const std::vector<RawSection> sections = {
      {static_cast<uint32_t>(SectionKind::metadata), 0,
       pack_section(c.metadata, [](auto& fbb, auto* o) { return schema::Metadata::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::voxels), 0,
       pack_section(c.voxels, [](auto& fbb, auto* o) { return schema::ExemplarVoxels::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::bank), 0,
       pack_section(c.bank, [](auto& fbb, auto* o) { return schema::GaussianBank::Pack(fbb, o); })},
      {static_cast<uint32_t>(SectionKind::weights), 0,
       pack_section(c.weights, [](auto& fbb, auto* o) { return schema::NetworkWeights::Pack(fbb, o); })},
  };
  return assemble_bundle(sections, c.weights.trained ? static_cast<uint32_t>(bundle::kFlagTrained) : 0u,
                         bundle::kFormatMinorVersion);
}

void unpack_bundle(const Bundle& b, BundleContents& out) {
  b.metadata().UnPackTo(&out.metadata);
  b.voxels().UnPackTo(&out.voxels);
  b.bank().UnPackTo(&out.bank);
  b.weights().UnPackTo(&out.weights);
}

Status write_bundle_file(const BundleContents& contents, const std::string& path) {
  const std::vector<uint8_t> bytes = serialize_bundle(contents);
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg
