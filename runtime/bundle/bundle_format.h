// The fixed, little-endian container of an exemplar bundle (.exgb):
//
//   BundleHeader (48 bytes) | SectionEntry x section_count (32 bytes each) | sections
//
// Each section is one FlatBuffer (schema: sdk/schema/bundle.fbs), starting at a
// 16-byte-aligned offset, and carries its own CRC-32. The header CRC covers the
// header (with header_crc = 0) and the section table, so a damaged table is
// caught before any offset in it is used.
//
// Versions: format_version is the major version; readers refuse any other
// with StatusCode::version_mismatch and a message naming both. minor_version
// counts compatible additions within a major version: new optional sections
// (flag kSectionOptional: a reader that does not know the kind skips it) and
// new optional FlatBuffers fields (old readers ignore them). Readers accept
// any minor version; a section of unknown kind without the optional flag is
// refused as needing a newer runtime. Released: 1.0 (minor 0; the bytes now
// called minor_version were reserved zero), 1.1 (the optional-section rule),
// 1.2 (Metadata.metres_per_unit, the capture's physical scale).
// Bundles of each are kept in tests/data/golden/ and must keep loading.
#pragma once

#include <cstdint>

namespace exg::bundle {

constexpr char kMagic[4] = {'E', 'X', 'G', 'B'};
constexpr uint32_t kFormatVersion = 1;
constexpr uint32_t kFormatMinorVersion = 2;  // what this writer writes
constexpr uint32_t kSectionAlignment = 16;
constexpr uint32_t kMaxSections = 16;

enum class SectionKind : uint32_t {
  metadata = 1,  // schema::Metadata
  voxels = 2,    // schema::ExemplarVoxels
  bank = 3,      // schema::GaussianBank
  weights = 4,   // schema::NetworkWeights
};
constexpr uint32_t kRequiredSectionKinds = 4;  // kinds 1..4, each exactly once

enum SectionFlags : uint32_t {
  kSectionOptional = 1u << 0,  // readers that do not know the kind skip the section
};

enum HeaderFlags : uint32_t {
  kFlagTrained = 1u << 0,  // the weights section holds trained weights
};

#pragma pack(push, 1)
struct BundleHeader {
  char magic[4];
  uint32_t format_version;
  uint32_t header_size;    // sizeof(BundleHeader) + section_count * sizeof(SectionEntry)
  uint32_t flags;          // HeaderFlags
  uint64_t file_size;      // total bytes; a mismatch means truncation or trailing junk
  uint32_t section_count;
  uint32_t header_crc;     // CRC-32 of header (this field zero) + section table
  uint32_t minor_version;  // compatible additions within format_version (0 in 1.0 bundles)
  uint8_t reserved[12];    // zero
};

struct SectionEntry {
  uint32_t kind;      // SectionKind
  uint32_t flags;     // SectionFlags; other bits zero (reserved for compression)
  uint64_t offset;    // from the start of the file, kSectionAlignment-aligned
  uint64_t size;
  uint32_t crc32;     // CRC-32 of the section bytes
  uint32_t reserved;  // zero
};
#pragma pack(pop)

static_assert(sizeof(BundleHeader) == 48, "header layout is part of the format");
static_assert(sizeof(SectionEntry) == 32, "section entry layout is part of the format");

}  // namespace exg::bundle
