// libFuzzer target: bundled SOG reader (ZIP directory, inflate, CRC-32, meta.json,
// WebP textures). Mutations inside entries mostly stop at the CRC check; the
// unit tests (tests/unit/test_sog.cpp) damage meta.json and textures directly.
#include "io/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::GaussianScene scene;
  const exg::Status st = exg::io::read_sog(data, size, "fuzz.sog", scene);
  if (st.ok() ? !scene.check_consistent().empty() : scene.size() != 0) __builtin_trap();
  return 0;
}
