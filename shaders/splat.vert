#version 450
// One oriented quad per instance, instances back to front. The quad is built in
// pixel space (centre-at-integer convention, like the reference) and mapped so
// that pixel (i, j) is the fragment whose gl_FragCoord is (i + 0.5, j + 0.5).
#extension GL_GOOGLE_include_directive : require
#include "splat_bindings.h"

struct Projected {
  vec4 geom;
  vec4 conic;
  vec4 color;
  uvec4 quad;
};
layout(std430, set = 0, binding = EXG_BIND_PROJECTED) readonly buffer Proj { Projected p[]; } proj;
layout(std430, set = 0, binding = EXG_BIND_ORDER) readonly buffer Order { uint id[]; } order;

layout(push_constant, std430) uniform Push { vec2 ndc_scale; } pc;

layout(location = 0) flat out vec4 v_geom;   // mean, unused, opacity
layout(location = 1) flat out vec3 v_conic;
layout(location = 2) flat out vec3 v_color;
layout(location = 3) flat out uvec2 v_rect;  // packed pixel rectangle [min, max)

void main() {
  Projected g = proj.p[order.id[gl_InstanceIndex]];
  if (g.geom.w <= 0.0) {
    gl_Position = vec4(2.0, 2.0, 2.0, 1.0);  // every corner the same point: no primitive
    return;
  }
  vec2 corner = vec2(float(gl_VertexIndex & 1), float(gl_VertexIndex >> 1)) * 2.0 - 1.0;
  vec2 axis1 = vec2(uintBitsToFloat(g.quad.x), uintBitsToFloat(g.quad.y));
  vec2 e2 = normalize(vec2(-axis1.y, axis1.x));
  vec2 pixel = g.geom.xy + corner.x * axis1 + corner.y * g.conic.w * e2;
  gl_Position = vec4((pixel + 0.5) * pc.ndc_scale - 1.0, g.geom.z, 1.0);
  v_geom = g.geom;
  v_conic = g.conic.xyz;
  v_color = g.color.rgb;
  v_rect = g.quad.zw;
}
