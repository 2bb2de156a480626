// libFuzzer target: bundle loader with the section checksums off and the header
// CRC resealed after mutation (so mutations reach the section table checks, the
// FlatBuffers verifier and the semantic checks), then everything a host reads
// from a loaded bundle: the bank decode, the voxel levels and the weights.
#include <vector>

#include "bundle/bank_decode.h"
#include "bundle/bundle.h"
#include "fuzz_support.h"
#include "generate/gca/bundle_weights.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<uint64_t> aligned = exg::fuzz::aligned_copy(data, size);
  exg::fuzz::reseal_bundle(reinterpret_cast<uint8_t*>(aligned.data()), size);
  exg::BundleLoadOptions options;
  options.verify_checksums = false;
  exg::Bundle bundle;
  if (!exg::Bundle::load_memory(reinterpret_cast<const uint8_t*>(aligned.data()), size, "fuzz.exgb", options, bundle).ok())
    return 0;
  exg::GaussianScene bank;
  exg::decode_bank(bundle, bank);
  exg::VoxelSet fine, coarse;
  (void)exg::gca::exemplar_level(bundle, bundle.metadata().fine_resolution, fine);
  (void)exg::gca::exemplar_level(bundle, bundle.metadata().coarse_resolution, coarse);
  exg::gca::Weights weights;
  (void)exg::gca::weights_from_bundle(bundle, weights);
  return 0;
}
