/* Compiled as C99 (-std=c99 -pedantic -Werror): the public header is valid C,
 * and a C host can load a bundle and generate. Called from test_c_api.cpp. */
#include <excellgen/excellgen.h>
#include <string.h>

int exg_c99_generate(const char* bundle_path, uint64_t seed, size_t* splats_out) {
  exg_context_desc desc;
  exg_context* ctx = NULL;
  exg_bundle* bundle = NULL;
  exg_conditioning* cond = NULL;
  exg_splats* splats = NULL;
  exg_generate_desc gen;
  exg_splats_data data;
  const float center[3] = {0.0f, 0.0f, 0.0f};
  const float half[3] = {0.5f, 0.5f, 0.5f};
  int result;
  memset(&desc, 0, sizeof desc);
  desc.struct_size = sizeof desc;
  desc.api_version = EXG_API_VERSION;
  if ((result = (int)exg_context_create(&desc, &ctx)) != EXG_OK) return result;
  if ((result = (int)exg_bundle_load_file(ctx, bundle_path, &bundle)) == EXG_OK &&
      (result = (int)exg_conditioning_from_box(ctx, bundle, center, half, NULL, &cond)) == EXG_OK) {
    memset(&gen, 0, sizeof gen);
    gen.struct_size = sizeof gen;
    gen.conditioning = cond;
    gen.seed = seed;
    gen.search = EXG_SEARCH_FAST;
    if ((result = (int)exg_generate(ctx, bundle, &gen, &splats)) == EXG_OK &&
        (result = (int)exg_splats_view(splats, &data)) == EXG_OK)
      *splats_out = data.count;
  }
  exg_splats_destroy(splats);
  exg_conditioning_destroy(cond);
  exg_bundle_destroy(bundle);
  exg_context_destroy(ctx);
  return result;
}
