// The Vulkan splat renderer on lavapipe against the CPU reference rasterizer:
// PSNR in RGBA8 on the plant's documented views and synthetic cases.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "io/scene_io.h"
#include "reference/raster/orbit_views.h"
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
  const std::vector<uint8_t> gpu = gpu_render(f.h, cam);
  double alpha = 0;
  for (size_t i = 3; i < gpu.size(); i += 4) alpha += gpu[i];
  CHECK(alpha > 255.0);  // something was drawn
  const double p = psnr_rgba8(gpu, cpu_render(s, cam));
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
    MESSAGE("plant view " << k << ": " << p << " dB, " << f.h.renderer().stats().sorted << " sorted, "
                           << f.h.renderer().stats().draw_calls << " draws");
    CHECK(p >= 40.0);
    // A CPU device draws in pieces of 16384 splats (512 instances of 32).
    const uint32_t sorted = f.h.renderer().stats().sorted, instances = (sorted + 31) / 32;
    if (f.h.device_name().find("llvmpipe") != std::string::npos) CHECK(f.h.renderer().stats().draw_calls == (instances + 511) / 512);
  }
}

TEST_CASE("vulkan: thin ellipse at 0, 45 and 90 degrees") {
  Fixture f;
  if (!f.ok) return;
  const exg::Camera cam = square_camera(96, 96, 80.0f);
  for (float deg : {0.0f, 45.0f, 90.0f}) {
    const float half = 0.5f * deg * 3.14159265f / 180.0f;
    G g{{0, 0, 3}, {0.6f, 0.01f, 0.01f}, {std::cos(half), 0, 0, std::sin(half)}};  // about the view axis
    g.opacity = 0.95f;
    const double p = compare(f, make_scene({g}), cam);
    MESSAGE("thin ellipse " << deg << " deg: " << p << " dB");
    CHECK(p >= 40.0);
  }
}

TEST_CASE("vulkan: sub-pixel splats") {
  Fixture f;
  if (!f.ok) return;
  std::vector<G> gs;
  for (int i = 0; i < 200; ++i) {
    const float x = -1.0f + 0.01f * static_cast<float>(i), y = 0.37f * std::sin(static_cast<float>(i));
    G g{{x, y, 4.0f + 0.01f * static_cast<float>(i % 7)}, {0.002f, 0.001f, 0.002f}};
    g.opacity = 0.3f + 0.003f * static_cast<float>(i);
    g.rgb[0] = 0.2f + 0.004f * static_cast<float>(i);
    gs.push_back(g);
  }
  const double p = compare(f, make_scene(gs), square_camera(128, 96, 100.0f));
  MESSAGE("sub-pixel: " << p << " dB");
  CHECK(p >= 40.0);
}

TEST_CASE("vulkan: splat crossing the near plane, one behind it") {
  Fixture f;
  if (!f.ok) return;
  // Centre at z = 0.5 with a 1-unit extent: drawn by its centre like the
  // reference; the one at z = 0.15 is culled by both.
  std::vector<G> gs = {G{{0.05f, 0.02f, 0.5f}, {0.3f, 0.2f, 1.0f}}, G{{0, 0, 0.15f}, {0.1f, 0.1f, 0.1f}}};
  gs[0].opacity = 0.6f;
  const double p = compare(f, make_scene(gs), square_camera(80, 60, 50.0f));
  MESSAGE("near plane: " << p << " dB");
  CHECK(p >= 40.0);
}

