#include "bundle/bank_decode.h"

#include "bundle/bank_codec.h"

namespace exg {

void decode_bank_gaussian(const Bundle& bundle, uint32_t i, uint32_t x, uint32_t y, uint32_t z, GaussianScene& out,
                          size_t slot) {
  using namespace bank_codec;
  const GaussianBankView& b = bundle.bank();
  const float voxel = 2.0f / static_cast<float>(b.resolution);
  const uint32_t cell[3] = {x, y, z};
  for (int a = 0; a < 3; ++a) {
    out.positions[3 * slot + a] =
        -1.0f + voxel * (static_cast<float>(cell[a]) + decode_position(b.positions[3 * i + a]));
    out.log_scales[3 * slot + a] = decode_range(b.log_scales[3 * i + a], b.log_scale_min, b.log_scale_max);
  }
  out.opacity_logits[slot] = decode_opacity_logit(b.opacities[i]);
  const uint8_t* rot = b.rotations.data() + 3 * static_cast<size_t>(i);
  decode_rotation(static_cast<uint32_t>(rot[0]) | static_cast<uint32_t>(rot[1]) << 8 | static_cast<uint32_t>(rot[2]) << 16,
                  &out.rotations[4 * slot]);
  const int K = out.sh_coeffs();
  float* sh = &out.sh[slot * static_cast<size_t>(K) * 3];
  for (int c = 0; c < 3; ++c) sh[c] = decode_range(b.sh_dc[3 * i + c], b.dc_min, b.dc_max);
  const uint32_t rest = 3 * static_cast<uint32_t>(K - 1);
  for (uint32_t r = 0; r < rest; ++r) sh[3 + r] = decode_range(b.sh_rest[rest * i + r], b.rest_min, b.rest_max);
}

void decode_bank(const Bundle& bundle, GaussianScene& out) {
  const GaussianBankView& b = bundle.bank();
  const VoxelLevelView* fine = bundle.voxel_level(b.resolution);
  out = GaussianScene();
  out.sh_degree = static_cast<int>(b.sh_degree);
  out.axes = out.source_axes = AxisConvention::rub;  // canonical: +y up, right-handed
  out.resize(b.count);
  const uint32_t R = b.resolution;
  for (size_t v = 0; v < fine->keys.size(); ++v) {
    const uint32_t k = fine->keys[v];
    for (uint32_t i = b.cell_offsets[v]; i < b.cell_offsets[v + 1]; ++i)
      decode_bank_gaussian(bundle, i, k % R, (k / R) % R, k / (R * R), out, i);
  }
}

}  // namespace exg
