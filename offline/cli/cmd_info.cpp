#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "io/opacity_limits.h"
#include "cli/args.h"
#include "cli/bundle_info.h"
#include "cli/commands.h"
#include "io/scene_io.h"
#include "scene/scene_bounds.h"

namespace exg::cli {
namespace {

struct Summary {
  float min = 0, median = 0, max = 0, mean = 0;
};

Summary summarise(std::vector<float> v) {
  Summary s;
  if (v.empty()) return s;
  double sum = 0;
  for (float x : v) sum += x;
  s.mean = static_cast<float>(sum / static_cast<double>(v.size()));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  s.median = v[v.size() / 2];
  auto mm = std::minmax_element(v.begin(), v.end());
  s.min = *mm.first;
  s.max = *mm.second;
  return s;
}

void print_bounds(const char* label, const SceneBounds& b) {
  std::printf("%s: [%.6g, %.6g, %.6g] .. [%.6g, %.6g, %.6g]\n", label, b.min[0], b.min[1], b.min[2], b.max[0],
              b.max[1], b.max[2]);
}

}  // namespace

int cmd_info(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv, {}, {});
  if (!st.ok()) return fail("info", st.message());
  if (args.positional().size() != 1) return fail("info", "expected one FILE argument");
  const std::string& path = args.positional()[0];
  if (looks_like_bundle(path)) {
    Bundle bundle;
    st = Bundle::load_file(path, BundleLoadOptions(), bundle);
    if (!st.ok()) return fail("info", st.message());
    print_bundle_info(path, bundle);
    return 0;
  }
  GaussianScene scene;
  io::SceneFormat format = io::SceneFormat::unknown;
  st = io::read_scene_file(path, scene, &format);
  if (!st.ok()) return fail("info", st.message());

  const size_t n = scene.size();
  std::printf("file: %s\n", path.c_str());
  std::printf("format: %s\n", io::scene_format_name(format));
  std::printf("splats: %zu\n", n);
  std::printf("sh_degree: %d\n", scene.sh_degree);
  std::printf("feature_channels: %zu\n", scene.feature_count());
  std::printf("source_axes: %s\n", axis_convention_name(scene.source_axes));
  std::printf("axes: %s\n", axis_convention_name(scene.axes));
  if (n == 0) return 0;
  print_bounds("bounds", full_bounds(scene));
  print_bounds("bounds_robust", robust_bounds(scene));

  std::vector<float> opacity(n), scale(n);
  size_t above = 0, transparent = 0, opaque = 0;
  for (size_t i = 0; i < n; ++i) {
    opacity[i] = sigmoid(scene.opacity_logits[i]);
    above += opacity[i] > 0.1f;
    if (io::is_saturated_opacity_logit(scene.opacity_logits[i])) ++(scene.opacity_logits[i] > 0 ? opaque : transparent);
    const float* s = &scene.log_scales[3 * i];
    scale[i] = std::exp(std::max(s[0], std::max(s[1], s[2])));
  }
  const Summary o = summarise(opacity), s = summarise(scale);
  std::printf("opacity: min %.4g median %.4g mean %.4g max %.4g\n", o.min, o.median, o.mean, o.max);
  std::printf("opacity_above_0.1: %zu (%.1f%%)\n", above, 100.0 * static_cast<double>(above) / static_cast<double>(n));
  // Alpha 0 or 1 in the file (+-inf logits in a PLY, opacity bytes 0 / 255), read as the clamp's ends.
  std::printf("opacity_saturated: %zu at alpha 0, %zu at alpha 1\n", transparent, opaque);
  std::printf("scale_max_axis: min %.4g median %.4g mean %.4g max %.4g\n", s.min, s.median, s.mean, s.max);
  return 0;
}

}  // namespace exg::cli
