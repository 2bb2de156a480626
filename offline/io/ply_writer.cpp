// Binary PLY in the original 3DGS trainer's property order, so other tools that
// assume that order (instead of matching names) read our files too. Axes: PLY
// files are RDF (y down, as captures and every PLY reader have them); a RUB
// scene (generated, canonical +y up) is flipped on the way out (io/axis_flip.h).
#include <cstring>

#include "io/axis_flip.h"
#include "io/scene_io.h"
#include "util/file.h"

namespace exg::io {

std::vector<uint8_t> encode_ply(const GaussianScene& in) {
  const GaussianScene scene = in_rdf_axes(in);
  const size_t n = scene.size();
  const int K = scene.sh_coeffs();
  const size_t rest = 3 * static_cast<size_t>(K - 1), F = scene.feature_count();
  std::string h = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(n) + "\n";
  for (const char* p : {"x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"})
    h += std::string("property float ") + p + "\n";
  for (size_t r = 0; r < rest; ++r) h += "property float f_rest_" + std::to_string(r) + "\n";
  for (const char* p : {"opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"})
    h += std::string("property float ") + p + "\n";
  for (size_t f = 0; f < F; ++f) h += "property float f_feat_" + std::to_string(f) + "\n";
  h += "end_header\n";

  const size_t row = 17 + rest + F;
  std::vector<uint8_t> bytes(h.size() + n * row * 4);
  std::memcpy(bytes.data(), h.data(), h.size());
  std::vector<float> rowbuf(row);
  for (size_t i = 0; i < n; ++i) {
    float* r = rowbuf.data();
    for (int c = 0; c < 3; ++c) *r++ = scene.positions[3 * i + c];
    for (int c = 0; c < 3; ++c) *r++ = 0.0f;  // normals: unused by splatting
    for (int c = 0; c < 3; ++c) *r++ = scene.sh[(i * K) * 3 + c];
    for (int c = 0; c < 3; ++c)
      for (int k = 1; k < K; ++k) *r++ = scene.sh[(i * K + k) * 3 + c];
    *r++ = scene.opacity_logits[i];
    for (int c = 0; c < 3; ++c) *r++ = scene.log_scales[3 * i + c];
    for (int c = 0; c < 4; ++c) *r++ = scene.rotations[4 * i + c];
    for (size_t f = 0; f < F; ++f) *r++ = scene.features[i * F + f];
    std::memcpy(bytes.data() + h.size() + i * row * 4, rowbuf.data(), row * 4);
  }
  return bytes;
}

Status write_ply_file(const GaussianScene& scene, const std::string& path) {
  const std::string bad = scene.check_consistent();
  if (!bad.empty()) return make_error(StatusCode::invalid_argument, path, "cannot write an inconsistent scene: " + bad);
  const std::vector<uint8_t> bytes = encode_ply(scene);
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg::io
