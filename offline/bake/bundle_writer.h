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
// Unpacks a loaded (verified) bundle into editable contents.
void unpack_bundle(const Bundle& bundle, BundleContents& out);
// Atomic write (temporary file, then rename).
Status write_bundle_file(const BundleContents& contents, const std::string& path);

}  // namespace exg
