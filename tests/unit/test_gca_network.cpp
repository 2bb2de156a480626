#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "generate/gca/generate.h"
#include "generate/gca/state.h"
#include "generate/gca/unet.h"
#include "train/checkpoint.h"
#include "train/trainer.h"
#include "train/unet_backward.h"
#include "util/thread_pool.h"
#include "voxelize/features.h"
#include "train/weight_init.h"

using namespace exg;
using namespace exg::gca;

namespace {

UNetConfig tiny_config() {
  UNetConfig c;
  c.width = 4;
  c.levels = 2;
  c.blocks = 1;
  c.groups = 2;
  c.dropout = 0.0f;
  return c;
}

// Two floors and a wall in a 32^3 grid, features varying with position: a small
// exemplar whose fine structure is predictable from the coarse conditioning.
VoxelSet floors_exemplar() {
  VoxelSet v;
  v.resolution = 32;
  for (uint32_t z = 0; z < 32; ++z)
    for (uint32_t y = 0; y < 32; ++y)
      for (uint32_t x = 0; x < 32; ++x) {
        const float dx = static_cast<float>(x) - 15.5f, dy = static_cast<float>(y) - 15.5f, dz = static_cast<float>(z) - 15.5f;
        if (!(y == 6 || y == 22 || (x == 13 && y > 6 && y < 22))) continue;
        v.keys.push_back(VoxelSet::key_of(x, y, z, 32));
        float f[8] = {dy / 10, 1, 0.2f, 0, dx / 10, dz / 10, 0.5f, 0.1f};
        normalize_halves(f);
        v.features.insert(v.features.end(), f, f + 8);
      }
  return v;
}

SampleState random_state(uint32_t seed) {
  SampleState s;
  s.lo = {0, 0, 0};
  s.hi = {12, 12, 12};
  for (int32_t z = 2; z < 10; ++z)
    for (int32_t y = 2; y < 10; ++y)
      for (int32_t x = 2; x < 10; ++x)
        if (random_uniform(seed, 0, cell_key({x, y, z}), 0) < 0.15f) s.voxels.push_back({x, y, z});
  std::sort(s.voxels.begin(), s.voxels.end());
  for (size_t v = 0; v < s.voxels.size(); ++v)
    for (uint64_t k = 0; k < 8; ++k) s.features.push_back(random_normal(seed, 1, v, k));
  for (size_t v = 0; v < s.voxels.size(); v += 3) s.conditioning.push_back(s.voxels[v]);
  return s;
}

double loss_of(const Weights& w, const NetworkInput& in, const std::vector<float>& r) {
  Tape t;
  REQUIRE(forward(w, in, ForwardOptions(), Parallel{}, t).ok());
  const Buffer& o = t.buffers[static_cast<size_t>(t.output)];
  double l = 0;
  for (size_t i = 0; i < o.data.size(); ++i) l += static_cast<double>(o.data[i]) * r[i];
  return l;
}

}  // namespace

TEST_CASE("gca network: whole U-Net gradient matches finite differences") {
 for (int variant = 0; variant < 4; ++variant) {
  UNetConfig cfg = tiny_config();
  cfg.levels = variant < 2 ? 1 : 2;
  cfg.blocks = variant % 2;
  CAPTURE(variant);
  Weights w = declare_weights(cfg);
  initialize_weights(w, 7);
  // Non-zero everywhere (the residual's conv2 starts at zero, which would hide its gradient path).
  for (size_t i = 0; i < w.data.size(); ++i) w.data[i] += 0.05f * random_normal(3, 0, i, 0);
  const SampleState a = random_state(1), b = random_state(2);
  NetworkInput in;
  build_network_input({&a, &b}, in);
  REQUIRE(in.candidates.size() > 0);
  // Continuous inputs: with the real 0/1 channels many rows share exact
  // pre-activations, their ReLU kinks line up, and finite differences stop
  // converging (the backward pass is exact either way).
  for (size_t i = 0; i < in.features.size(); ++i) in.features[i] = random_normal(21, 0, i, 0);
  Tape t;
  REQUIRE(forward(w, in, ForwardOptions(), Parallel{}, t).ok());
  Buffer& o = t.buffers[static_cast<size_t>(t.output)];
  // A loss on a few random outputs: each ReLU kink a perturbation crosses then
  // moves the loss only when it feeds one of them, so central differences stay
  // accurate (a dense random loss makes every crossing visible).
  std::vector<float> r(o.data.size(), 0.0f);
  for (uint64_t k = 0; k < 24; ++k)
    r[static_cast<size_t>(random_uniform(5, 1, k, 0) * static_cast<float>(r.size()))] = random_normal(5, 0, k, 0);
  o.grad = r;
  std::vector<float> grad(w.data.size(), 0.0f);
  backward(w, t, grad, Parallel{});
  // The trainer's route (the head map's transpose attached by a reverse
  // lookup) gives the same gradient bit for bit.
  {
    Tape t2;
    REQUIRE(forward(w, in, ForwardOptions(), Parallel{}, t2).ok());
    t2.buffers[static_cast<size_t>(t2.output)].grad = r;
    attach_head_transpose(in, t2, Parallel{});
    const KernelMap& head = t2.maps.back();
    CHECK(head.transpose_idx.size() == size_t{head.in_count} * head.kernel);
    std::vector<float> grad2(w.data.size(), 0.0f);
    backward(w, t2, grad2, Parallel{});
    CHECK(std::memcmp(grad.data(), grad2.data(), grad.size() * sizeof(float)) == 0);
  }
  // Check a spread of parameters from every tensor.
  int checked = 0, bad = 0;
  for (const TensorInfo& info : w.tensors) {
    for (size_t j = 0; j < info.size; j += std::max<size_t>(1, info.size / 3)) {
      const size_t i = info.offset + j;
      // Best of three step sizes: a ReLU kink inside the interval spoils a central
      // difference, rarely all three (a wiring error spoils every one).
      double err = 1e30, fd = 0;
      for (float h : {1e-3f, 4e-4f, 1.6e-4f}) {
        const float keep = w.data[i];
        w.data[i] = keep + h;
        const double lp = loss_of(w, in, r);
        w.data[i] = keep - h;
        const double lm = loss_of(w, in, r);
        w.data[i] = keep;
        const double d = (lp - lm) / (2.0 * static_cast<double>(h));
        const double e = std::fabs(d - grad[i]) / std::max(0.05, std::fabs(d) + std::fabs(grad[i]));
        if (e < err) err = e, fd = d;
      }
      ++checked;
      if (err > 3e-2) {
        ++bad;
        MESSAGE(info.name << "[" << j << "]: finite difference " << fd << " vs backward " << grad[i]);
      }
    }
  }
  CHECK(checked > 10);
  CHECK(bad == 0);
 }
}

