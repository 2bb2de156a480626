// The Vulkan renderer's contract with a host: errors for bad input, chunked
// and refused sets, placements, and frames in flight across remove/destroy.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "generate/assemble/transform_scene.h"
#include "support/scene_fixtures.h"
#include "support/vulkan_fixture.h"

namespace {

using exg::test::psnr_rgba8;

exg::Camera front_camera(int w, int h) {
  exg::Camera c = exg::Camera::with_fov(w, h, 0.9f);
  const float eye[3] = {0.2f, -0.3f, -3.0f}, target[3] = {0, 0, 0}, up[3] = {0, -1, 0};
  c.look_at(eye, target, up);
  return c;
}

// random_scene with bigger, more opaque splats so the pictures have content,
// and colours mostly within [0, 1]: an RGBA8 target clamps every blend step,
// the reference only its final sum, so over-bright colours differ by design.
exg::GaussianScene content_scene(size_t n, int sh, uint32_t seed) {
  exg::GaussianScene s = exg::test::random_scene(n, sh, 0, seed);
  for (float& v : s.sh) v *= 0.4f;
  for (float& v : s.log_scales) v = v * 0.5f - 1.5f;
  for (float& v : s.opacity_logits) v = std::fabs(v);
  return s;
}

bool make(exg::VulkanHeadless& h, exg::HeadlessDesc d = {}) {
  const exg::Status st = exg::test::create_headless(h, d);
  if (exg::test::no_vulkan_device(st)) {
    MESSAGE("skipped: " << st.message());
    return false;
  }
  REQUIRE_MESSAGE(st.ok(), st.message());
  return true;
}

std::vector<uint8_t> gpu(exg::VulkanHeadless& h, const exg::Camera& cam) {
  exg::SplatView v;
  v.camera = cam;
  std::vector<uint8_t> px;
  const exg::Status st = h.render(v, exg::HeadlessFrame{}, &px);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return px;
}

std::vector<uint8_t> cpu(const exg::GaussianScene& s, const exg::Camera& cam) {
  exg::Image img;
  REQUIRE(exg::render_reference(s, cam, exg::RasterSettings{}, exg::Parallel{}, img).ok());
  return exg::test::to_rgba8(img);
}

exg::VulkanRendererDesc desc_for(const exg::HeadlessHandles& hh) {
  exg::VulkanRendererDesc d;
  d.instance = hh.instance;
  d.physical_device = hh.physical_device;
  d.device = hh.device;
  d.queue_family = hh.queue_family;
  d.get_instance_proc_addr = vkGetInstanceProcAddr;
  d.color_format = VK_FORMAT_R8G8B8A8_UNORM;
  d.depth_format = VK_FORMAT_D32_SFLOAT;
  d.render_pass = hh.render_pass;
  return d;
}

}  // namespace

