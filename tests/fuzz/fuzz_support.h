// Helpers the libFuzzer targets share: a reader that takes values off the
// front of the input (zero once it runs dry), and a bundle "reseal" that
// rewrites the header and section CRCs of a mutated bundle so mutations get past
// the checksums to the checks behind them (the checksum code itself is trivial).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "bundle/bundle_format.h"
#include "core/crc32.h"

namespace exg::fuzz {

struct Input {
  const uint8_t* p;
  size_t n;
  template <class T>
  T take() {
    T v{};
    if (n >= sizeof(T)) {
      std::memcpy(&v, p, sizeof(T));
      p += sizeof(T);
      n -= sizeof(T);
    }
    return v;
  }
};

// 8-byte aligned copy of `size` bytes (the bundle loader needs the alignment).
inline std::vector<uint64_t> aligned_copy(const uint8_t* data, size_t size) {
  std::vector<uint64_t> out(size / 8 + 1);
  if (size) std::memcpy(out.data(), data, size);
  return out;
}

// Recomputes the section CRCs (for entries inside the buffer) and the header
// CRC when the bytes hold a header and a whole section table; else no change.
inline void reseal_bundle(uint8_t* data, size_t size) {
  using bundle::BundleHeader;
  using bundle::SectionEntry;
  if (size < sizeof(BundleHeader)) return;
  BundleHeader h;
  std::memcpy(&h, data, sizeof h);
  if (h.section_count > bundle::kMaxSections) return;
  const size_t table_end = sizeof(BundleHeader) + h.section_count * sizeof(SectionEntry);
  if (size < table_end) return;
  for (uint32_t i = 0; i < h.section_count; ++i) {
    SectionEntry e;
    uint8_t* at = data + sizeof(BundleHeader) + i * sizeof(SectionEntry);
    std::memcpy(&e, at, sizeof e);
    if (e.offset > size || e.size > size - e.offset) continue;
    e.crc32 = crc32(data + e.offset, static_cast<size_t>(e.size));
    std::memcpy(at, &e, sizeof e);
  }
  h.header_crc = 0;
  uint32_t crc = crc32(&h, sizeof h);
  crc = crc32(data + sizeof(BundleHeader), table_end - sizeof(BundleHeader), crc);
  std::memcpy(data + offsetof(BundleHeader, header_crc), &crc, sizeof crc);
}

}  // namespace exg::fuzz
