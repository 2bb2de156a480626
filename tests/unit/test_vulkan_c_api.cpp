// The renderer through the C API: generated splats added to the headless host's
// renderer render like the CPU reference of the same splats; bad calls get codes.
#include <doctest/doctest.h>

#include <excellgen/excellgen_headless.h>

#include <cstring>
#include <vector>

#include "support/trained_bundle.h"
#include "support/vulkan_fixture.h"

using namespace exg;

TEST_CASE("vulkan c api: generated splats render through the headless host like the CPU reference") {
  test::prefer_lavapipe();
  exg_context_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cd.struct_size = sizeof cd;
  cd.api_version = EXG_API_VERSION;
  exg_context* ctx = nullptr;
  REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
  exg_headless_desc hd;
  std::memset(&hd, 0, sizeof hd);
  hd.struct_size = sizeof hd;
  exg_headless* h = nullptr;
  CHECK(exg_headless_create(ctx, &hd, &h) == EXG_ERROR_NULL_POINTER);  // no loader entry point
  hd.get_instance_proc_addr = vkGetInstanceProcAddr;
  const exg_result created = exg_headless_create(ctx, &hd, &h);
  if (created == EXG_ERROR_NO_DEVICE) {
    MESSAGE("no Vulkan device: skipped");
    exg_context_destroy(ctx);
    return;
  }
  REQUIRE(created == EXG_OK);
  exg_vulkan_handles handles;
  REQUIRE(exg_headless_handles(h, &handles) == EXG_OK);
  CHECK(handles.device != VK_NULL_HANDLE);
  CHECK(handles.render_pass != VK_NULL_HANDLE);

  exg_bundle* b = nullptr;
  REQUIRE(exg_bundle_load_file(ctx, test::tiny_trained_bundle().c_str(), &b) == EXG_OK);
  const float center[3] = {0, 0, 0}, half[3] = {0.3f, 0.3f, 0.3f};
  exg_conditioning* c = nullptr;
  REQUIRE(exg_conditioning_from_box(ctx, b, center, half, nullptr, &c) == EXG_OK);
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = c;
  g.seed = 5;
  g.search = EXG_SEARCH_FAST;
  exg_splats* s = nullptr;
  REQUIRE(exg_generate(ctx, b, &g, &s) == EXG_OK);
  exg_renderer* r = exg_headless_renderer(h);
  uint32_t id = 0;
  CHECK(exg_renderer_add_splats(r, nullptr, nullptr, &id) == EXG_ERROR_NULL_POINTER);
  REQUIRE(exg_renderer_add_splats(r, s, nullptr, &id) == EXG_OK);

  // A camera on -z looking at the origin (canonical space is +y up: up on screen is -y in camera space).
  Camera cam = Camera::with_fov(160, 120, 0.8f);
  const float eye[3] = {0.3f, 0.4f, -2.6f}, target[3] = {0, 0, 0}, up[3] = {0, 1, 0};
  cam.look_at(eye, target, up);
  exg_view view;
  std::memset(&view, 0, sizeof view);
  view.struct_size = sizeof view;
  view.width = 160, view.height = 120;
  view.fx = cam.fx, view.fy = cam.fy, view.cx = cam.cx, view.cy = cam.cy;
  std::memcpy(view.rotation, cam.R, sizeof view.rotation);
  std::memcpy(view.translation, cam.t, sizeof view.translation);
  view.max_sh_degree = 3;
  std::vector<uint8_t> gpu(160 * 120 * 4);
  exg_frame_timings t;
  REQUIRE(exg_headless_render(h, &view, nullptr, gpu.data(), &t) == EXG_OK);
  exg_splats_data d;
  REQUIRE(exg_splats_view(s, &d) == EXG_OK);
  CHECK(t.splats == d.count);

  GaussianScene scene;
  scene.sh_degree = static_cast<int>(d.sh_degree);
  scene.resize(d.count);
  std::memcpy(scene.positions.data(), d.positions, 3 * d.count * sizeof(float));
  std::memcpy(scene.log_scales.data(), d.log_scales, 3 * d.count * sizeof(float));
  std::memcpy(scene.rotations.data(), d.rotations, 4 * d.count * sizeof(float));
  std::memcpy(scene.opacity_logits.data(), d.opacity_logits, d.count * sizeof(float));
  std::memcpy(scene.sh.data(), d.sh, scene.sh.size() * sizeof(float));
  Image ref;
  REQUIRE(render_reference(scene, cam, RasterSettings(), Parallel{}, ref).ok());
  const double p = test::psnr_rgba8(gpu, test::to_rgba8(ref), 0x7);
  size_t lit = 0;
  for (size_t i = 0; i < gpu.size(); i += 4) lit += gpu[i] + gpu[i + 1] + gpu[i + 2] > 30;
  MESSAGE("generated " << d.count << " splats, PSNR vs CPU reference " << p << " dB, lit pixels " << lit);
  CHECK(lit > 200);
  CHECK(p >= 40.0);

  // Levels of detail through the C API: full detail unless the view asks; far
  // away with lod_pixels the set draws a coarser level merged from the fine voxels.
  exg_frame_stats fs;
  std::memset(&fs, 0, sizeof fs);
  fs.struct_size = sizeof fs;
  REQUIRE(exg_renderer_frame_stats(r, &fs) == EXG_OK);
  CHECK(fs.sets_at_level[0] == 1);
  CHECK(fs.splats_selected == d.count);
  {
    Camera far_cam = Camera::with_fov(160, 120, 0.8f);
    const float far_eye[3] = {3.0f, 4.0f, -26.0f};
    far_cam.look_at(far_eye, target, up);
    exg_view far = view;
    std::memcpy(far.rotation, far_cam.R, sizeof far.rotation);
    std::memcpy(far.translation, far_cam.t, sizeof far.translation);
    far.lod_pixels = 0.5f;
    REQUIRE(exg_headless_render(h, &far, nullptr, nullptr, nullptr) == EXG_OK);
    REQUIRE(exg_renderer_frame_stats(r, &fs) == EXG_OK);
    CHECK(fs.sets_at_level[0] == 0);
    CHECK(fs.sets_drawn == 1);
    CHECK(fs.splats_selected < d.count / 4);
    MESSAGE("at 10x the distance with lod_pixels 0.5: " << fs.splats_selected << " of " << d.count << " splats drawn");
    // Levels built ahead (exg_splats_build_lod, as a streaming host does off its render thread) draw the same bytes.
    std::vector<uint8_t> built_here(4 * 160 * 120), built_ahead(4 * 160 * 120);
    REQUIRE(exg_headless_render(h, &far, nullptr, built_here.data(), nullptr) == EXG_OK);
    const uint64_t selected_here = fs.splats_selected;
    CHECK(exg_splats_build_lod(nullptr) == EXG_ERROR_NULL_POINTER);
    REQUIRE(exg_splats_build_lod(s) == EXG_OK);
    REQUIRE(exg_splats_build_lod(s) == EXG_OK);  // once is enough: nothing to do
    uint32_t ahead = 0;
    REQUIRE(exg_renderer_add_splats(r, s, nullptr, &ahead) == EXG_OK);
    REQUIRE(exg_renderer_remove_set(r, id) == EXG_OK);
    id = ahead;
    REQUIRE(exg_headless_render(h, &far, nullptr, built_ahead.data(), nullptr) == EXG_OK);
    REQUIRE(exg_renderer_frame_stats(r, &fs) == EXG_OK);
    CHECK(fs.splats_selected == selected_here);
    CHECK(built_ahead == built_here);
    far.lod_pixels = -1.0f;
    CHECK(exg_headless_render(h, &far, nullptr, nullptr, nullptr) == EXG_ERROR_INVALID_ARGUMENT);
    fs.struct_size = 3;
    CHECK(exg_renderer_frame_stats(r, &fs) == EXG_ERROR_STRUCT_SIZE);
    fs.struct_size = sizeof fs;
  }

  // exg_view's struct_size (API 0.4): other sizes are refused; a host whose
  // context says API 0.3 passes the earlier layout, without it, and gets the same picture.
  exg_view bad = view;
  bad.struct_size = 0;
  CHECK(exg_headless_render(h, &bad, nullptr, nullptr, nullptr) == EXG_ERROR_STRUCT_SIZE);
  bad.struct_size = sizeof bad + 4;
  CHECK(exg_headless_render(h, &bad, nullptr, nullptr, nullptr) == EXG_ERROR_STRUCT_SIZE);
  {
    struct ViewApi03 {  // exg_view as API 0.3 released it
      uint32_t width, height;
      float fx, fy, cx, cy;
      float rotation[9];
      float translation[3];
      float znear, zfar;
      uint32_t max_sh_degree;
    } old;
    std::memcpy(&old, &view.width, sizeof old);
    exg_context_desc cd03 = cd;
    cd03.api_version = (0u << 16) | 3u;
    exg_context* ctx03 = nullptr;
    REQUIRE(exg_context_create(&cd03, &ctx03) == EXG_OK);
    exg_headless* h03 = nullptr;
    REQUIRE(exg_headless_create(ctx03, &hd, &h03) == EXG_OK);
    uint32_t id03 = 0;
    REQUIRE(exg_renderer_add_splats(exg_headless_renderer(h03), s, nullptr, &id03) == EXG_OK);
    std::vector<uint8_t> pixels03(gpu.size());
    REQUIRE(exg_headless_render(h03, reinterpret_cast<const exg_view*>(&old), nullptr, pixels03.data(), nullptr) == EXG_OK);
    CHECK(pixels03 == gpu);
    exg_headless_destroy(h03);
    exg_context_destroy(ctx03);
  }

  CHECK(exg_renderer_remove_set(r, id) == EXG_OK);
  CHECK(exg_renderer_remove_set(r, id) != EXG_OK);
  CHECK(exg_headless_render(h, nullptr, nullptr, nullptr, nullptr) == EXG_ERROR_NULL_POINTER);
  exg_splats_destroy(s);
  exg_conditioning_destroy(c);
  exg_bundle_destroy(b);
  exg_headless_destroy(h);
  exg_context_destroy(ctx);
}
