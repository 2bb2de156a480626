// Vulkan splat renderer benchmark at 1280x720 (lavapipe unless VK_DRIVER_FILES
// says otherwise): the plant and two 500k-splat scenes of jittered plant copies
// (on a grid, and stacked in place), every frame re-sorted as when the camera moves. Prints a table of
// medians over the frames: total frame (record + submit + wait), GPU preprocess
// and draw from timestamps, CPU sort. Not part of the test suite.
// cpu_ms is the process's CPU time a frame, all threads (lavapipe's too).
//   build/bin/bench_vulkan [frames=10] [threads=0 (all cores)] [plant: only the plant, all: every scene]
//                          [splats_per_draw=0 (the renderer's default; 4294967295: one draw)]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "io/scene_io.h"
#include "reference/raster/orbit_views.h"
#include "support/vulkan_fixture.h"
#include "util/thread_pool.h"

using namespace exg;

namespace {

// n splats: copies of `base`, with every splat jittered a little so copies do
// not coincide. spread 0: copies stacked on the plant, each shifted by up to a
// tenth of its radius (worst-case overdraw); spread > 0: copies on a grid in the
// ground plane, `spread` plant diameters apart (a level dressed with plants).
GaussianScene replicate(const GaussianScene& base, size_t n, float spread, uint32_t seed) {
  GaussianScene out;
  out.sh_degree = base.sh_degree;
  out.axes = out.source_axes = base.axes;
  out.resize(n);
  const float r = robust_bounds(base).radius();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);  // fine here: timing only, not determinism
  const size_t m = base.size(), k3 = static_cast<size_t>(3 * base.sh_coeffs());
  float shift[3] = {0, 0, 0};
  const size_t copies = (n + m - 1) / m, side = static_cast<size_t>(std::ceil(std::sqrt(static_cast<double>(copies))));
  for (size_t i = 0; i < n; ++i) {
    const size_t j = i % m, copy = i / m;
    if (j == 0 && i > 0 && spread == 0.0f)
      for (float& s : shift) s = 0.1f * r * u(rng);
    if (j == 0 && spread > 0.0f) {
      shift[0] = spread * 2.0f * r * static_cast<float>(copy % side);
      shift[2] = spread * 2.0f * r * static_cast<float>(copy / side);
    }
    for (int c = 0; c < 3; ++c) {
      out.positions[3 * i + c] = base.positions[3 * j + c] + shift[c] + 0.002f * r * u(rng);
      out.log_scales[3 * i + c] = base.log_scales[3 * j + c];
    }
    for (int c = 0; c < 4; ++c) out.rotations[4 * i + c] = base.rotations[4 * j + c];
    out.opacity_logits[i] = base.opacity_logits[j];
    std::copy(&base.sh[j * k3], &base.sh[j * k3] + k3, &out.sh[i * k3]);
  }
  return out;
}

// CPU time of the whole process (lavapipe's threads included), in ms: less
// sensitive than wall time to other work sharing the cores.
double process_cpu_ms() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

bool run(VulkanHeadless& h, const char* name, const GaussianScene& scene, int frames) {
  SplatSetId id = 0;
  Status st = h.renderer().add_set(scene, SplatSetDesc{}, &id);
  if (!st.ok()) {
    std::fprintf(stderr, "%s: %s\n", name, st.message().c_str());
    return false;
  }
  SplatView view;
  view.camera = orbit_view(robust_bounds(scene), scene.axes, 0, 1280, 720);
  std::vector<double> total, pre, sort, draw, cpu;
  HeadlessFrame frame;
  frame.read_back = false;
  HeadlessTimings t;
  for (int f = 0; f <= frames; ++f) {  // frame 0 warms up (buffers, pipelines)
    h.renderer().invalidate_order();
    const double c0 = process_cpu_ms();
    st = h.render(view, frame, nullptr, &t);
    cpu.push_back(process_cpu_ms() - c0);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", name, st.message().c_str());
      return false;
    }
    if (f == 0) continue;
    total.push_back(t.frame_ms);
    pre.push_back(t.preprocess_ms);
    sort.push_back(t.sort_ms);
    draw.push_back(t.draw_ms);
  }
  std::printf("| %-12s | %8zu | %8u | %5u | %9.1f | %13.1f | %7.1f | %7.1f | %7.1f |\n", name, scene.size(),
              t.stats.sorted, t.stats.draw_calls, median(total), median(pre), median(sort), median(draw), median(cpu));
  return h.renderer().remove_set(id).ok();
}

}  // namespace

int main(int argc, char** argv) {
  const int frames = argc > 1 ? std::max(1, std::atoi(argv[1])) : 10;
  ThreadPool pool(argc > 2 ? std::atoi(argv[2]) : 0);
  GaussianScene plant;
  Status st = io::read_scene_file(std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.ply", plant);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message().c_str());
    return 1;
  }
  HeadlessDesc desc;
  desc.parallel = pool.parallel();
  if (argc > 4) desc.splats_per_draw = static_cast<uint32_t>(std::strtoul(argv[4], nullptr, 10));
  VulkanHeadless h;
  st = test::create_headless(h, desc);
  if (!st.ok()) {
    std::fprintf(stderr, "%s\n", st.message().c_str());
    return 1;
  }
  std::printf("device: %s, 1280x720 RGBA8 + D32, %d frames (median), sort on %d threads\n", h.device_name().c_str(),
              frames, pool.threads());
  std::printf("| scene        |   splats |   sorted | draws |  frame_ms | preprocess_ms | sort_ms | draw_ms |  cpu_ms |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  bool ok = run(h, "plant", plant, frames);
  if (argc <= 3 || std::string(argv[3]) != "plant") {
    ok = run(h, "500k grid", replicate(plant, 500000, 1.0f, 7), frames) && ok;
    ok = run(h, "500k stacked", replicate(plant, 500000, 0.0f, 7), frames) && ok;
  }
  return ok ? 0 : 1;
}
