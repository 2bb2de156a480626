#include "train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/random.h"
#include "generate/gca/state.h"
#include "train/checkpoint.h"
#include "train/dropout.h"
#include "train/unet_backward.h"

namespace exg::gca {
namespace {

uint64_t mix(uint64_t x) { return splitmix64(x); }

// The exemplar's fine voxels with a dense index for membership and features.
struct Exemplar {
  uint32_t R = 0, ratio = 4;
  std::vector<int32_t> index;  // R^3, voxel or -1
  const VoxelSet* set = nullptr;
  int32_t at(const Cell& c) const {
    for (int a = 0; a < 3; ++a)
      if (c[a] < 0 || c[a] >= static_cast<int32_t>(R)) return -1;
    return index[static_cast<size_t>(c[0]) + R * (static_cast<size_t>(c[1]) + R * static_cast<size_t>(c[2]))];
  }
};

struct TrainState {
  SampleState s;
  uint32_t t = 0;
  Cell crop_lo{}, crop_hi{};  // the supervised box [lo, hi)
  std::vector<Cell> truth;    // exemplar voxels in the supervised box
};

// Deterministic stream of random numbers for the trainer's own choices.
struct Rng {
  uint64_t state;
  uint64_t next() { return mix(state++); }
  uint32_t below(uint32_t n) { return static_cast<uint32_t>(next() % n); }
  float unit() { return static_cast<float>(next() >> 40) / 16777216.0f; }
};

bool inside(const Cell& c, const Cell& lo, const Cell& hi) {
  for (int a = 0; a < 3; ++a)
    if (c[a] < lo[a] || c[a] >= hi[a]) return false;
  return true;
}

// A fresh state: a random crop with enough voxels, its coarse conditioning as the
// initial state (features ~ N(0,1)), conditioning dropped with probability p.
Status new_state(const Exemplar& ex, const TrainOptions& o, Rng& rng, TrainState& out) {
  const uint32_t R = ex.R;
  for (int attempt = 0; attempt < 2000; ++attempt) {
    TrainState st;
    const uint32_t side = std::min(R, o.crop_min + rng.below(o.crop_max - o.crop_min + 1));
    for (int a = 0; a < 3; ++a) {
      st.crop_lo[a] = static_cast<int32_t>(rng.below(R - side + 1));
      st.crop_hi[a] = st.crop_lo[a] + static_cast<int32_t>(side);
    }
    for (uint32_t k : ex.set->keys) {
      uint32_t c[3];
      VoxelSet::coords_of(k, R, c);
      const Cell cell{static_cast<int32_t>(c[0]), static_cast<int32_t>(c[1]), static_cast<int32_t>(c[2])};
      if (inside(cell, st.crop_lo, st.crop_hi)) st.truth.push_back(cell);
    }
    if (st.truth.size() < o.crop_min_voxels) continue;
    const int32_t ratio = static_cast<int32_t>(ex.ratio), pad = static_cast<int32_t>(o.context);
    for (int a = 0; a < 3; ++a) {
      st.s.lo[a] = st.crop_lo[a] - pad;
      st.s.hi[a] = st.crop_hi[a] + pad;
    }
    std::vector<Cell> cond;
    for (const Cell& c : st.truth) cond.push_back({c[0] / ratio * ratio, c[1] / ratio * ratio, c[2] / ratio * ratio});
    std::sort(cond.begin(), cond.end());
    cond.erase(std::unique(cond.begin(), cond.end()), cond.end());
    st.s.voxels = cond;
    const uint64_t salt = rng.next();
    for (const Cell& c : cond)
      for (uint64_t ch = 0; ch < 8; ++ch) st.s.features.push_back(random_normal(salt, 0, cell_key(c), ch));
    if (rng.unit() >= o.conditioning_dropout) st.s.conditioning = cond;
    out = std::move(st);
    return Status();
  }
  return Status(StatusCode::invalid_argument, "could not find a crop of side " + std::to_string(o.crop_min) + "-" +
                                                  std::to_string(o.crop_max) + " holding at least " +
                                                  std::to_string(o.crop_min_voxels) + " voxels in 2000 tries");
}

// One sample's candidates over a dense box (their bounding box): O(1) lookups
// for the nearest-candidate search, which probes many cells per truth voxel.
class CandidateGrid {
 public:
  void build(const std::vector<Coord>& cand, size_t begin, size_t end) {
    empty_ = begin == end;
    if (empty_) return;
    for (int a = 0; a < 3; ++a) lo_[a] = INT32_MAX, hi_[a] = INT32_MIN;
    for (size_t i = begin; i < end; ++i) {
      const int32_t v[3] = {cand[i].x, cand[i].y, cand[i].z};
      for (int a = 0; a < 3; ++a) lo_[a] = std::min(lo_[a], v[a]), hi_[a] = std::max(hi_[a], v[a]);
    }
    for (int a = 0; a < 3; ++a) n_[a] = static_cast<int64_t>(hi_[a]) - lo_[a] + 1;
    cells_.assign(static_cast<size_t>(n_[0] * n_[1] * n_[2]), -1);
    for (size_t i = begin; i < end; ++i) cells_[index(cand[i].x, cand[i].y, cand[i].z)] = static_cast<int32_t>(i);
  }
  int32_t at(int32_t x, int32_t y, int32_t z) const {
    if (x < lo_[0] || y < lo_[1] || z < lo_[2] || x > hi_[0] || y > hi_[1] || z > hi_[2]) return -1;
    return cells_[index(x, y, z)];
  }
  bool empty() const { return empty_; }
  // Whether the cube of half-side r around c covers the whole box (nothing lies beyond it).
  bool covered(const Cell& c, int32_t r) const {
    for (int a = 0; a < 3; ++a)
      if (c[a] - r > lo_[a] || c[a] + r < hi_[a]) return false;
    return true;
  }

