// libFuzzer target: glTF KHR_gaussian_splatting reader (GLB and .gltf JSON, through tinygltf).
#include "io/scene_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  exg::GaussianScene scene;
  const exg::Status st = exg::io::read_gltf_splats(data, size, "fuzz.glb", scene);
  if (st.ok() ? !scene.check_consistent().empty() : scene.size() != 0) __builtin_trap();
  return 0;
}