TEST_CASE("vulkan: bad device, format and call order give clear errors") {
  exg::VulkanHeadless h;
  if (!make(h)) return;
  const exg::HeadlessHandles hh = h.handles();
  exg::VulkanSplatRenderer r;
  exg::VulkanRendererDesc d = desc_for(hh);

  exg::VulkanRendererDesc bad = d;
  bad.device = VK_NULL_HANDLE;
  CHECK(r.create(bad).code() == exg::StatusCode::invalid_argument);
  bad = d;
  bad.get_instance_proc_addr = nullptr;
  CHECK(r.create(bad).code() == exg::StatusCode::invalid_argument);
  bad = d;
  bad.color_format = VK_FORMAT_R32G32B32A32_UINT;  // integer: no blending
  exg::Status st = r.create(bad);
  CHECK(st.code() == exg::StatusCode::unsupported);
  CHECK(st.message().find("blended") != std::string::npos);
  bad = d;
  bad.depth_format = VK_FORMAT_R8G8B8A8_UNORM;
  CHECK(r.create(bad).code() == exg::StatusCode::unsupported);
  bad = d;
  bad.queue_family = 99;
  CHECK(r.create(bad).code() == exg::StatusCode::unsupported);
  bad = d;
  bad.frames_in_flight = 9;
  CHECK(r.create(bad).code() == exg::StatusCode::invalid_argument);
  bad = d;
  bad.render_pass = VK_NULL_HANDLE;  // the helper's device has no dynamic rendering enabled
  st = r.create(bad);
  CHECK((st.ok() || st.message().find("dynamic rendering") != std::string::npos));
  r.destroy();
  CHECK_FALSE(r.created());

  // Calls on a renderer that was never created.
  CHECK(r.add_set(exg::GaussianScene{}, exg::SplatSetDesc{}, nullptr).code() == exg::StatusCode::invalid_argument);
  CHECK(r.remove_set(1).code() == exg::StatusCode::invalid_argument);

  exg::VulkanSplatRenderer& hr = h.renderer();
  exg::GaussianScene broken = content_scene(10, 0, 1);
  broken.positions.pop_back();
  CHECK(hr.add_set(broken, exg::SplatSetDesc{}, nullptr).code() == exg::StatusCode::invalid_argument);
  const float singular[16] = {1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  exg::SplatSetDesc placed;
  placed.placement = singular;
  st = hr.add_set(content_scene(10, 0, 1), placed, nullptr);
  CHECK(st.message().find("singular") != std::string::npos);
  CHECK(hr.remove_set(12345).code() == exg::StatusCode::invalid_argument);
  CHECK(hr.set_count() == 0);

  // A view the renderer cannot use.
  exg::SplatView v;
  v.camera = front_camera(32, 32);
  v.camera.fx = std::numeric_limits<float>::quiet_NaN();
  CHECK(h.render(v, exg::HeadlessFrame{}, nullptr).code() == exg::StatusCode::invalid_argument);
  v.camera = front_camera(32, 32);
  v.znear = 0;
  CHECK(h.render(v, exg::HeadlessFrame{}, nullptr).code() == exg::StatusCode::invalid_argument);

  // Non-finite splats are culled, never crash, and the rest still renders.
  exg::GaussianScene s = content_scene(300, 0, 2);
  s.positions[0] = std::numeric_limits<float>::infinity();
  s.rotations[4 * 5] = s.rotations[4 * 5 + 1] = s.rotations[4 * 5 + 2] = s.rotations[4 * 5 + 3] = 0;
  s.log_scales[3 * 7] = std::numeric_limits<float>::quiet_NaN();
  REQUIRE(hr.add_set(s, exg::SplatSetDesc{}, nullptr).ok());
  const exg::Camera cam = front_camera(64, 48);
  CHECK(psnr_rgba8(gpu(h, cam), cpu(s, cam)) >= 40.0);
}

TEST_CASE("vulkan: sets beyond the buffer limit are split, beyond the total refused") {
  exg::HeadlessDesc d;
  d.max_chunk_bytes = 52 * 1000;  // 1000 SH0 splats (13 floats each) a chunk
  d.max_splats = 6000;
  exg::VulkanHeadless h;
  if (!make(h, d)) return;
  exg::VulkanSplatRenderer& r = h.renderer();
  CHECK(r.max_chunk_splats(0) == 1000);
  CHECK(r.max_total_splats() == 6000);
  const exg::GaussianScene s = content_scene(3500, 0, 3);
  REQUIRE(r.add_set(s, exg::SplatSetDesc{}, nullptr).ok());
  const exg::Camera cam = front_camera(96, 64);
  const double p = psnr_rgba8(gpu(h, cam), cpu(s, cam));
  MESSAGE("split into " << r.stats().chunks << " chunks: " << p << " dB");
  CHECK(r.stats().chunks == 4);
  CHECK(p >= 40.0);
  const exg::Status st = r.add_set(s, exg::SplatSetDesc{}, nullptr);
  CHECK(st.code() == exg::StatusCode::out_of_memory);
  CHECK(st.message().find("refused") != std::string::npos);
  CHECK(r.set_count() == 1);
}

TEST_CASE("vulkan: the draw cut into pieces gives the bytes of one draw") {
  // 3500 splats: pieces of 1024 (whole 32-splat instances) -> 4 draws, the last short.
  const exg::GaussianScene s = content_scene(3500, 1, 11);
  const exg::Camera cam = front_camera(96, 64);
  std::vector<uint8_t> images[3];
  const uint32_t per_draw[3] = {UINT32_MAX, 1024, 1};
  // 110 instances; 1 is raised to one instance a piece, and at most 64 pieces
  // make it two instances a piece.
  const uint32_t expect_calls[3] = {1, 4, 55};
  for (int k = 0; k < 3; ++k) {
    exg::HeadlessDesc d;
    d.splats_per_draw = per_draw[k];
    exg::VulkanHeadless h;
    if (!make(h, d)) return;
    REQUIRE(h.renderer().add_set(s, exg::SplatSetDesc{}, nullptr).ok());
    images[k] = gpu(h, cam);
    REQUIRE(h.renderer().stats().sorted == 3500);
    CHECK(h.renderer().stats().draw_calls == expect_calls[k]);
  }
  CHECK(images[1] == images[0]);
  CHECK(images[2] == images[0]);
  CHECK(psnr_rgba8(images[0], cpu(s, cam)) >= 40.0);
}

TEST_CASE("vulkan: staged uploads (the discrete-GPU path) give the bytes of direct ones") {
  const exg::GaussianScene first = content_scene(3000, 1, 21), second = content_scene(2000, 2, 22);
  const exg::Camera cam = front_camera(96, 64);
  exg::VulkanHeadless direct;
  if (!make(direct)) return;
  exg::SplatSetId id = 0;
  REQUIRE(direct.renderer().add_set(first, exg::SplatSetDesc{}, &id).ok());
  const std::vector<uint8_t> want_first = gpu(direct, cam);
  REQUIRE(direct.renderer().replace_set(id, second, exg::SplatSetDesc{}).ok());
  const std::vector<uint8_t> want_second = gpu(direct, cam);

  exg::HeadlessDesc d;
  d.staged_upload = true;
  exg::VulkanHeadless staged;
  if (!make(staged, d)) return;
  exg::VulkanSplatRenderer& r = staged.renderer();
  exg::SplatSetId keep = 0, dropped = 0;
  REQUIRE(r.add_set(first, exg::SplatSetDesc{}, &keep).ok());
  REQUIRE(r.add_set(second, exg::SplatSetDesc{}, &dropped).ok());
  REQUIRE(r.remove_set(dropped).ok());  // removed before its copy was ever recorded
  CHECK(gpu(staged, cam) == want_first);  // this frame copies
  CHECK(gpu(staged, cam) == want_first);  // nothing left to copy
  REQUIRE(r.replace_set(keep, second, exg::SplatSetDesc{}).ok());
  CHECK(gpu(staged, cam) == want_second);
  CHECK(psnr_rgba8(want_first, cpu(first, cam)) >= 40.0);
}

TEST_CASE("vulkan: placements, set_placement and replace_set") {
  exg::VulkanHeadless h;
  if (!make(h)) return;
  exg::VulkanSplatRenderer& r = h.renderer();
  const exg::GaussianScene local = content_scene(400, 1, 4);
  // A similarity: rotation about an axis, scale 0.7, translation.
  exg::Similarity xf;
  const float axis[3] = {0.3f, 0.9f, 0.1f};
  const float n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const float unit[3] = {axis[0] / n, axis[1] / n, axis[2] / n};
  xf.R = exg::axis_angle(unit, 0.6f);
  xf.scale = 0.7f;
  xf.t[0] = 0.2f;
  xf.t[1] = -0.1f;
  xf.t[2] = 0.3f;
  float m[16];
  xf.to_matrix(m);
  exg::SplatSetDesc placed;
  placed.placement = m;
  exg::SplatSetId id = 0;
  REQUIRE(r.add_set(local, placed, &id).ok());
  exg::GaussianScene world = local;
  exg::transform_scene(xf, world);
  const exg::Camera cam = front_camera(96, 72);
  const double p = psnr_rgba8(gpu(h, cam), cpu(world, cam));
  MESSAGE("placed set: " << p << " dB");
  CHECK(p >= 40.0);
  REQUIRE(r.set_placement(id, nullptr).ok());
  CHECK(psnr_rgba8(gpu(h, cam), cpu(local, cam)) >= 40.0);
  CHECK(r.stats().resorted);
  gpu(h, cam);
  CHECK_FALSE(r.stats().resorted);  // same view, same sets: the order is reused
  const exg::GaussianScene other = content_scene(250, 0, 5);
  REQUIRE(r.replace_set(id, other, exg::SplatSetDesc{}).ok());
  CHECK(psnr_rgba8(gpu(h, cam), cpu(other, cam)) >= 40.0);
  CHECK(r.set_count() == 1);
}

TEST_CASE("vulkan: host-owned frames in flight across remove_set and destroy") {
  exg::VulkanHeadless h;
  if (!make(h)) return;
  const exg::HeadlessHandles hh = h.handles();
  exg::VulkanRendererDesc d = desc_for(hh);
  d.frames_in_flight = 2;
  exg::VulkanSplatRenderer r;
  REQUIRE(r.create(d).ok());
  exg::SplatSetId a = 0, b = 0;
  REQUIRE(r.add_set(content_scene(2000, 0, 6), exg::SplatSetDesc{}, &a).ok());
  REQUIRE(r.add_set(content_scene(2000, 3, 7), exg::SplatSetDesc{}, &b).ok());

  VkQueue queue;
  vkGetDeviceQueue(hh.device, hh.queue_family, 0, &queue);
  VkCommandPoolCreateInfo pi{};
  pi.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pi.queueFamilyIndex = hh.queue_family;
  VkCommandPool pool;
  REQUIRE(vkCreateCommandPool(hh.device, &pi, nullptr, &pool) == VK_SUCCESS);
  VkCommandBuffer cmds[3];
  VkCommandBufferAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  ai.commandPool = pool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 3;
  REQUIRE(vkAllocateCommandBuffers(hh.device, &ai, cmds) == VK_SUCCESS);
  exg::SplatView v;
  v.camera = front_camera(64, 64);
  // Frames are only recorded (compute, no render pass needed for the contract):
  // two submitted without waiting, a set removed between them, then destroy.
  for (int f = 0; f < 3; ++f) {
    VkCommandBufferBeginInfo bi{};
    bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
    REQUIRE(vkBeginCommandBuffer(cmds[f], &bi) == VK_SUCCESS);
    v.camera.t[0] += 0.01f;
    REQUIRE(r.record_preprocess(cmds[f], v).ok());
    REQUIRE(vkEndCommandBuffer(cmds[f]) == VK_SUCCESS);
    VkSubmitInfo si{};
    si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
    si.commandBufferCount = 1;
    si.pCommandBuffers = &cmds[f];
    REQUIRE(vkQueueSubmit(queue, 1, &si, VK_NULL_HANDLE) == VK_SUCCESS);
    if (f == 0) REQUIRE(r.remove_set(a).ok());
    if (f == 1) {
      REQUIRE(vkQueueWaitIdle(queue) == VK_SUCCESS);  // the host's fence for frame 0
    }
  }
  CHECK(r.record_draw(VK_NULL_HANDLE).code() == exg::StatusCode::invalid_argument);
  r.destroy();  // frame 2 may still run: destroy waits
  r.destroy();
  vkDestroyCommandPool(hh.device, pool, nullptr);
}

TEST_CASE("vulkan: dynamic rendering host path matches the reference") {
  exg::HeadlessDesc d;
  d.dynamic_rendering = true;
  exg::VulkanHeadless h;
  if (!make(h, d)) return;
  CHECK(h.handles().render_pass == VK_NULL_HANDLE);
  const exg::GaussianScene s = content_scene(800, 2, 8);
  REQUIRE(h.renderer().add_set(s, exg::SplatSetDesc{}, nullptr).ok());
  const exg::Camera cam = front_camera(80, 60);
  const double p = psnr_rgba8(gpu(h, cam), cpu(s, cam));
  MESSAGE("dynamic rendering: " << p << " dB");
  CHECK(p >= 40.0);
}