 private:
  size_t index(int32_t x, int32_t y, int32_t z) const {
    return static_cast<size_t>(((static_cast<int64_t>(z) - lo_[2]) * n_[1] + (y - lo_[1])) * n_[0] + (x - lo_[0]));
  }
  int32_t lo_[3] = {0, 0, 0}, hi_[3] = {0, 0, 0};
  int64_t n_[3] = {0, 0, 0};
  std::vector<int32_t> cells_;
  bool empty_ = true;
};

// Index of the candidate nearest (Euclidean) to `c`, ties to the lower index, or
// -1: shells of growing Chebyshev radius, visiting only each shell's surface.
int32_t nearest_candidate(const CandidateGrid& grid, const Cell& c, int32_t max_radius) {
  if (grid.empty()) return -1;
  int32_t best = -1;
  int64_t best_d2 = INT64_MAX;
  auto consider = [&](int32_t dx, int32_t dy, int32_t dz) {
    const int32_t i = grid.at(c[0] + dx, c[1] + dy, c[2] + dz);
    if (i < 0) return;
    const int64_t d2 = static_cast<int64_t>(dx) * dx + static_cast<int64_t>(dy) * dy + static_cast<int64_t>(dz) * dz;
    if (d2 < best_d2 || (d2 == best_d2 && i < best)) best_d2 = d2, best = i;
  };
  for (int32_t r = 0; r <= max_radius; ++r) {
    if (best >= 0 && static_cast<int64_t>(r) * r > best_d2) break;  // farther shells cannot win
    for (int32_t dz = -r; dz <= r; ++dz)
      for (int32_t dy = -r; dy <= r; ++dy) {
        if (std::abs(dz) == r || std::abs(dy) == r) {
          for (int32_t dx = -r; dx <= r; ++dx) consider(dx, dy, dz);
        } else {
          consider(-r, dy, dz);
          if (r > 0) consider(r, dy, dz);
        }
      }
    if (best < 0 && grid.covered(c, r)) break;  // every candidate was within this cube
  }
  return best;
}

struct BatchLoss {
  double kl = 0, feature = 0;
};

// Loss and its gradient for the batch; also samples every state's successor.
// Samples are independent (candidates are sorted by sample), so each is one task
// and the loss sums are combined in sample order: thread-count independent.
BatchLoss loss_and_next(const Exemplar& ex, const TrainOptions& o, const NetworkInput& in, Tape& tape,
                        std::vector<TrainState*>& batch, uint64_t iteration, bool advance = true,
                        const Parallel& par = Parallel{}) {
  // Every gradient row is written below (zero outside the crops): no clearing.
  Buffer& out = tape.buffers[static_cast<size_t>(tape.output)];
  out.grad.resize(out.data.size());
  const size_t n = in.candidates.size(), B = batch.size();
  std::vector<size_t> begin(B + 1, n);
  for (size_t i = n; i-- > 0;) begin[static_cast<size_t>(in.candidates[i].b)] = i;
  for (size_t b = B; b-- > 0;) begin[b] = std::min(begin[b], begin[b + 1]);
  std::vector<double> kl(B, 0.0), feat(B, 0.0);
  std::vector<SampleState> next(B);
  const float inv_batch = 1.0f / static_cast<float>(B);
  par.for_each(static_cast<uint32_t>(B), [&](uint32_t b) {
    TrainState& st = *batch[b];
    thread_local CandidateGrid grid;
    thread_local std::vector<float> target_of;  // this sample's candidates
    thread_local std::vector<int32_t> truth_of;  // the exemplar voxel a targeted candidate stands for
    grid.build(in.candidates.coords(), begin[b], begin[b + 1]);
    target_of.assign(begin[b + 1] - begin[b], 0.0f);
    truth_of.assign(begin[b + 1] - begin[b], -1);
    for (const Cell& g : st.truth) {
      const int32_t i = nearest_candidate(grid, g, 64);
      if (i >= 0) {
        target_of[static_cast<size_t>(i) - begin[b]] = 1.0f;
        int32_t& t = truth_of[static_cast<size_t>(i) - begin[b]];
        if (t < 0) t = ex.at(g);
      }
    }
    size_t supervised = 0;
    for (size_t i = begin[b]; i < begin[b + 1]; ++i) {
      const Coord& c = in.candidates[i];
      supervised += inside({c.x, c.y, c.z}, st.crop_lo, st.crop_hi);
    }
    SampleState& ns = next[b];
    ns.conditioning = st.s.conditioning;
    ns.lo = st.s.lo;
    ns.hi = st.s.hi;
    const float alpha = infusion_alpha(st.t), sigma = feature_sigma(st.t);
    const float norm = supervised ? inv_batch / static_cast<float>(supervised) : 0.0f;
    const uint64_t seed = o.seed ^ mix(iteration * 131 + b);
    for (size_t i = begin[b]; i < begin[b + 1]; ++i) {
      const Coord& c = in.candidates[i];
      const Cell cell{c.x, c.y, c.z};
      const float* row = &out.data[i * kOutputChannels];
      float* grad = &out.grad[i * kOutputChannels];
      const float p = 1.0f / (1.0f + std::exp(-row[0]));
      const float q = alpha * target_of[i - begin[b]] + (1.0f - alpha) * p;
      // The feature target: the exemplar voxel at this cell, else the one this
      // candidate stands in for as its nearest candidate (the paper's 0 there
      // trained every growing frontier toward zero features).
      int32_t gt = ex.at(cell);
      if (gt < 0) gt = truth_of[i - begin[b]];
      float mu_q[8];
      for (int k = 0; k < 8; ++k) {
        const float z = gt >= 0 ? ex.set->features[8 * static_cast<size_t>(gt) + static_cast<size_t>(k)] : 0.0f;
        mu_q[k] = (1.0f - alpha) * row[1 + k] + alpha * z;
      }
      if (!inside(cell, st.crop_lo, st.crop_hi)) {
        std::fill(grad, grad + kOutputChannels, 0.0f);
      } else {
        const float pc = std::min(std::max(p, 1e-7f), 1.0f - 1e-7f), qc = std::min(std::max(q, 1e-7f), 1.0f - 1e-7f);
        kl[b] += norm * (q * std::log(qc / pc) + (1 - q) * std::log((1 - qc) / (1 - pc)));
        grad[0] = norm * (p - q);  // d KL(q || p) / d logit with q held fixed
        float sq = 0;
        for (int k = 0; k < 8; ++k) {
          const float d = mu_q[k] - row[1 + k];
          sq += d * d;
          grad[1 + k] = -norm * o.feature_weight * q * d / (sigma * sigma);
        }
        feat[b] += norm * o.feature_weight * q * sq / (2 * sigma * sigma);
      }
      if (!advance) continue;
      // Successor: occupancy ~ Bernoulli(q); features = the network's own mu_p +
      // sigma noise, not the infused mu_q: inference has no infusion, so
      // states carrying truth features taught the network to copy its input
      // features instead of producing them (GCA's features kept no layout).
      const uint64_t key = cell_key(cell);
      if (random_uniform(seed, st.t + 1, key, 0) < q) {
        ns.voxels.push_back(cell);
        for (int k = 0; k < 8; k += 2) {
          float z[2];
          random_normal_pair(seed, st.t + 1, key, 1 + static_cast<uint64_t>(k), z);
          ns.features.push_back(row[1 + k] + sigma * z[0]);
          ns.features.push_back(row[2 + k] + sigma * z[1]);
        }
      }
    }
  });
  BatchLoss loss;
  for (size_t b = 0; b < B; ++b) loss.kl += kl[b], loss.feature += feat[b];
  if (advance)
    for (size_t b = 0; b < B; ++b) {
      batch[b]->s = std::move(next[b]);
      batch[b]->t++;
    }
  return loss;
}

double clip_gradient(std::vector<float>& g, float max_norm) {
  double sq = 0;
  for (float v : g) sq += static_cast<double>(v) * v;
  const double norm = std::sqrt(sq);
  if (norm > max_norm && std::isfinite(norm)) {
    const float s = static_cast<float>(max_norm / norm);
    for (float& v : g) v *= s;
  }
  return norm;
}

void adamw_step(Weights& w, const std::vector<float>& g, AdamState& adam, const TrainOptions& o) {
  constexpr float b1 = 0.9f, b2 = 0.999f, eps = 1e-8f;
  adam.step++;
  const float c1 = 1.0f - std::pow(b1, static_cast<float>(adam.step));
  const float c2 = 1.0f - std::pow(b2, static_cast<float>(adam.step));
  for (size_t i = 0; i < w.data.size(); ++i) {
    adam.m[i] = b1 * adam.m[i] + (1 - b1) * g[i];
    adam.v[i] = b2 * adam.v[i] + (1 - b2) * g[i] * g[i];
    const float mh = adam.m[i] / c1, vh = adam.v[i] / c2;
    w.data[i] -= o.learning_rate * (mh / (std::sqrt(vh) + eps) + o.weight_decay * w.data[i]);
  }
}

// Loss on fixed validation states (no dropout, no rollout): comparable across
// iterations, unlike the training loss, whose state mix shifts as the buffer fills.
double validation_loss(const Exemplar& ex, const TrainOptions& o, const Weights& w, std::vector<TrainState>& states,
                       const Parallel& par) {
  std::vector<TrainState*> batch;
  std::vector<const SampleState*> inputs;
  for (TrainState& st : states) batch.push_back(&st), inputs.push_back(&st.s);
  NetworkInput in;
  build_network_input(inputs, in);
  Tape tape;
  if (!forward(w, in, ForwardOptions(), par, tape).ok()) return NAN;
  const BatchLoss l = loss_and_next(ex, o, in, tape, batch, 0, false, par);
  return l.kl + l.feature;
}

}  // namespace

Status check_trainable(const VoxelSet& fine, const TrainOptions& o) {
  if (fine.keys.size() < o.crop_min_voxels)
    return Status(StatusCode::invalid_argument,
                  "the exemplar has " + std::to_string(fine.keys.size()) + " fine voxels; training crops need at least " +
                      std::to_string(o.crop_min_voxels) + " (choose a larger region or a finer grid)");
  if (fine.features.size() != 8 * fine.keys.size())
    return Status(StatusCode::invalid_argument, "the exemplar's fine voxels have no features");
  if (o.crop_min == 0 || o.crop_max < o.crop_min || o.batch == 0 || o.steps == 0 || o.buffer < o.batch)
    return Status(StatusCode::invalid_argument, "bad training options (crop sizes, batch, steps or buffer)");
  return Status();
}

Status train(const VoxelSet& fine, uint32_t coarse_resolution, const TrainOptions& o, const Parallel& par,
             Weights& w, TrainReport& report, const std::function<void(const TrainProgress&)>& progress) {
  report = TrainReport();
  EXG_RETURN_IF_ERROR(check_trainable(fine, o));
  EXG_RETURN_IF_ERROR(w.config.validate());
  if (coarse_resolution == 0 || fine.resolution % coarse_resolution != 0)
    return Status(StatusCode::invalid_argument, "coarse resolution must divide the fine resolution");
  Exemplar ex;
  ex.R = fine.resolution;
  ex.ratio = fine.resolution / coarse_resolution;
  ex.set = &fine;
  ex.index.assign(static_cast<size_t>(ex.R) * ex.R * ex.R, -1);
  for (size_t v = 0; v < fine.keys.size(); ++v) ex.index[fine.keys[v]] = static_cast<int32_t>(v);

  AdamState adam;
  adam.m.assign(w.data.size(), 0.0f);
  adam.v.assign(w.data.size(), 0.0f);
  uint32_t start = 0;
  if (o.resume && !o.checkpoint_path.empty() && checkpoint_exists(o.checkpoint_path)) {
    EXG_RETURN_IF_ERROR(load_checkpoint(o.checkpoint_path, w, adam, start));
  }
  FILE* log = nullptr;
  if (!o.loss_log_path.empty()) {
    log = std::fopen(o.loss_log_path.c_str(), start > 0 ? "a" : "w");
    if (!log) return Status(StatusCode::io_error, o.loss_log_path + ": cannot open the loss log");
    if (start == 0) std::fprintf(log, "iteration,kl,feature,total,grad_norm,iter_per_s\n");
  }
  Rng rng{mix(o.seed) ^ start};
  std::vector<TrainState> buffer(o.buffer);
  for (TrainState& st : buffer) {
    const Status s = new_state(ex, o, rng, st);
    if (!s.ok()) {
      if (log) std::fclose(log);
      return s;
    }
  }
  // Validation: fresh crops at every rollout step t, from their own random stream.
  std::vector<TrainState> validation;
  {
    Rng vrng{mix(o.seed ^ 0x7A11DA7Eull)};
    for (uint32_t k = 0; k < std::min<uint32_t>(8, o.buffer); ++k) {
      TrainState st;
      EXG_RETURN_IF_ERROR(new_state(ex, o, vrng, st));
      st.t = k % o.steps;
      validation.push_back(std::move(st));
    }
  }
  report.validation_before = validation_loss(ex, o, w, validation, par);
  std::vector<float> grad(w.data.size());
  NetworkInput in;
  Tape tape;  // reused across iterations: its buffers stay allocated
  const auto t0 = std::chrono::steady_clock::now();
  Status result;
  for (uint32_t it = start; it < o.iterations; ++it) {
    if (o.stop && o.stop->load()) {
      report.interrupted = true;
      if (!o.checkpoint_path.empty()) result = save_checkpoint(o.checkpoint_path, w, adam, it);
      break;
    }
    // Pop up to `batch` states (distinct, at most max_batch_voxels voxels).
    std::vector<TrainState*> batch;
    std::vector<const SampleState*> inputs;
    size_t voxels = 0;
    for (uint32_t tries = 0; batch.size() < o.batch && tries < 4 * o.batch; ++tries) {
      TrainState* st = &buffer[rng.below(o.buffer)];
      if (std::find(batch.begin(), batch.end(), st) != batch.end()) continue;
      if (!batch.empty() && voxels + st->s.voxels.size() > o.max_batch_voxels) break;
      voxels += st->s.voxels.size();
      batch.push_back(st);
      inputs.push_back(&st->s);
    }
    auto tp = std::chrono::steady_clock::now();
    auto lap = [&tp](double& acc) {
      const auto now = std::chrono::steady_clock::now();
      acc += std::chrono::duration<double, std::milli>(now - tp).count();
      tp = now;
    };
    build_network_input(inputs, in, par);
    lap(report.input_ms);
    ForwardOptions fo;
    fo.dropout = dropout_forward;
    fo.dropout_seed = mix(o.seed ^ (0xD0D0ull + it));
    EXG_RETURN_IF_ERROR(forward(w, in, fo, par, tape));
    lap(report.forward_ms);
    const BatchLoss loss = loss_and_next(ex, o, in, tape, batch, it, true, par);
    lap(report.loss_ms);
    std::fill(grad.begin(), grad.end(), 0.0f);
    attach_head_transpose(in, tape, par);
    backward(w, tape, grad, par);
    lap(report.backward_ms);
    const double gnorm = clip_gradient(grad, o.clip_norm);
    if (!std::isfinite(loss.kl) || !std::isfinite(loss.feature) || !std::isfinite(gnorm)) {
      result = Status(StatusCode::internal, "training diverged at iteration " + std::to_string(it) +
                                                " (loss or gradient is not finite); the last good checkpoint is kept");
      break;
    }
    adamw_step(w, grad, adam, o);
    lap(report.optimizer_ms);
    // Finished or emptied states are replaced by fresh crops.
    for (TrainState* st : batch)
      if (st->t >= o.steps || st->s.voxels.empty()) {
        const Status s = new_state(ex, o, rng, *st);
        if (!s.ok()) return s;
      }
    report.kl.push_back(static_cast<float>(loss.kl));
    report.feature.push_back(static_cast<float>(loss.feature));
    report.iterations_done = it + 1 - start;
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = report.iterations_done / std::max(secs, 1e-9);
    if (log) std::fprintf(log, "%u,%.6g,%.6g,%.6g,%.6g,%.3f\n", it + 1, loss.kl, loss.feature, loss.kl + loss.feature, gnorm, rate);
    if (progress) progress({it + 1, o.iterations, loss.kl, loss.feature, gnorm, rate, (o.iterations - it - 1) / rate});
    if (!o.checkpoint_path.empty() && (it + 1) % o.checkpoint_every == 0) {
      result = save_checkpoint(o.checkpoint_path, w, adam, it + 1);
      if (!result.ok()) break;
    }
  }
  if (log) std::fclose(log);
  report.validation_after = validation_loss(ex, o, w, validation, par);
  if (report.iterations_done > 0)
    for (double* v : {&report.input_ms, &report.forward_ms, &report.loss_ms, &report.backward_ms, &report.optimizer_ms})
      *v /= report.iterations_done;
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const size_t n = report.kl.size();
  if (n > 0) {
    const size_t k = std::max<size_t>(1, n / 20);
    for (size_t i = 0; i < k; ++i) {
      report.first_loss += (report.kl[i] + report.feature[i]) / static_cast<double>(k);
      report.last_loss += (report.kl[n - 1 - i] + report.feature[n - 1 - i]) / static_cast<double>(k);
    }
  }
  return result;
}

}  // namespace exg::gca
