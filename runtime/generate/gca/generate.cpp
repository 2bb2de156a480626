#include "generate/gca/generate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "generate/gca/state.h"

namespace exg::gca {

namespace {

bool zyx_less(const Cell& a, const Cell& b) {
  if (a[2] != b[2]) return a[2] < b[2];
  if (a[1] != b[1]) return a[1] < b[1];
  return a[0] < b[0];
}

size_t cell_index(const Cell& c, uint32_t R) {
  return static_cast<size_t>(c[0]) + R * (static_cast<size_t>(c[1]) + R * static_cast<size_t>(c[2]));
}

// The state with its content inside `region` replaced by `cells`, in the order a
// step leaves the state in ((z, y, x), as the candidates).
void apply_frozen(const std::vector<uint8_t>& region, const StateCells& cells, uint32_t R, SampleState& s) {
  // (cell, features) of both, then one sort: the state's own order differs between the start and the steps.
  std::vector<std::pair<Cell, const float*>> all;
  all.reserve(s.voxels.size() + cells.voxels.size());
  for (size_t i = 0; i < s.voxels.size(); ++i)
    if (!region[cell_index(s.voxels[i], R)]) all.push_back({s.voxels[i], &s.features[8 * i]});
  for (size_t j = 0; j < cells.voxels.size(); ++j) all.push_back({cells.voxels[j], &cells.features[8 * j]});
  std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return zyx_less(a.first, b.first); });
  std::vector<Cell> voxels;
  std::vector<float> features;
  voxels.reserve(all.size());
  features.reserve(8 * all.size());
  for (const auto& [c, fp] : all) {
    voxels.push_back(c);
    features.insert(features.end(), fp, fp + 8);
  }
  s.voxels = std::move(voxels);
  s.features = std::move(features);
}

void record_state(const SampleState& s, uint32_t R, TrajectoryRecorder& rec) {
  std::vector<std::pair<Cell, const float*>> kept;
  for (size_t i = 0; i < s.voxels.size(); ++i)
    if (rec.region[cell_index(s.voxels[i], R)]) kept.push_back({s.voxels[i], &s.features[8 * i]});
  std::sort(kept.begin(), kept.end(), [](const auto& a, const auto& b) { return zyx_less(a.first, b.first); });
  StateCells out;
  for (const auto& [c, fp] : kept) {
    out.voxels.push_back(c);
    out.features.insert(out.features.end(), fp, fp + 8);
  }
  rec.steps.push_back(std::move(out));
}

Status check_frozen(const FrozenTrajectory& f, uint32_t R, uint32_t steps) {
  auto bad = [](const std::string& m) { return Status(StatusCode::invalid_argument, "GCA: frozen trajectory: " + m); };
  const size_t n = static_cast<size_t>(R) * R * R;
  if (f.region.size() != n) return bad("the region mask needs one entry per fine cell");
  if (f.steps.size() != steps + 1) return bad("it needs one state per step and the start (" + std::to_string(steps + 1) + ")");
  for (const StateCells& st : f.steps) {
    if (st.features.size() != 8 * st.voxels.size()) return bad("voxels need 8 features each");
    for (size_t i = 0; i < st.voxels.size(); ++i) {
      const Cell& c = st.voxels[i];
      if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= static_cast<int32_t>(R) || c[1] >= static_cast<int32_t>(R) ||
          c[2] >= static_cast<int32_t>(R))
        return bad("a voxel lies outside the grid");
      if (!f.region[cell_index(c, R)]) return bad("a voxel lies outside the frozen region");
      if (i > 0 && !zyx_less(st.voxels[i - 1], c)) return bad("voxels must be sorted by (z, y, x) and unique");
    }
  }
  return Status();
}

}  // namespace

Status generate(const Weights& w, const VoxelSet& cond, uint32_t R, const GenerateParams& p, const Parallel& par,
                VoxelSet& out, GenerateStats* stats, GenerateWorkspace* workspace) {
  out = VoxelSet();
  out.resolution = R;
  const auto t0 = std::chrono::steady_clock::now();
  if (cond.resolution == 0 || R % cond.resolution != 0 || R / cond.resolution < 1)
    return Status(StatusCode::invalid_argument, "conditioning resolution " + std::to_string(cond.resolution) +
                                                    " does not divide the fine resolution " + std::to_string(R));
  if (cond.keys.empty()) return Status(StatusCode::invalid_argument, "the conditioning holds no coarse cell");
  const uint32_t steps = p.stochastic_steps + p.mode_steps;
  if (p.frozen != nullptr) EXG_RETURN_IF_ERROR(check_frozen(*p.frozen, R, steps));
  if (p.record != nullptr && p.record->region.size() != static_cast<size_t>(R) * R * R)
    return Status(StatusCode::invalid_argument, "GCA: the recorded region needs one entry per fine cell");
  if (p.record != nullptr) p.record->steps.clear();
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
  if (p.frozen != nullptr) apply_frozen(p.frozen->region, p.frozen->steps[0], R, s);
  if (p.record != nullptr) record_state(s, R, *p.record);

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
    if (p.frozen != nullptr) apply_frozen(p.frozen->region, p.frozen->steps[step + 1], R, s);
    if (p.record != nullptr) record_state(s, R, *p.record);
    if (stats) stats->voxels_per_step.push_back(static_cast<uint32_t>(s.voxels.size()));
  }
  if (p.record != nullptr)  // a state that died out stays empty for the steps left
    while (p.record->steps.size() < steps + 1) p.record->steps.push_back(StateCells());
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
