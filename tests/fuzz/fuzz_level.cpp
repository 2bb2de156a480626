// libFuzzer target: the sample host's glTF level loader (tinygltf + the
// extras.excellgen volume parser). A level from a mod must load or be refused
// with a message; whatever loads must be self-consistent.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "level.h"

namespace {

// The level root: a scratch folder holding the bundle name the seeds use (so
// volumes can load) and nothing a buffer URI could name.
const std::string& level_root() {
  static const std::string root = [] {
    char tmpl[] = "/tmp/exg_fuzz_level_XXXXXX";
    const char* made = mkdtemp(tmpl);
    if (!made) __builtin_trap();
    const std::string r = std::string(made) + "/";
    if (FILE* f = std::fopen((r + "plant.exgb").c_str(), "wb")) std::fclose(f);
    return r;
  }();
  return root;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  level::Level lvl;
  std::string error;
  if (!level::load_level_memory(data, size, level_root(), lvl, error)) {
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
