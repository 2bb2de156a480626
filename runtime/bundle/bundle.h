// Loading and verifying an exemplar bundle. Loading from memory is zero-copy:
// the Bundle points into the caller's bytes, which must outlive it (and stay
// 8-byte aligned for the FlatBuffers reads; file loads own an aligned copy).
//
// Verification runs in tiers, cheapest first, and stops at the first failure:
//   1. header and section table: magic, version, sizes, bounds, alignment, overlap, header CRC
//   2. the FlatBuffers verifier on every section
//   3. semantics: counts agree, keys sorted and in range, offsets monotonic, floats finite
//   4. section CRCs (skippable with LoadOptions::verify_checksums = false, for fuzzing)
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "bundle/bundle_format.h"
#include "bundle/bundle_views.h"
#include "core/status.h"

namespace exg {

struct BundleLoadOptions {
  bool verify_checksums = true;
};

class Bundle {
 public:
  // Zero-copy: `data` must stay alive and unchanged while the Bundle is used.
  static Status load_memory(const uint8_t* data, size_t size, const std::string& name,
                            const BundleLoadOptions& options, Bundle& out);
  // Reads the file into memory the Bundle owns, then verifies.
  static Status load_file(const std::string& path, const BundleLoadOptions& options, Bundle& out);

  bool loaded() const { return loaded_; }
  bool trained() const { return (flags_ & bundle::kFlagTrained) != 0; }
  uint32_t format_version() const { return bundle::kFormatVersion; }
  uint32_t minor_version() const { return minor_version_; }  // as written (may exceed this runtime's)
  // A 64-bit digest of the header and section table, which hold every
  // section's size and CRC-32: it changes whenever the bundle's content does
  // (the generation cache keys on it).
  uint64_t content_id() const { return content_id_; }
  const uint8_t* data() const { return data_; }
  size_t size() const { return size_; }

  // The decoded sections (bundle_views.h), valid once loaded.
  const BundleMetadataView& metadata() const { return metadata_; }
  const std::vector<VoxelLevelView>& voxel_levels() const { return levels_; }
  const VoxelLevelView* voxel_level(uint32_t resolution) const;  // null when the bundle has none
  const GaussianBankView& bank() const { return bank_; }
  const NetworkWeightsView& weights() const { return weights_; }

 private:
  Status verify(const std::string& name, const BundleLoadOptions& options);

  std::shared_ptr<std::vector<uint64_t>> owned_;  // file loads: 8-byte aligned storage
  const uint8_t* data_ = nullptr;
  size_t size_ = 0;
  uint32_t flags_ = 0;
  uint32_t minor_version_ = 0;
  uint64_t content_id_ = 0;
  bool loaded_ = false;
  BundleMetadataView metadata_;
  std::vector<VoxelLevelView> levels_;
  GaussianBankView bank_;
  NetworkWeightsView weights_;
};

// Packs 3 voxel coordinates into the key the bundle uses: x + R (y + R z).
inline uint32_t voxel_key(uint32_t x, uint32_t y, uint32_t z, uint32_t resolution) {
  return x + resolution * (y + resolution * z);
}

}  // namespace exg
