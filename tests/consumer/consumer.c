/* A host written against the installed excellgen package only: loads a bundle,
 * builds a box conditioning, generates with the fast search and checks the
 * result. Built by tests/consumer/run.sh with find_package and with pkg-config. */
#include <excellgen/excellgen.h>
#include <stdio.h>
#include <string.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: consumer_c BUNDLE.exgb\n");
    return 2;
  }
  exg_context_desc cd;
  memset(&cd, 0, sizeof cd);
  cd.struct_size = sizeof cd;
  cd.api_version = EXG_API_VERSION;
  exg_context* ctx = NULL;
  exg_result r = exg_context_create(&cd, &ctx);
  if (r != EXG_OK) return fprintf(stderr, "context: %s\n", exg_result_string(r)), 1;
  exg_bundle* bundle = NULL;
  r = exg_bundle_load_file(ctx, argv[1], &bundle);
  if (r != EXG_OK) return fprintf(stderr, "bundle: %s\n", exg_result_string(r)), 1;
  const float center[3] = {0.0f, -0.3f, 0.0f}, half[3] = {0.3f, 0.3f, 0.3f};
  exg_conditioning* cond = NULL;
  r = exg_conditioning_from_box(ctx, bundle, center, half, NULL, &cond);
  if (r != EXG_OK) return fprintf(stderr, "conditioning: %s\n", exg_result_string(r)), 1;
  exg_generate_desc g;
  memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = cond;
  g.seed = 3;
  g.search = EXG_SEARCH_FAST;
  exg_splats* splats = NULL;
  r = exg_generate(ctx, bundle, &g, &splats);
  if (r != EXG_OK) return fprintf(stderr, "generate: %s\n", exg_result_string(r)), 1;
  exg_splats_data data;
  exg_splats_view(splats, &data);
  printf("consumer (C): excellgen %s (header %s), %zu splats\n", exg_library_version(), EXG_VERSION_STRING,
         data.count);
  const int ok = data.count > 0 && strcmp(exg_library_version(), EXG_VERSION_STRING) == 0;
  exg_splats_destroy(splats);
  exg_conditioning_destroy(cond);
  exg_bundle_destroy(bundle);
  exg_context_destroy(ctx);
  return ok ? 0 : 1;
}
