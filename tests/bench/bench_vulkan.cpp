// Vulkan splat renderer benchmark at 1280x720 (lavapipe unless VK_DRIVER_FILES
// says otherwise): the plant and two 500k-splat scenes of jittered plant copies
// (on a grid, and stacked in place), and a field of 16 plant sets receding from the camera with and
// without levels of detail, every frame re-sorted as when the camera moves. Prints a table of
// medians over the frames: total frame (record + submit + wait), GPU preprocess
// and draw from timestamps, CPU sort. Not part of the test suite.
// cpu_ms is the process's CPU time a frame, all threads (lavapipe's too).
//   build/bin/bench_vulkan [frames=10] [threads=0 (all cores)] [plant: only the plant, field: the plant and
//                          the LOD field, all: every scene]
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
#include "lod/merge_levels.h"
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

struct Timings {
  std::vector<double> total, pre, sort, draw, cpu;
  HeadlessTimings last;
};

// frames + 1 renders of `view`, each re-sorted; frame 0 warms up (buffers,
// pipelines) and is not timed, and its pixels go to `first` when given.
bool time_frames(VulkanHeadless& h, const SplatView& view, int frames, std::vector<uint8_t>* first, Timings& t) {
  HeadlessFrame frame;
  for (int f = 0; f <= frames; ++f) {
    h.renderer().invalidate_order();
    frame.read_back = f == 0 && first != nullptr;
    const double c0 = process_cpu_ms();
    const Status st = h.render(view, frame, frame.read_back ? first : nullptr, &t.last);
    const double cpu = process_cpu_ms() - c0;
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.message().c_str());
      return false;
    }
    if (f == 0) continue;
    t.total.push_back(t.last.frame_ms);
    t.pre.push_back(t.last.preprocess_ms);
    t.sort.push_back(t.last.sort_ms);
    t.draw.push_back(t.last.draw_ms);
    t.cpu.push_back(cpu);
  }
  return true;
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
  Timings t;
  if (!time_frames(h, view, frames, nullptr, t)) {
    std::fprintf(stderr, "%s: rendering failed\n", name);
    return false;
  }
  std::printf("| %-12s | %8zu | %8u | %5u | %9.1f | %13.1f | %7.1f | %7.1f | %7.1f |\n", name, scene.size(),
              t.last.stats.sorted, t.last.stats.draw_calls, median(t.total), median(t.pre), median(t.sort), median(t.draw),
              median(t.cpu));
  return h.renderer().remove_set(id).ok();
}

// A field of plant copies, one set each, in rows receding from the camera (row
// k at 2^k times the first row's distance): what levels of detail are for.
// Drawn with full detail and with each lod_pixels (cells: the plant's extent /
// 64); prints frame times, splats drawn and the PSNR of each LOD frame against full detail.
bool run_field(VulkanHeadless& h, const GaussianScene& plant, int frames, const std::vector<float>& lod_pixels) {
  const SceneBounds box = robust_bounds(plant);
  const float r = box.radius();
  float centre[3];
  box.center(centre);
  SplatSetDesc d;
  d.lod_cell = 2.0f * r / 64.0f;
  std::vector<SplatSetId> ids;
  const int columns = 4, rows = 4;
  float row_z = 6.0f * r;
  for (int k = 0; k < rows; ++k, row_z *= 2.0f)
    for (int c = 0; c < columns; ++c) {
      const float x = (float(c) - 0.5f * float(columns - 1)) * 2.2f * r * (row_z / (4.0f * r));
      const float m[16] = {1, 0, 0, x - centre[0], 0, 1, 0, -centre[1], 0, 0, 1, row_z - centre[2], 0, 0, 0, 1};
      SplatSetId id = 0;
      Status st = h.renderer().add_set(plant, d, &id);
      if (st.ok()) st = h.renderer().set_placement(id, m);
      if (!st.ok()) {
        std::fprintf(stderr, "field: %s\n", st.message().c_str());
        return false;
      }
      ids.push_back(id);
    }
  SplatView view;
  view.camera = Camera::with_fov(1280, 720, 0.8f);
  // Capture axes (y down): eye above the first row, looking down the field.
  const float eye[3] = {0, -1.5f * r, 0}, target[3] = {0, 0, 6.0f * r}, up[3] = {0, -1, 0};
  view.camera.look_at(eye, target, up);
  std::vector<uint8_t> full_px, lod_px;
  std::vector<float> runs = {0.0f};
  runs.insert(runs.end(), lod_pixels.begin(), lod_pixels.end());
  for (float pixels : runs) {
    view.lod_pixels = pixels;
    Timings t;
    if (!time_frames(h, view, frames, pixels == 0 ? &full_px : &lod_px, t)) return false;
    if (pixels > 0)
      std::printf("field: lod_pixels %g frame against full detail: PSNR %.1f dB\n", double(pixels),
                  test::psnr_rgba8(full_px, lod_px, 0x7));
    const SplatFrameStats& s = h.renderer().stats();
    char name[32];
    std::snprintf(name, sizeof name, "field lod %g", double(pixels));
    std::printf("| %-12s | %8llu | %8u | %5u | %9.1f | %13.1f | %7.1f | %7.1f | levels %u/%u/%u/%u, culled %u |\n", name,
                static_cast<unsigned long long>(s.splats), s.sorted, s.draw_calls, median(t.total), median(t.pre),
                median(t.sort), median(t.draw), s.sets_at_level[0], s.sets_at_level[1], s.sets_at_level[2],
                s.sets_at_level[3], s.sets_culled);
  }
  std::printf("field: %zu sets of %zu splats, rows at 6, 12, 24 and 48 plant radii\n", ids.size(), plant.size());
  for (SplatSetId id : ids) (void)h.renderer().remove_set(id);
  return true;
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
  if (argc <= 3 || std::string(argv[3]) == "all" || std::string(argv[3]) == "field")
    ok = run_field(h, plant, frames, {0.5f, kSuggestedLodPixels, 2.0f}) && ok;
  return ok ? 0 : 1;
}
