/* The C API entry points that take enums, called from C with the enum as a
 * plain 32-bit value: a C host may store any value of the enum's integer type
 * in it, which C allows and C++ does not (there, loading such a value is
 * undefined, and UBSan reports it in the caller). The fuzz driver and its unit
 * test replays call these instead, so the library sees exactly what a C host
 * can hand it. */
#include <excellgen/excellgen.h>

exg_result exg_fuzz_conditioning_from_mesh(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                           size_t vertex_count, const uint32_t* indices, size_t index_count,
                                           uint32_t fill, exg_conditioning** out);
exg_result exg_fuzz_generate(exg_context* ctx, const exg_bundle* bundle, const exg_generate_desc* desc,
                             uint32_t search, exg_splats** out);

exg_result exg_fuzz_conditioning_from_mesh(exg_context* ctx, const exg_bundle* bundle, const float* positions,
                                           size_t vertex_count, const uint32_t* indices, size_t index_count,
                                           uint32_t fill, exg_conditioning** out) {
  return exg_conditioning_from_mesh(ctx, bundle, positions, vertex_count, indices, index_count, (exg_mesh_fill)fill, out);
}

exg_result exg_fuzz_generate(exg_context* ctx, const exg_bundle* bundle, const exg_generate_desc* desc,
                             uint32_t search, exg_splats** out) {
  exg_generate_desc d;
  if (!desc) return exg_generate(ctx, bundle, desc, out);
  d = *desc;
  d.search = (exg_search_mode)search;
  return exg_generate(ctx, bundle, &d, out);
}
