// libFuzzer target: PLY (binary, ASCII, PlayCanvas compressed) scene reader.
#include "io/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::GaussianScene scene;
  const exg::Status st = exg::io::read_ply(data, size, "fuzz.ply", scene);
  // A success must be a consistent scene; a failure must leave nothing behind.
  if (st.ok() ? !scene.check_consistent().empty() : scene.size() != 0) __builtin_trap();
  return 0;
}
