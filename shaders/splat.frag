#version 450
// The reference kernel at the pixel centre, premultiplied for back-to-front
// blending (ONE, ONE_MINUS_SRC_ALPHA): same power, skip and clamp rules.
// No depth writes, so early depth tests against the host's depth are valid.
layout(early_fragment_tests) in;

layout(location = 0) flat in vec4 v_geom;
layout(location = 1) flat in vec3 v_conic;
layout(location = 2) flat in vec3 v_color;
layout(location = 3) flat in uvec2 v_rect;

layout(location = 0) out vec4 out_color;

void main() {
  vec2 px = gl_FragCoord.xy - 0.5;  // integer pixel coordinates
  // Only pixels of the reference's touched tiles are evaluated.
  vec2 rmin = vec2(float(v_rect.x & 0xffffu), float(v_rect.x >> 16));
  vec2 rmax = vec2(float(v_rect.y & 0xffffu), float(v_rect.y >> 16));
  if (any(lessThan(px, rmin)) || any(greaterThanEqual(px, rmax))) discard;
  vec2 d = v_geom.xy - px;
  precise float power = -0.5 * (v_conic.x * d.x * d.x + v_conic.z * d.y * d.y) - v_conic.y * d.x * d.y;
  if (power > 0.0) discard;
  float alpha = min(0.99, v_geom.w * exp(power));
  if (alpha < 1.0 / 255.0) discard;
  out_color = vec4(v_color * alpha, alpha);
}
