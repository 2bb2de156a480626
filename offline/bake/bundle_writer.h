// Serialises bundle contents (FlatBuffers object API, schema sdk/schema/bundle.fbs)
// into the versioned container of runtime/bundle/bundle_format.h, and back.
// Serialisation is deterministic: the same contents give the same bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bundle/bundle.h"
#include "bundle_generated.h"
#include "core/status.h"

namespace exg {

struct BundleContents {
  schema::MetadataT metadata;
  schema::ExemplarVoxelsT voxels;
  schema::GaussianBankT bank;
  schema::NetworkWeightsT weights;
};

std::vector<uint8_t> serialize_bundle(const BundleContents& contents);

// The container around already-serialised sections, in order: header (this
// writer's format version, the given minor version and flags), section table
// with CRCs, 16-byte-aligned sections with zero padding. Tests use it to write
// bundles of other minor versions (extra optional sections, newer fields).
struct RawSection {
  uint32_t kind;
  uint32_t flags;  // bundle::SectionFlags
  std::vector<uint8_t> bytes;
};
std::vector<uint8_t> assemble_bundle(const std::vector<RawSection>& sections, uint32_t header_flags,
                                     uint32_t minor_version);
// Unpacks a loaded (verified) bundle into editable contents.
void unpack_bundle(const Bundle& bundle, BundleContents& out);
// Atomic write (temporary file, then rename).
Status write_bundle_file(const BundleContents& contents, const std::string& path);

}  // namespace exg
