#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "bundle/bank_decode.h"
#include "cli/args.h"
#include "image/pale_pixels.h"
#include "cli/bundle_info.h"
#include "cli/commands.h"
#include "cli/render_vulkan.h"
#include "image/png.h"
#include "io/scene_io.h"
#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"
#include "util/thread_pool.h"

namespace exg::cli {

int cmd_render(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv, {"out", "width", "height", "view", "backend", "threads", "background", "sh-degree", "frames"}, {"pale-stats"});
  if (!st.ok()) return fail("render", st.message());
  if (args.positional().empty()) return fail("render", "expected a FILE argument");
  if (!args.has("out")) return fail("render", "missing --out X.png");
  long width, height, view, threads, sh_degree, frames;
  for (const Status& s : {args.get_int("width", 1, 16384, 1280, width), args.get_int("height", 1, 16384, 720, height),
                          args.get_int("view", 0, kOrbitViewCount - 1, 0, view),
                          args.get_int("threads", 0, 256, 0, threads), args.get_int("sh-degree", 0, 3, 3, sh_degree),
                          args.get_int("frames", 1, 10000, 1, frames)})
    if (!s.ok()) return fail("render", s.message());
  const std::string backend = args.get("backend", "cpu");
  if (backend != "cpu" && backend != "vulkan")
    return fail("render", "unknown --backend '" + backend + "' (cpu or vulkan)");
  RasterSettings settings;
  std::vector<float> bg;
  st = args.get_floats("background", 3, bg);
  if (!st.ok()) return fail("render", st.message());
  if (!bg.empty())
    for (int c = 0; c < 3; ++c) settings.background[c] = bg[static_cast<size_t>(c)];
  settings.max_sh_degree = static_cast<int>(sh_degree);

  // A bundle renders its de-quantised Gaussian bank (canonical space, +y up).
  auto load = [](const std::string& path, GaussianScene& scene) {
    if (!looks_like_bundle(path)) return io::read_scene_file(path, scene);
    Bundle bundle;
    EXG_RETURN_IF_ERROR(Bundle::load_file(path, BundleLoadOptions(), bundle));
    decode_bank(bundle, scene);
    return Status();
  };
  if (args.positional().size() > 1) {
    // Several scenes side by side, each framed on itself from the same view:
    // a capture next to results generated from it.
    if (backend != "cpu" || frames != 1) return fail("render", "several FILEs render with --backend cpu, one frame");
    ThreadPool pool(static_cast<int>(threads));
    const size_t n = args.positional().size(), w = static_cast<size_t>(width), h = static_cast<size_t>(height);
    std::vector<uint8_t> row(n * w * h * 3);
    for (size_t k = 0; k < n; ++k) {
      GaussianScene scene;
      st = load(args.positional()[k], scene);
      Image image;
      if (st.ok())
        st = render_reference(scene, orbit_view(robust_bounds(scene), scene.axes, static_cast<int>(view), static_cast<int>(width),
                                                static_cast<int>(height)),
                              settings, pool.parallel(), image);
      if (!st.ok()) return fail("render", st.message());
      for (size_t y = 0; y < h; ++y)
        for (size_t x = 0; x < w; ++x)
          for (size_t c = 0; c < 3; ++c) row[(y * n * w + k * w + x) * 3 + c] = to_unorm8(image.rgba[(y * w + x) * 4 + c]);
    }
    st = write_png(args.get("out"), static_cast<int>(n * w), static_cast<int>(height), 3, row.data());
    if (!st.ok()) return fail("render", st.message());
    std::printf("view: %ld (%s)\nwrote: %s (%zu scenes side by side)\n", view, orbit_view_name(static_cast<int>(view)),
                args.get("out").c_str(), n);
    return 0;
  }
  const auto t0 = std::chrono::steady_clock::now();
  GaussianScene scene;
  st = load(args.positional()[0], scene);
  if (!st.ok()) return fail("render", st.message());
  const auto t1 = std::chrono::steady_clock::now();

  const Camera cam = orbit_view(robust_bounds(scene), scene.axes, static_cast<int>(view), static_cast<int>(width),
                                static_cast<int>(height));
  ThreadPool pool(static_cast<int>(threads));
  std::vector<uint8_t> rgb(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
  VulkanRenderReport vk;
  std::vector<double> cpu_ms;
  if (backend == "vulkan") {
    std::vector<uint8_t> rgba;
    st = render_vulkan(scene, cam, settings, static_cast<int>(frames), pool.parallel(), rgba, vk);
    if (!st.ok()) return fail("render", st.message());
    for (size_t p = 0; p < rgb.size() / 3; ++p)
      for (int c = 0; c < 3; ++c) rgb[3 * p + c] = rgba[4 * p + c];
  } else {
    Image image;
    for (long f = 0; f < frames; ++f) {
      const auto f0 = std::chrono::steady_clock::now();
      st = render_reference(scene, cam, settings, pool.parallel(), image);
      if (!st.ok()) return fail("render", st.message());
      cpu_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - f0).count());
    }
    for (size_t p = 0; p < rgb.size() / 3; ++p)
      for (int c = 0; c < 3; ++c) rgb[3 * p + c] = to_unorm8(image.rgba[4 * p + c]);
  }
  const auto t2 = std::chrono::steady_clock::now();

  const std::string out = args.get("out");
  st = write_png(out, static_cast<int>(width), static_cast<int>(height), 3, rgb.data());
  if (!st.ok()) return fail("render", st.message());

  auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
  std::printf("view: %ld (%s)\n", view, orbit_view_name(static_cast<int>(view)));
  std::printf("load_ms: %.1f\n", ms(t0, t1));
  if (backend == "vulkan") {
    std::printf("device: %s\n", vk.device.c_str());
    std::printf("render_ms: %.1f (vulkan, %ld frames, including device setup)\n", ms(t1, t2), frames);
    std::printf("frame_ms: %.2f (median)\n", vk.frame_ms);
    std::printf("preprocess_ms: %.2f%s\n", vk.preprocess_ms, vk.gpu_timestamps ? "" : " (no timestamps)");
    std::printf("sort_ms: %.2f (cpu, %d threads)\n", vk.sort_ms, pool.threads());
    std::printf("draw_ms: %.2f%s\n", vk.draw_ms, vk.gpu_timestamps ? "" : " (no timestamps)");
    std::printf("sorted: %u\n", vk.sorted);
  } else {
    std::sort(cpu_ms.begin(), cpu_ms.end());
    std::printf("render_ms: %.1f (cpu reference, %d threads)\n", ms(t1, t2), pool.threads());
    if (frames > 1) std::printf("frame_ms: %.2f (median)\n", cpu_ms[cpu_ms.size() / 2]);
  }
  if (args.has("pale-stats")) {
    const PaleShare pale = pale_pixels(rgb.data(), rgb.size() / 3);
    std::printf("pale_pixels: %.4f (%zu of %zu foreground pixels: saturation < 0.2, value > 0.55; foreground value > 0.06)\n",
                pale.share(), pale.pale, pale.foreground);
  }
  std::printf("wrote: %s\n", out.c_str());
  return 0;
}

}  // namespace exg::cli
