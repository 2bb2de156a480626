// Small deterministic scenes and byte helpers shared by the tests.
#pragma once

#include <cstdint>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "scene/gaussian_scene.h"

namespace exg::test {

// A scene of n Gaussians with every attribute filled from a fixed seed.
inline GaussianScene random_scene(size_t n, int sh_degree, size_t features, uint32_t seed) {
  GaussianScene s;
  s.sh_degree = sh_degree;
  for (size_t f = 0; f < features; ++f) s.feature_names.push_back("f_feat_" + std::to_string(f));
  s.source_axes = s.axes = AxisConvention::rdf;
  s.resize(n);
  std::mt19937 rng(seed);
  auto u = [&](float lo, float hi) { return lo + (hi - lo) * static_cast<float>(rng() % 1000003) / 1000003.0f; };
  for (float& v : s.positions) v = u(-1, 1);
  for (float& v : s.log_scales) v = u(-6, -2);
  for (float& v : s.rotations) v = u(-1, 1);
  for (float& v : s.opacity_logits) v = u(-4, 4);
  for (float& v : s.sh) v = u(-1, 1);
  for (float& v : s.features) v = u(-1, 1);
  return s;
}

inline std::vector<uint8_t> bytes_of(const std::string& s) { return std::vector<uint8_t>(s.begin(), s.end()); }

inline void append_floats(std::vector<uint8_t>& out, std::initializer_list<float> values) {
  const size_t at = out.size();
  out.resize(at + 4 * values.size());
  std::memcpy(out.data() + at, values.begin(), 4 * values.size());
}

inline bool bit_equal(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0);
}

}  // namespace exg::test