TEST_CASE("vulkan: SH degree 3, view-dependent colour") {
  Fixture f;
  if (!f.ok) return;
  exg::GaussianScene s;
  s.sh_degree = 3;
  s.resize(40);
  for (size_t i = 0; i < 40; ++i) {
    const float a = 0.157f * static_cast<float>(i);
    const float p[3] = {0.8f * std::cos(a), 0.5f * std::sin(a), 3.0f + 0.3f * std::sin(2.0f * a)};
    for (int k = 0; k < 3; ++k) {
      s.positions[3 * i + k] = p[k];
      s.log_scales[3 * i + k] = std::log(0.05f + 0.02f * static_cast<float>(k));
    }
    s.rotations[4 * i] = 1.0f;
    s.rotations[4 * i + 1] = 0.3f * std::sin(a);
    s.opacity_logits[i] = 1.5f;
    for (int c = 0; c < 48; ++c) s.sh[i * 48 + c] = 0.4f * std::sin(0.7f * static_cast<float>(c) + a);
  }
  exg::Camera cam = square_camera(96, 80, 90.0f);
  exg::SplatSetId id = 0;
  REQUIRE(f.h.renderer().add_set(s, exg::SplatSetDesc{}, &id).ok());
  // Two poses: the colour changes with the view and matches at both.
  std::vector<uint8_t> first;
  for (int pose = 0; pose < 2; ++pose) {
    const float eye[3] = {pose == 0 ? 0.0f : 1.2f, 0.0f, pose == 0 ? 0.0f : 0.4f}, target[3] = {0, 0, 3}, up[3] = {0, -1, 0};
    cam.look_at(eye, target, up);
    const std::vector<uint8_t> gpu = gpu_render(f.h, cam), cpu = cpu_render(s, cam);
    const double p = psnr_rgba8(gpu, cpu);
    MESSAGE("SH3 pose " << pose << ": " << p << " dB");
    CHECK(p >= 40.0);
    if (pose == 0) first = gpu;
    else CHECK(psnr_rgba8(first, gpu) < 30.0);
  }
  // Capped at degree 0 it matches the reference capped the same way.
  const double p0 = psnr_rgba8(gpu_render(f.h, cam, 0), cpu_render(s, cam, 0));
  MESSAGE("SH capped at 0: " << p0 << " dB");
  CHECK(p0 >= 40.0);
}

TEST_CASE("vulkan: two sets interleaved in depth are sorted together") {
  Fixture f;
  if (!f.ok) return;
  std::vector<G> a, b;
  for (int i = 0; i < 6; ++i) {
    G g{{0.05f * static_cast<float>(i), 0.03f * static_cast<float>(i), 2.0f + 0.5f * static_cast<float>(i)}, {0.3f, 0.25f, 0.1f}};
    g.opacity = 0.7f;
    g.rgb[0] = (i % 2) ? 0.9f : 0.1f;
    g.rgb[2] = (i % 2) ? 0.1f : 0.9f;
    (i % 2 ? b : a).push_back(g);
  }
  exg::GaussianScene sa = make_scene(a), sb = make_scene(b);
  exg::GaussianScene both = make_scene(a);
  for (const G& g : b) {
    std::vector<G> one = {g};
    const exg::GaussianScene x = make_scene(one);
    both.positions.insert(both.positions.end(), x.positions.begin(), x.positions.end());
    both.log_scales.insert(both.log_scales.end(), x.log_scales.begin(), x.log_scales.end());
    both.rotations.insert(both.rotations.end(), x.rotations.begin(), x.rotations.end());
    both.opacity_logits.insert(both.opacity_logits.end(), x.opacity_logits.begin(), x.opacity_logits.end());
    both.sh.insert(both.sh.end(), x.sh.begin(), x.sh.end());
  }
  exg::SplatSetId ia = 0, ib = 0;
  REQUIRE(f.h.renderer().add_set(sa, exg::SplatSetDesc{}, &ia).ok());
  REQUIRE(f.h.renderer().add_set(sb, exg::SplatSetDesc{}, &ib).ok());
  const exg::Camera cam = square_camera(96, 96, 70.0f);
  const double p = psnr_rgba8(gpu_render(f.h, cam), cpu_render(both, cam));
  MESSAGE("two sets: " << p << " dB");
  CHECK(p >= 40.0);
  // Removing one leaves exactly the other.
  REQUIRE(f.h.renderer().remove_set(ia).ok());
  CHECK(psnr_rgba8(gpu_render(f.h, cam), cpu_render(sb, cam)) >= 40.0);
  CHECK(f.h.renderer().set_count() == 1);
}

