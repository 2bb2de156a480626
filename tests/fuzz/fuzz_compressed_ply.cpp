// libFuzzer target: PlayCanvas compressed PLY reader (chunk bounds, packed
// position/rotation/scale/colour words, optional SH bytes), called directly.
#include "io/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::GaussianScene scene;
  const exg::Status st = exg::io::read_compressed_ply(data, size, "fuzz.compressed.ply", scene);
  if (st.ok() ? !scene.check_consistent().empty() : scene.size() != 0) __builtin_trap();
  return 0;
}
