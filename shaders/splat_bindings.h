// Binding numbers, workgroup size and record layouts shared by the GLSL shaders
// and the C++ renderer, so the two sides cannot drift apart.
#ifndef EXG_SPLAT_BINDINGS_H
#define EXG_SPLAT_BINDINGS_H

// Preprocess (compute): set 0.
#define EXG_BIND_SPLATS 0     // readonly: one input chunk, EXG_SPLAT_HEADER_FLOATS + 3*K floats a splat
#define EXG_BIND_PROJECTED 1  // preprocess writes, vertex shader reads: EXG_PROJECTED_BYTES a splat
// Draw (vertex shader): set 0.
#define EXG_BIND_ORDER 2      // readonly: back-to-front indices into the projected buffer

#define EXG_PREPROCESS_LOCAL_SIZE 128

// Input record: position xyz, opacity (sigmoid applied), 3D covariance
// xx xy xz yy yz zz (object space), then SH coefficients k-major, RGB innermost.
#define EXG_SPLAT_HEADER_FLOATS 10
// Projected record: 4 x vec4 (see splat_preprocess.comp).
#define EXG_PROJECTED_BYTES 64

// Preprocess push constants: 128 bytes (the guaranteed minimum).
#define EXG_PREPROCESS_PUSH_BYTES 128
#define EXG_DRAW_PUSH_BYTES 16

// Splats (one triangle each) a draw instance covers: lavapipe runs its vertex
// pipeline once an instance, and 32 triangles an instance take its serial
// vertex stage from about 55 to 30 ms a frame for the plant (one a instance:
// the vertex shader runs 3 of its 8 lanes; one instance for all: slower still).
#define EXG_SPLATS_PER_INSTANCE 32

#define EXG_FLAG_REVERSE_Z 1u
#define EXG_FLAG_ANTIALIASED 2u

#ifdef __cplusplus
#include <cstdint>
namespace exg::shader {
// Mirrors the GLSL push_constant block in splat_preprocess.comp (std430).
struct PreprocessPush {
  float view_model[12];  // rows of the 3x4 matrix object -> camera space
  float campos_local[4];  // camera centre in object space (w unused)
  float focal[4];         // fx fy cx cy
  float lim[2];           // 1.3 * tan(half fov) in x and y
  uint32_t width, height;
  uint32_t base, count, sh_degree, stride;
  float znear, zfar;      // the host's depth mapping
  uint32_t flags, pad;
};
static_assert(sizeof(PreprocessPush) == EXG_PREPROCESS_PUSH_BYTES, "push constant layout");
// Mirrors the GLSL push_constant block in splat.vert (std430).
struct DrawPush {
  float ndc_scale[2];  // 2 / width, 2 / height
  uint32_t count;      // splats in the order buffer: the last instance's tail draws nothing
  uint32_t pad;
};
static_assert(sizeof(DrawPush) == EXG_DRAW_PUSH_BYTES, "push constant layout");
}  // namespace exg::shader
#endif

#endif
