// Serialises bundle contents into the versioned container of
// bundle/bundle_format.h, and back. Deterministic: the same contents give the
// same bytes. Built as its own library (exg_bundle_writer) for the baker and
// the tests: a game only reads bundles.
#pragma once

#include <cstdint>
#include <vector>

#include "bundle/bundle.h"
#include "bundle/write/bundle_contents.h"

namespace exg {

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
// The serialised sections of `contents`, in the writer's order (metadata, voxels, bank, weights).
std::vector<RawSection> bundle_sections(const BundleContents& contents);
// Unpacks a loaded (verified) bundle into editable contents.
void unpack_bundle(const Bundle& bundle, BundleContents& out);

}  // namespace exg
