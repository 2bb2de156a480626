// The C++ side of the installed-package check: generates through the C API and,
// where the package has Vulkan, renders the result with the headless host and
// checks that the splats cover pixels.
#include <excellgen/excellgen.h>
#ifdef CONSUMER_WITH_VULKAN
#include <excellgen/excellgen_headless.h>
#include <vulkan/vulkan.h>
#endif

#include <cstdio>
#include <cstring>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) return std::fprintf(stderr, "usage: consumer_cpp BUNDLE.exgb\n"), 2;
  exg_context_desc cd{};
  cd.struct_size = sizeof cd;
  cd.api_version = EXG_API_VERSION;
  exg_context* ctx = nullptr;
  if (exg_context_create(&cd, &ctx) != EXG_OK) return 1;
  exg_bundle* bundle = nullptr;
  exg_result r = exg_bundle_load_file(ctx, argv[1], &bundle);
  if (r != EXG_OK) return std::fprintf(stderr, "bundle: %s\n", exg_result_string(r)), 1;
  const float center[3] = {0.0f, -0.3f, 0.0f}, half[3] = {0.3f, 0.3f, 0.3f};
  exg_conditioning* cond = nullptr;
  if (exg_conditioning_from_box(ctx, bundle, center, half, nullptr, &cond) != EXG_OK) return 1;
  exg_generate_desc g{};
  g.struct_size = sizeof g;
  g.conditioning = cond;
  g.seed = 3;
  g.search = EXG_SEARCH_FAST;
  exg_splats* splats = nullptr;
  r = exg_generate(ctx, bundle, &g, &splats);
  if (r != EXG_OK) return std::fprintf(stderr, "generate: %s\n", exg_result_string(r)), 1;
  exg_splats_data data;
  exg_splats_view(splats, &data);
  int rc = data.count > 0 ? 0 : 1;
  std::printf("consumer (C++): %zu splats\n", data.count);
#ifdef CONSUMER_WITH_VULKAN
  exg_headless_desc hd{};
  hd.struct_size = sizeof hd;
  hd.get_instance_proc_addr = vkGetInstanceProcAddr;
  exg_headless* headless = nullptr;
  if (exg_headless_create(ctx, &hd, &headless) != EXG_OK) {
    std::printf("consumer (C++): no Vulkan device, render skipped\n");
  } else {
    uint32_t id = 0;
    exg_renderer_add_splats(exg_headless_renderer(headless), splats, nullptr, &id);
    exg_view view{};
    view.struct_size = sizeof view;
    view.width = view.height = 64;
    view.fx = view.fy = 64;
    view.cx = view.cy = 32;
    const float rot[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};  // camera on +z looking at -z, y up in the picture
    std::memcpy(view.rotation, rot, sizeof rot);
    view.translation[2] = 2.5f;
    exg_headless_frame frame{};
    std::vector<uint8_t> rgba(64 * 64 * 4);
    r = exg_headless_render(headless, &view, &frame, rgba.data(), nullptr);
    size_t covered = 0;
    for (size_t i = 0; i < 64 * 64; ++i) covered += rgba[4 * i] + rgba[4 * i + 1] + rgba[4 * i + 2] > 0;
    std::printf("consumer (C++): headless render %s, %zu of 4096 pixels covered\n", exg_result_string(r), covered);
    if (r != EXG_OK || covered == 0) rc = 1;
    exg_headless_destroy(headless);
  }
#endif
  exg_splats_destroy(splats);
  exg_conditioning_destroy(cond);
  exg_bundle_destroy(bundle);
  exg_context_destroy(ctx);
  return rc;
}
