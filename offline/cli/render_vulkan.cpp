#include "cli/render_vulkan.h"

#include <algorithm>

#ifdef EXG_WITH_VULKAN
#include <vulkan/vulkan.h>

#include "reference/headless/headless.h"
#endif

namespace exg::cli {

#ifdef EXG_WITH_VULKAN
namespace {
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}
}  // namespace

Status render_vulkan(const GaussianScene& scene, const Camera& cam, const RasterSettings& settings, int frames,
                     const Parallel& par, std::vector<uint8_t>& rgba, VulkanRenderReport& report) {
  HeadlessDesc desc;
  desc.get_instance_proc_addr = vkGetInstanceProcAddr;
  desc.parallel = par;
  VulkanHeadless headless;
  EXG_RETURN_IF_ERROR(headless.create(desc));
  report.device = headless.device_name();
  SplatSetDesc set;
  set.antialiased = settings.antialiased;
  EXG_RETURN_IF_ERROR(headless.renderer().add_set(scene, set, nullptr));
  SplatView view;
  view.camera = cam;
  view.max_sh_degree = settings.max_sh_degree;
  HeadlessFrame frame;
  for (int c = 0; c < 3; ++c) frame.clear_color[c] = settings.background[c];
  std::vector<double> total, pre, sort, draw;
  for (int i = 0; i < frames; ++i) {
    // Every frame pays for the sort, as when the camera moves.
    headless.renderer().invalidate_order();
    frame.read_back = i + 1 == frames;
    HeadlessTimings t;
    EXG_RETURN_IF_ERROR(headless.render(view, frame, frame.read_back ? &rgba : nullptr, &t));
    total.push_back(t.frame_ms);
    pre.push_back(t.preprocess_ms);
    sort.push_back(t.sort_ms);
    draw.push_back(t.draw_ms);
    report.gpu_timestamps = t.gpu_timestamps;
    report.sorted = t.stats.sorted;
  }
  report.frame_ms = median(total);
  report.preprocess_ms = median(pre);
  report.sort_ms = median(sort);
  report.draw_ms = median(draw);
  return Status::ok_status();
}
#else
Status render_vulkan(const GaussianScene&, const Camera&, const RasterSettings&, int, const Parallel&,
                     std::vector<uint8_t>&, VulkanRenderReport&) {
  return make_error(StatusCode::unsupported, "render",
                    "the vulkan backend is not in this build (configure with -DEXG_WITH_VULKAN=ON; needs "
                    "libvulkan-dev and glslang-tools)");
}
#endif

}  // namespace exg::cli
