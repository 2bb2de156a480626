// libFuzzer target: .splat reader.
#include "io/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::GaussianScene scene;
  const exg::Status st = exg::io::read_splat(data, size, "fuzz.splat", scene);
  if (st.ok() ? !scene.check_consistent().empty() : scene.size() != 0) __builtin_trap();
  return 0;
}