TEST_CASE("gca network: a tiny exemplar trains to a clearly lower loss in seconds") {
  const VoxelSet ex = floors_exemplar();
  REQUIRE(ex.size() > 250);
  TrainOptions o;
  o.iterations = 80;
  o.batch = 8;
  o.buffer = 16;
  o.learning_rate = 3e-3f;
  o.crop_min = 20;
  o.crop_max = 24;
  o.crop_min_voxels = 100;
  UNetConfig c = tiny_config();
  c.width = 16;
  Weights w = declare_weights(c);
  initialize_weights(w, 1);
  ThreadPool pool(2);
  TrainReport report;
  REQUIRE(train(ex, 8, o, pool.parallel(), w, report).ok());
  REQUIRE(report.kl.size() == 80);
  MESSAGE("training loss " << report.first_loss << " -> " << report.last_loss << "; validation "
                            << report.validation_before << " -> " << report.validation_after);
  CHECK(report.validation_after < 0.8 * report.validation_before);
}

TEST_CASE("gca network: too small an exemplar is refused before training") {
  VoxelSet ex;
  ex.resolution = 32;
  for (uint32_t i = 0; i < 100; ++i) ex.keys.push_back(i);
  ex.features.assign(800, 0.5f);
  Weights w = declare_weights(tiny_config());
  TrainReport report;
  const Status st = train(ex, 8, TrainOptions(), Parallel{}, w, report);
  CHECK(!st.ok());
  CHECK(st.message().find("100 fine voxels") != std::string::npos);
}

TEST_CASE("gca network: generation is identical with 1 and 2 threads and depends on the seed") {
  UNetConfig c = tiny_config();
  Weights w = declare_weights(c);
  initialize_weights(w, 3);
  if (const TensorInfo* b = w.find("head.out.b")) w.data[b->offset] = 0.3f;  // keep the state alive
  VoxelSet cond;
  cond.resolution = 8;
  for (uint32_t k : {VoxelSet::key_of(2, 2, 2, 8), VoxelSet::key_of(3, 2, 2, 8), VoxelSet::key_of(3, 3, 2, 8)})
    cond.keys.push_back(k);
  std::sort(cond.keys.begin(), cond.keys.end());
  GenerateParams p;
  p.seed = 11;
  VoxelSet a, b, c2;
  REQUIRE(generate(w, cond, 32, p, Parallel{}, a).ok());
  ThreadPool pool(2);
  REQUIRE(generate(w, cond, 32, p, pool.parallel(), b).ok());
  CHECK(a.keys == b.keys);
  CHECK(a.features == b.features);
  CHECK(a.size() > 0);
  p.seed = 12;
  REQUIRE(generate(w, cond, 32, p, pool.parallel(), c2).ok());
  CHECK(c2.keys != a.keys);
  VoxelSet bad;
  bad.resolution = 5;
  CHECK(!generate(w, bad, 32, p, Parallel{}, a).ok());
}

TEST_CASE("gca network: checkpoints round trip and refuse another network") {
  Weights w = declare_weights(tiny_config());
  initialize_weights(w, 9);
  AdamState adam;
  adam.step = 17;
  adam.m.assign(w.data.size(), 0.25f);
  adam.v.assign(w.data.size(), 0.5f);
  const std::string path = "/tmp/exg_test_gca.ckpt";
  REQUIRE(save_checkpoint(path, w, adam, 42).ok());
  Weights r = declare_weights(tiny_config());
  AdamState ra;
  uint32_t it = 0;
  REQUIRE(load_checkpoint(path, r, ra, it).ok());
  CHECK(it == 42);
  CHECK(ra.step == 17);
  CHECK(r.data == w.data);
  UNetConfig other = tiny_config();
  other.width = 8;
  Weights o = declare_weights(other);
  CHECK(!load_checkpoint(path, o, ra, it).ok());
  std::remove(path.c_str());
}

TEST_CASE("gca network: architecture strings parse and validate") {
  UNetConfig c;
  REQUIRE(UNetConfig::parse(tiny_config().describe(), c).ok());
  CHECK(c.width == 4);
  CHECK(c.groups == 2);
  CHECK(!UNetConfig::parse("other-net width=3", c).ok());
  CHECK(!UNetConfig::parse("gca-unet-v1 width=6 groups=4", c).ok());
  CHECK(!UNetConfig::parse("gca-unet-v1 width=abc", c).ok());
}
