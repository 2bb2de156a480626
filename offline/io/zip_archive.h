// Read-only ZIP archives held in memory: what a bundled SOG (.sog) is. The
// central directory is the index (the writer's local headers may defer sizes to
// data descriptors); entries are stored or deflated, each checked against its
// CRC-32. Not supported, and refused by name: ZIP64, encryption, multi-disk
// archives, other compression methods.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg::io {

class ZipArchive {
 public:
  // Reads the directory of `data` (kept by pointer: it must outlive the archive).
  // `name` prefixes error messages.
  static Status open(const uint8_t* data, size_t size, const std::string& name, ZipArchive& out);

  size_t entry_count() const { return entries_.size(); }
  bool contains(const std::string& entry) const;
  // The entry's uncompressed bytes; malformed (naming the entry) when its data runs
  // past the archive, inflates wrongly or fails its CRC-32; not-found names it too.
  Status extract(const std::string& entry, std::vector<uint8_t>& out) const;

  // Entries larger than this are refused (SOG textures are at most a few hundred MB).
  static constexpr uint64_t kMaxEntryBytes = uint64_t{1} << 31;

 private:
  struct Entry {
    std::string name;
    uint16_t method = 0;
    uint32_t crc32 = 0;
    uint64_t compressed_size = 0, size = 0;
    uint64_t local_header_offset = 0;
  };
  const Entry* find(const std::string& entry) const;

  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  std::string name_;
  std::vector<Entry> entries_;
};

}  // namespace exg::io
