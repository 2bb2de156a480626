#version 450
// One triangle a splat, EXG_SPLATS_PER_INSTANCE splats an instance, back to
// front (splat = instance * EXG_SPLATS_PER_INSTANCE + vertex / 3): the equilateral triangle
// around the splat's ellipse (an affine image of the one around the unit
// circle). On lavapipe the cost per primitive dominates: one triangle with 30%
// more fragments than the bounding quad costs 25-30% less CPU than the quad's
// two triangles; an octagon (six triangles), or quads only for large splats,
// cost more. Built in pixel space (centre-at-integer convention,
// like the reference) and mapped so that pixel (i, j) is the fragment whose
// gl_FragCoord is (i + 0.5, j + 0.5).
#extension GL_GOOGLE_include_directive : require
#include "splat_bindings.h"

struct Projected {
  vec4 geom;
  vec4 conic;
  vec4 color;
  vec4 quad;
};
layout(std430, set = 0, binding = EXG_BIND_PROJECTED) readonly buffer Proj { Projected p[]; } proj;
layout(std430, set = 0, binding = EXG_BIND_ORDER) readonly buffer Order { uint id[]; } order;

layout(push_constant, std430) uniform Push {
  vec2 ndc_scale;
  uint count;
  uint pad;
} pc;

// Packed into three locations: lavapipe's triangle setup costs per location.
layout(location = 0) flat out vec4 v_a;  // mean.x, mean.y, conic a, conic b
layout(location = 1) flat out vec4 v_b;  // conic c, opacity, red, green
layout(location = 2) flat out float v_c;  // blue

void main() {
  uint splat = uint(gl_InstanceIndex) * EXG_SPLATS_PER_INSTANCE + uint(gl_VertexIndex) / 3u;
  if (splat >= pc.count) {  // the last instance's tail
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
    return;
  }
  Projected g = proj.p[order.id[splat]];
  if (g.geom.w <= 0.0) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // every corner the same point: no primitive
    return;
  }
  // Corners of the equilateral triangle around the unit circle.
  const vec2 kCorner[3] = vec2[](vec2(0.0, 2.0), vec2(-1.7320508, -1.0), vec2(1.7320508, -1.0));
  vec2 corner = kCorner[uint(gl_VertexIndex) % 3u];
  vec2 axis1 = g.quad.xy;
  vec2 e2 = normalize(vec2(-axis1.y, axis1.x));
  vec2 pixel = g.geom.xy + corner.x * axis1 + corner.y * g.conic.w * e2;
  gl_Position = vec4((pixel + 0.5) * pc.ndc_scale - 1.0, g.geom.z, 1.0);
  v_a = vec4(g.geom.xy, g.conic.xy);
  v_b = vec4(g.conic.z, g.geom.w, g.color.rg);
  v_c = g.color.b;
}
