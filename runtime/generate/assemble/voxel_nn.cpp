#include "generate/assemble/voxel_nn.h"

#include "bundle/bank_decode.h"

namespace exg {

Status match_voxels_nn(const VoxelSet& ex, const VoxelSet& gen, const Parallel& par, std::vector<uint32_t>& match) {
  if (ex.features.size() != 8 * ex.size() || gen.features.size() != 8 * gen.size())
    return Status(StatusCode::invalid_argument, "voxel sets need 8 features per voxel");
  if (ex.size() == 0) return Status(StatusCode::invalid_argument, "the exemplar has no voxels");
  match.assign(gen.size(), 0);
  constexpr uint32_t kBlock = 256;
  const uint32_t blocks = static_cast<uint32_t>((gen.size() + kBlock - 1) / kBlock);
  par.for_each(blocks, [&](uint32_t b) {
    const size_t end = std::min(gen.size(), static_cast<size_t>(b + 1) * kBlock);
    for (size_t g = static_cast<size_t>(b) * kBlock; g < end; ++g) {
      const float* f = &gen.features[8 * g];
      float best = -1e30f;
      uint32_t arg = 0;
      for (size_t e = 0; e < ex.size(); ++e) {
        const float* h = &ex.features[8 * e];
        float d = 0;
        for (int k = 0; k < 8; ++k) d += f[k] * h[k];
        if (d > best) best = d, arg = static_cast<uint32_t>(e);
      }
      match[g] = arg;
    }
  });
  return Status();
}

Status assemble_matched(const Bundle& bundle, const VoxelSet& gen, const std::vector<uint32_t>& match,
                        GaussianScene& out) {
  const GaussianBankView& bank = bundle.bank();
  const uint32_t R = bank.resolution;
  if (gen.resolution != R) return Status(StatusCode::invalid_argument, "generated voxels are not at the bank's resolution");
  if (match.size() != gen.size()) return Status(StatusCode::invalid_argument, "one match per generated voxel is needed");
  const Span<uint32_t>& off = bank.cell_offsets;
  size_t total = 0;
  for (uint32_t m : match) {
    if (m + 1 >= off.size()) return Status(StatusCode::invalid_argument, "match index outside the exemplar's voxels");
    total += off[m + 1] - off[m];
  }
  out = GaussianScene();
  out.sh_degree = static_cast<int>(bank.sh_degree);
  out.axes = out.source_axes = AxisConvention::rub;
  out.resize(total);
  size_t slot = 0;
  for (size_t g = 0; g < gen.size(); ++g) {
    uint32_t c[3];
    VoxelSet::coords_of(gen.keys[g], R, c);
    for (uint32_t i = off[match[g]]; i < off[match[g] + 1]; ++i)
      decode_bank_gaussian(bundle, i, c[0], c[1], c[2], out, slot++);
  }
  return Status();
}

}  // namespace exg
