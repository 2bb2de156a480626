// The Vulkan splat renderer on lavapipe against the CPU reference rasterizer:
// PSNR in RGBA8 on the plant's documented views and synthetic cases.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "io/scene_io.h"
#include "render/orbit_views.h"
#include "support/vulkan_fixture.h"

namespace {

using exg::test::psnr_rgba8;

struct G {
  float pos[3];
  float scale[3];
  float quat[4] = {1, 0, 0, 0};
  float opacity = 0.8f;
  float rgb[3] = {0.9f, 0.5f, 0.2f};
};

exg::GaussianScene make_scene(const std::vector<G>& gs) {
  exg::GaussianScene s;
  s.resize(gs.size());
  for (size_t i = 0; i < gs.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      s.positions[3 * i + k] = gs[i].pos[k];
      s.log_scales[3 * i + k] = std::log(gs[i].scale[k]);
      s.sh[3 * i + k] = (gs[i].rgb[k] - 0.5f) / exg::kShC0;
    }
    for (int k = 0; k < 4; ++k) s.rotations[4 * i + k] = gs[i].quat[k];
    s.opacity_logits[i] = std::log(gs[i].opacity / (1.0f - gs[i].opacity));
  }
  return s;
}

exg::Camera square_camera(int w, int h, float focal) {
  exg::Camera c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = focal;
  c.cx = 0.5f * static_cast<float>(w - 1);
  c.cy = 0.5f * static_cast<float>(h - 1);
  return c;
}

struct Fixture {
  exg::VulkanHeadless h;
  bool ok = false;
  Fixture() {
    const exg::Status st = exg::test::create_headless(h);
    if (exg::test::no_vulkan_device(st)) {
      MESSAGE("skipped: " << st.message());
      return;
    }
    REQUIRE_MESSAGE(st.ok(), st.message());
    ok = true;
  }
};

std::vector<uint8_t> gpu_render(exg::VulkanHeadless& h, const exg::Camera& cam, int sh = 3) {
  exg::SplatView v;
  v.camera = cam;
  v.max_sh_degree = sh;
  std::vector<uint8_t> px;
  const exg::Status st = h.render(v, exg::HeadlessFrame{}, &px);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return px;
}

std::vector<uint8_t> cpu_render(const exg::GaussianScene& s, const exg::Camera& cam, int sh = 3) {
  exg::RasterSettings rs;
  rs.max_sh_degree = sh;
  exg::Image img;
  const exg::Status st = exg::render_reference(s, cam, rs, exg::Parallel{}, img);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return exg::test::to_rgba8(img);
}

// Renders one scene as one set on both and returns the PSNR.
double compare(Fixture& f, const exg::GaussianScene& s, const exg::Camera& cam) {
  exg::SplatSetId id = 0;
  const exg::Status st = f.h.renderer().add_set(s, exg::SplatSetDesc{}, &id);
  REQUIRE_MESSAGE(st.ok(), st.message());
  const double p = psnr_rgba8(gpu_render(f.h, cam), cpu_render(s, cam));
  REQUIRE(f.h.renderer().remove_set(id).ok());
  return p;
}

}  // namespace

TEST_CASE("vulkan: single Gaussian matches the reference") {
  Fixture f;
  if (!f.ok) return;
  const exg::Camera cam = square_camera(64, 48, 60.0f);
  const double p = compare(f, make_scene({G{{0.1f, -0.05f, 3.0f}, {0.2f, 0.1f, 0.1f}}}), cam);
  MESSAGE("single: " << p << " dB");
  CHECK(p >= 40.0);
}

TEST_CASE("vulkan: plant from the documented views") {
  Fixture f;
  if (!f.ok) return;
  exg::GaussianScene plant;
  const exg::Status st = exg::io::read_scene_file(std::string(EXG_SHARED_DATA) + "/exemplars/plant/plant.ply", plant);
  REQUIRE_MESSAGE(st.ok(), st.message());
  exg::SplatSetId id = 0;
  REQUIRE(f.h.renderer().add_set(plant, exg::SplatSetDesc{}, &id).ok());
  const exg::SceneBounds bounds = exg::robust_bounds(plant);
  for (int k : {0, 3, 8}) {
    const exg::Camera cam = exg::orbit_view(bounds, plant.axes, k, 320, 180);
    const std::vector<uint8_t> gpu = gpu_render(f.h, cam), cpu = cpu_render(plant, cam);
    double alpha = 0;
    for (size_t i = 3; i < gpu.size(); i += 4) alpha += gpu[i];
    CHECK(alpha > 0.05 * 255.0 * 320 * 180);  // the plant covers part of the frame
    const double p = psnr_rgba8(gpu, cpu);
    MESSAGE("plant view " << k << ": " << p << " dB, " << f.h.renderer().stats().sorted << " sorted");
    CHECK(p >= 40.0);
  }
}