TEST_CASE("vulkan: splats behind an opaque quad in the depth buffer") {
  Fixture f;
  if (!f.ok) return;
  // Splats at z = 2 (in front) and z = 6 (behind); the quad at z = 4 covers the
  // left half of the frame.
  std::vector<G> front, behind;
  for (int i = 0; i < 5; ++i) {
    const float x = -0.8f + 0.4f * static_cast<float>(i);
    G g{{x * 0.5f, 0.1f * static_cast<float>(i) - 0.2f, 2.0f}, {0.15f, 0.1f, 0.05f}};
    g.opacity = 0.8f;
    front.push_back(g);
    G h{{x * 1.5f, 0.0f, 6.0f}, {0.4f, 0.3f, 0.1f}};
    h.rgb[0] = 0.1f;
    h.rgb[2] = 0.95f;
    behind.push_back(h);
  }
  std::vector<G> all = front;
  all.insert(all.end(), behind.begin(), behind.end());
  const exg::GaussianScene scene = make_scene(all), front_only = make_scene(front);
  const exg::Camera cam = square_camera(120, 90, 60.0f);
  const float quad_rgb[3] = {0.2f, 0.6f, 0.3f};
  std::vector<float> depth(120 * 90, 1.0f);
  std::vector<uint8_t> color(120 * 90 * 4, 0), in_quad(120 * 90, 0);
  const float quad_depth = exg::splat_depth_value(4.0f, 0.2f, 1000.0f, false);
  for (int y = 0; y < 90; ++y)
    for (int x = 0; x < 60; ++x) {
      const size_t p = static_cast<size_t>(y) * 120 + x;
      depth[p] = quad_depth;
      in_quad[p] = 1;
      for (int c = 0; c < 3; ++c) color[4 * p + c] = exg::to_unorm8(quad_rgb[c]);
      color[4 * p + 3] = 255;
    }
  exg::SplatSetId id = 0;
  REQUIRE(f.h.renderer().add_set(scene, exg::SplatSetDesc{}, &id).ok());
  exg::SplatView v;
  v.camera = cam;
  exg::HeadlessFrame frame;
  frame.depth = depth.data();
  frame.color = color.data();
  std::vector<uint8_t> gpu;
  REQUIRE(f.h.render(v, frame, &gpu).ok());
  // Outside the quad: every splat over black. Inside: only the front splats,
  // over the quad's colour (RGB; the quad's alpha is 1 there).
  exg::RasterSettings rs;
  exg::Image all_img, front_img;
  REQUIRE(exg::render_reference(scene, cam, rs, exg::Parallel{}, all_img).ok());
  for (int c = 0; c < 3; ++c) rs.background[c] = static_cast<float>(exg::to_unorm8(quad_rgb[c])) / 255.0f;
  REQUIRE(exg::render_reference(front_only, cam, rs, exg::Parallel{}, front_img).ok());
  const std::vector<uint8_t> ref_all = exg::test::to_rgba8(all_img), ref_front = exg::test::to_rgba8(front_img);
  std::vector<uint8_t> outside(in_quad.size());
  for (size_t p = 0; p < in_quad.size(); ++p) outside[p] = in_quad[p] ? 0 : 1;
  const double p_in = psnr_rgba8(gpu, ref_front, 0x7, &in_quad), p_out = psnr_rgba8(gpu, ref_all, 0xf, &outside);
  MESSAGE("occluded by quad: " << p_in << " dB inside, " << p_out << " dB outside");
  CHECK(p_in >= 40.0);
  CHECK(p_out >= 40.0);
  // And the hidden splats would have changed the quad's pixels.
  CHECK(psnr_rgba8(exg::test::to_rgba8(all_img), ref_front, 0x7, &in_quad) < 30.0);

  // The same quad drawn by a host's opaque pass inside the frame (here a clear
  // of the left half's colour and depth) gives the same picture.
  struct Quad {
    float rgb[3];
    float depth;
  } quad{{static_cast<float>(color[0]) / 255.0f, static_cast<float>(color[1]) / 255.0f,
          static_cast<float>(color[2]) / 255.0f}, quad_depth};
  exg::HeadlessFrame by_pass;
  by_pass.opaque_user = &quad;
  by_pass.opaque = [](void* user, VkCommandBuffer cmd) {
    const Quad& q = *static_cast<const Quad*>(user);
    VkClearAttachment clears[2] = {};
    clears[0].aspectMask = VK_IMAGE_ASPECT_COLOR_BIT;
    clears[0].colorAttachment = 0;
    clears[0].clearValue.color = {{q.rgb[0], q.rgb[1], q.rgb[2], 1.0f}};
    clears[1].aspectMask = VK_IMAGE_ASPECT_DEPTH_BIT;
    clears[1].clearValue.depthStencil = {q.depth, 0};
    const VkClearRect rect{{{0, 0}, {60, 90}}, 0, 1};
    vkCmdClearAttachments(cmd, 2, clears, 1, &rect);
  };
  std::vector<uint8_t> gpu_pass;
  REQUIRE(f.h.render(v, by_pass, &gpu_pass).ok());
  CHECK(psnr_rgba8(gpu_pass, gpu) >= 50.0);
}
