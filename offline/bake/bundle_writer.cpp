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

std::vector<uint8_t> serialize_bundle(const BundleContents& c) {
  std::vector<uint8_t> sections[4] = {
      pack_section(c.metadata, [](auto& fbb, auto* o) { return schema::Metadata::Pack(fbb, o); }),
      pack_section(c.voxels, [](auto& fbb, auto* o) { return schema::ExemplarVoxels::Pack(fbb, o); }),
      pack_section(c.bank, [](auto& fbb, auto* o) { return schema::GaussianBank::Pack(fbb, o); }),
      pack_section(c.weights, [](auto& fbb, auto* o) { return schema::NetworkWeights::Pack(fbb, o); }),
  };
  constexpr uint32_t kCount = 4;
  const size_t table_end = sizeof(bundle::BundleHeader) + kCount * sizeof(bundle::SectionEntry);
  bundle::SectionEntry entries[kCount];
  std::memset(entries, 0, sizeof entries);
  size_t offset = align_up(table_end);
  for (uint32_t s = 0; s < kCount; ++s) {
    entries[s].kind = s + 1;
    entries[s].offset = offset;
    entries[s].size = sections[s].size();
    entries[s].crc32 = crc32(sections[s].data(), sections[s].size());
    offset = align_up(offset + sections[s].size());
  }
  const size_t total = entries[kCount - 1].offset + entries[kCount - 1].size;

  bundle::BundleHeader h;
  std::memset(&h, 0, sizeof h);
  std::memcpy(h.magic, bundle::kMagic, 4);
  h.format_version = bundle::kFormatVersion;
  h.header_size = static_cast<uint32_t>(table_end);
  h.flags = c.weights.trained ? static_cast<uint32_t>(bundle::kFlagTrained) : 0u;
  h.file_size = total;
  h.section_count = kCount;
  uint32_t crc = crc32(&h, sizeof h);
  crc = crc32(entries, sizeof entries, crc);
  h.header_crc = crc;

  std::vector<uint8_t> out(total, 0);
  std::memcpy(out.data(), &h, sizeof h);
  std::memcpy(out.data() + sizeof h, entries, sizeof entries);
  for (uint32_t s = 0; s < kCount; ++s)
    std::memcpy(out.data() + entries[s].offset, sections[s].data(), sections[s].size());
  return out;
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
