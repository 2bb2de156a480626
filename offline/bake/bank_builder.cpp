#include "bake/bank_builder.h"

#include <algorithm>
#include <cmath>

#include "bundle/bank_codec.h"

namespace exg {
namespace {

float max_log_scale(uint32_t fine_resolution) {
  return std::log(kMaxScaleVoxels * 2.0f / static_cast<float>(fine_resolution));
}

}  // namespace

void build_bank(const GaussianScene& s, const VoxelGrid& fine, contents::GaussianBank& bank,
                std::vector<uint32_t>* kept_order) {
  using namespace bank_codec;
  const uint32_t R = fine.resolution;
  const int K = s.sh_coeffs();
  const size_t rest = 3 * static_cast<size_t>(K - 1);
  // (cell slot, Gaussian) for Gaussians in occupied fine voxels, stable in Gaussian order.
  std::vector<std::pair<uint32_t, uint32_t>> members;
  for (size_t i = 0; i < s.size(); ++i) {
    const int x = voxel_index(s.positions[3 * i], R), y = voxel_index(s.positions[3 * i + 1], R),
              z = voxel_index(s.positions[3 * i + 2], R);
    if (x < 0 || y < 0 || z < 0) continue;
    const uint32_t key = static_cast<uint32_t>(x) + R * (static_cast<uint32_t>(y) + R * static_cast<uint32_t>(z));
    auto it = std::lower_bound(fine.keys.begin(), fine.keys.end(), key);
    if (it == fine.keys.end() || *it != key) continue;
    members.push_back({static_cast<uint32_t>(it - fine.keys.begin()), static_cast<uint32_t>(i)});
  }
  std::stable_sort(members.begin(), members.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });

  const float ls_cap = max_log_scale(R);
  bank = contents::GaussianBank();
  bank.resolution = R;
  bank.sh_degree = static_cast<uint32_t>(s.sh_degree);
  bank.count = static_cast<uint32_t>(members.size());
  // Ranges over the kept Gaussians.
  float ls_lo = INFINITY, ls_hi = -INFINITY, dc_lo = INFINITY, dc_hi = -INFINITY, r_lo = 0, r_hi = 0;
  bool have_rest = false;
  for (const auto& m : members) {
    const size_t g = m.second;
    for (int a = 0; a < 3; ++a) {
      const float ls = std::min(s.log_scales[3 * g + a], ls_cap);
      ls_lo = std::min(ls_lo, ls), ls_hi = std::max(ls_hi, ls);
      const float dc = s.sh[g * K * 3 + a];
      dc_lo = std::min(dc_lo, dc), dc_hi = std::max(dc_hi, dc);
    }
    for (size_t r = 0; r < rest; ++r) {
      const float v = s.sh[g * K * 3 + 3 + r];
      if (!have_rest) r_lo = r_hi = v, have_rest = true;
      r_lo = std::min(r_lo, v), r_hi = std::max(r_hi, v);
    }
  }
  if (members.empty()) ls_lo = ls_hi = dc_lo = dc_hi = 0;
  bank.log_scale_min = ls_lo, bank.log_scale_max = ls_hi;
  bank.dc_min = dc_lo, bank.dc_max = dc_hi;
  bank.rest_min = r_lo, bank.rest_max = r_hi;

  const size_t n = members.size();
  bank.cell_offsets.assign(fine.keys.size() + 1, 0);
  bank.positions.resize(3 * n);
  bank.log_scales.resize(3 * n);
  bank.opacities.resize(n);
  bank.rotations.resize(3 * n);
  bank.sh_dc.resize(3 * n);
  bank.sh_rest.resize(rest * n);
  if (kept_order) kept_order->clear();
  const float inv_voxel = static_cast<float>(R) / 2.0f;
  for (size_t j = 0; j < n; ++j) {
    const uint32_t cell = members[j].first, g = members[j].second;
    bank.cell_offsets[cell + 1] = static_cast<uint32_t>(j + 1);
    const uint32_t key = fine.keys[cell];
    const uint32_t c[3] = {key % R, (key / R) % R, key / (R * R)};
    for (int a = 0; a < 3; ++a) {
      const float local = (s.positions[3 * g + a] + 1.0f) * inv_voxel - static_cast<float>(c[a]);
      bank.positions[3 * j + a] = encode_position(local);
      bank.log_scales[3 * j + a] = encode_range(std::min(s.log_scales[3 * g + a], ls_cap), ls_lo, ls_hi);
      bank.sh_dc[3 * j + a] = encode_range(s.sh[g * K * 3 + a], dc_lo, dc_hi);
    }
    bank.opacities[j] = encode_unit(sigmoid(s.opacity_logits[g]));
    const uint32_t rot = encode_rotation(&s.rotations[4 * g]);
    for (int b = 0; b < 3; ++b) bank.rotations[3 * j + b] = static_cast<uint8_t>(rot >> (8 * b));
    for (size_t r = 0; r < rest; ++r) bank.sh_rest[rest * j + r] = encode_range(s.sh[g * K * 3 + 3 + r], r_lo, r_hi);
    if (kept_order) kept_order->push_back(g);
  }
  // Offsets are cumulative; fill cells after the last member of each run.
  for (size_t v = 1; v < bank.cell_offsets.size(); ++v)
    bank.cell_offsets[v] = std::max(bank.cell_offsets[v], bank.cell_offsets[v - 1]);
}

GaussianScene bank_reference_scene(const GaussianScene& s, const std::vector<uint32_t>& order, uint32_t R) {
  GaussianScene out;
  out.sh_degree = s.sh_degree;
  out.axes = out.source_axes = s.axes;
  out.resize(order.size());
  const size_t K3 = 3 * static_cast<size_t>(s.sh_coeffs());
  const float cap = max_log_scale(R);
  for (size_t j = 0; j < order.size(); ++j) {
    const size_t g = order[j];
    for (int a = 0; a < 3; ++a) {
      out.positions[3 * j + a] = s.positions[3 * g + a];
      out.log_scales[3 * j + a] = std::min(s.log_scales[3 * g + a], cap);
    }
    for (int a = 0; a < 4; ++a) out.rotations[4 * j + a] = s.rotations[4 * g + a];
    out.opacity_logits[j] = s.opacity_logits[g];
    std::copy_n(&s.sh[g * K3], K3, &out.sh[j * K3]);
  }
  return out;
}

}  // namespace exg
