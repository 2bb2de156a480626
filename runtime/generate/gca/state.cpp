#include "generate/gca/state.h"

#include "core/random.h"

#include <algorithm>
#include <cmath>

namespace exg::gca {
namespace {

uint64_t mix(uint64_t x) { return splitmix64(x); }

uint64_t hash4(uint64_t a, uint64_t b, uint64_t c, uint64_t d) { return mix(mix(mix(mix(a) ^ b) ^ c) ^ d); }

float to_unit(uint64_t r) { return static_cast<float>(r >> 40) * (1.0f / 16777216.0f); }

}  // namespace

float infusion_alpha(uint32_t t) { return std::min(0.1f + 0.15f * static_cast<float>(t), 1.0f); }
float feature_sigma(uint32_t t) { return std::pow(10.0f, -1.0f - 0.01f * static_cast<float>(t)); }

uint64_t cell_key(const Cell& c) {
  return (static_cast<uint64_t>(static_cast<uint32_t>(c[0])) << 42) ^
         (static_cast<uint64_t>(static_cast<uint32_t>(c[1])) << 21) ^ static_cast<uint64_t>(static_cast<uint32_t>(c[2]));
}

float random_uniform(uint64_t seed, uint64_t step, uint64_t key, uint64_t channel) {
  return to_unit(hash4(seed, step, key, channel));
}

float random_normal(uint64_t seed, uint64_t step, uint64_t key, uint64_t channel) {
  const uint64_t r = hash4(seed ^ 0x5bd1e995ull, step, key, channel);
  const float u1 = (static_cast<float>(r >> 40) + 0.5f) * (1.0f / 16777216.0f);          // (0, 1)
  const float u2 = static_cast<float>((r >> 16) & 0xFFFFFF) * (1.0f / 16777216.0f);       // [0, 1)
  return std::sqrt(-2.0f * std::log(u1)) * std::cos(6.28318530717958647f * u2);
}

void random_normal_pair(uint64_t seed, uint64_t step, uint64_t key, uint64_t channel, float out[2]) {
  const uint64_t r = hash4(seed ^ 0x5bd1e995ull, step, key, channel);
  const float u1 = (static_cast<float>(r >> 40) + 0.5f) * (1.0f / 16777216.0f);
  const float u2 = static_cast<float>((r >> 16) & 0xFFFFFF) * (1.0f / 16777216.0f);
  const float radius = std::sqrt(-2.0f * std::log(u1)), angle = 6.28318530717958647f * u2;
  out[0] = radius * std::cos(angle);
  out[1] = radius * std::sin(angle);
}

void build_network_input(const std::vector<const SampleState*>& states, NetworkInput& out, const Parallel& par) {
  std::vector<Coord> all, voxels;
  for (size_t b = 0; b < states.size(); ++b) {
    const SampleState& s = *states[b];
    const int32_t bi = static_cast<int32_t>(b);
    for (const Cell& c : s.voxels) voxels.push_back({bi, c[0], c[1], c[2]});
    for (const Cell& c : s.conditioning) all.push_back({bi, c[0], c[1], c[2]});
  }
  all.insert(all.end(), voxels.begin(), voxels.end());
  out.samples = static_cast<uint32_t>(std::max<size_t>(1, states.size()));
  out.coords.assign(std::move(all));
  // N(s): the state dilated by the L1 ball, kept inside each sample's bounds.
  // Both sets are only iterated (the head's map looks up the network's rows).
  CoordSet state, dilated;
  state.assign(std::move(voxels), CoordIndex::sorted_only);
  dilate_coords(state, offsets_l1_ball2(), dilated, par, CoordIndex::sorted_only);
  std::vector<Coord> cand;
  cand.reserve(dilated.size());
  for (const Coord& c : dilated.coords()) {
    const SampleState& s = *states[static_cast<size_t>(c.b)];
    if (c.x >= s.lo[0] && c.x < s.hi[0] && c.y >= s.lo[1] && c.y < s.hi[1] && c.z >= s.lo[2] && c.z < s.hi[2])
      cand.push_back(c);
  }
  out.candidates.assign(std::move(cand), CoordIndex::sorted_only);
  out.features.assign(out.coords.size() * kInputChannels, 0.0f);
  for (size_t b = 0; b < states.size(); ++b) {
    const SampleState& s = *states[b];
    const int32_t bi = static_cast<int32_t>(b);
    for (size_t v = 0; v < s.voxels.size(); ++v) {
      const int32_t i = out.coords.find({bi, s.voxels[v][0], s.voxels[v][1], s.voxels[v][2]});
      float* f = &out.features[static_cast<size_t>(i) * kInputChannels];
      f[0] = 1.0f;
      for (int k = 0; k < 8; ++k) f[1 + k] = s.features[8 * v + static_cast<size_t>(k)];
    }
    for (const Cell& c : s.conditioning) {
      const int32_t i = out.coords.find({bi, c[0], c[1], c[2]});
      out.features[static_cast<size_t>(i) * kInputChannels + 9] = 1.0f;
    }
  }
}

}  // namespace exg::gca
