// libFuzzer target: the sample host's glTF level loader (tinygltf + the
// extras.excellgen volume parser). A level from a mod must load or be refused
// with a message; whatever loads must be self-consistent.
#include <cmath>
#include <cstdint>

#include "level.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  level::Level lvl;
  std::string error;
  // No folder: external buffer URIs do not resolve to files next to the fuzzer.
  if (!level::load_level_memory(data, size, "/nonexistent/", lvl, error)) {
    if (error.empty()) __builtin_trap();
    return 0;
  }
  if (lvl.opaque.size() % 3 != 0) __builtin_trap();
  for (const level::Volume& v : lvl.volumes) {
    if (v.bundle.empty() || v.name.empty()) __builtin_trap();
    if (v.is_mesh && (v.indices.empty() || v.indices.size() % 3 != 0)) __builtin_trap();
    for (uint32_t i : v.indices)
      if (i >= v.local_positions.size() / 3) __builtin_trap();
  }
  return 0;
}
