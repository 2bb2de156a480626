#include "generate/gca/generate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "generate/gca/state.h"

namespace exg::gca {

Status generate(const Weights& w, const VoxelSet& cond, uint32_t R, const GenerateParams& p, const Parallel& par,
                VoxelSet& out, GenerateStats* stats, GenerateWorkspace* workspace) {
  out = VoxelSet();
  out.resolution = R;
  const auto t0 = std::chrono::steady_clock::now();
  if (cond.resolution == 0 || R % cond.resolution != 0 || R / cond.resolution < 1)
    return Status(StatusCode::invalid_argument, "conditioning resolution " + std::to_string(cond.resolution) +
                                                    " does not divide the fine resolution " + std::to_string(R));
  if (cond.keys.empty()) return Status(StatusCode::invalid_argument, "the conditioning holds no coarse cell");
  const int32_t ratio = static_cast<int32_t>(R / cond.resolution);
  SampleState s;
  s.hi = {static_cast<int32_t>(R), static_cast<int32_t>(R), static_cast<int32_t>(R)};
  for (uint32_t k : cond.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, cond.resolution, c);
    s.conditioning.push_back({static_cast<int32_t>(c[0]) * ratio, static_cast<int32_t>(c[1]) * ratio,
                              static_cast<int32_t>(c[2]) * ratio});
  }
  std::sort(s.conditioning.begin(), s.conditioning.end());
  s.voxels = s.conditioning;
  s.features.resize(8 * s.voxels.size());
  for (size_t v = 0; v < s.voxels.size(); ++v)
    for (uint64_t ch = 0; ch < 8; ++ch) s.features[8 * v + ch] = random_normal(p.seed, 0, cell_key(s.voxels[v]), ch);

  const uint32_t steps = p.stochastic_steps + p.mode_steps;
  GenerateWorkspace local;
  GenerateWorkspace& ws = workspace ? *workspace : local;  // reused across steps
  NetworkInput& input = ws.input;
  Tape& tape = ws.tape;
  for (uint32_t step = 0; step < steps && !s.voxels.empty(); ++step) {
    build_network_input({&s}, input);
    EXG_RETURN_IF_ERROR(forward(w, input, ForwardOptions(), par, tape));
    const Buffer& o = tape.buffers[static_cast<size_t>(tape.output)];
    const bool mode = step >= p.stochastic_steps;
    const float sigma = feature_sigma(step);
    SampleState next;
    next.conditioning = s.conditioning;
    next.lo = s.lo;
    next.hi = s.hi;
    for (size_t i = 0; i < input.candidates.size(); ++i) {
      const Coord& c = input.candidates[i];
      const Cell cell{c.x, c.y, c.z};
      const float* row = &o.data[i * kOutputChannels];
      const float prob = 1.0f / (1.0f + std::exp(-row[0]));
      const uint64_t key = cell_key(cell);
      const bool occupied = mode ? prob > 0.5f : random_uniform(p.seed, 1 + step, key, 0) < prob;
      if (!occupied) continue;
      next.voxels.push_back(cell);
      for (uint64_t ch = 0; ch < 8; ++ch)
        next.features.push_back(row[1 + ch] + (mode ? 0.0f : sigma * random_normal(p.seed, 1 + step, key, 1 + ch)));
    }
    if (next.voxels.size() > p.max_voxels)
      return Status(StatusCode::out_of_memory, "generation grew beyond " + std::to_string(p.max_voxels) + " voxels");
    s = std::move(next);
    if (stats) stats->voxels_per_step.push_back(static_cast<uint32_t>(s.voxels.size()));
  }
  std::vector<std::pair<uint32_t, size_t>> order;
  for (size_t v = 0; v < s.voxels.size(); ++v) {
    const Cell& c = s.voxels[v];
    order.push_back({VoxelSet::key_of(static_cast<uint32_t>(c[0]), static_cast<uint32_t>(c[1]),
                                      static_cast<uint32_t>(c[2]), R),
                     v});
  }
  std::sort(order.begin(), order.end());
  for (const auto& [key, v] : order) {
    out.keys.push_back(key);
    // Exemplar features have unit-length halves; give generated ones the same form
    // so they compare by direction (patch distances use dot products).
    float f[8];
    std::copy_n(&s.features[8 * v], 8, f);
    for (int h = 0; h < 2; ++h) {
      float* x = f + 4 * h;
      const float n = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]);
      for (int k = 0; k < 4; ++k) x[k] = n > 1e-12f ? x[k] / n : 0.0f;
    }
    out.features.insert(out.features.end(), f, f + 8);
  }
  if (stats) stats->ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return Status();
}

}  // namespace exg::gca
