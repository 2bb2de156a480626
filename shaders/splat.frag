#version 450
// The reference kernel at the pixel centre, premultiplied for back-to-front
// blending (ONE, ONE_MINUS_SRC_ALPHA): same power, skip and clamp rules.
// No depth writes, so early depth tests against the host's depth are valid.
layout(early_fragment_tests) in;

layout(location = 0) flat in vec4 v_a;  // mean.x, mean.y, conic a, conic b
layout(location = 1) flat in vec4 v_b;  // conic c, opacity, red, green
layout(location = 2) flat in vec4 v_c;  // blue, log(1 / (255 opacity)), tile rect min, max (x + 2048 y)

layout(location = 0) out vec4 out_color;

void main() {
  vec2 px = gl_FragCoord.xy - 0.5;  // integer pixel coordinates
  vec2 d = v_a.xy - px;
  precise float power = -0.5 * (v_a.z * d.x * d.x + v_b.x * d.y * d.y) - v_a.w * d.x * d.y;
  // Below v_c.y, alpha < 1/255 for sure: discard before paying for exp
  // (whole 4x4 blocks outside the ellipse then skip the rest).
  if (power > 0.0 || power < v_c.y) discard;
  // Only pixels of the reference's touched tiles are evaluated.
  vec2 rect_y = floor(v_c.zw * (1.0 / 2048.0));
  vec4 rect = vec4(v_c.zw - 2048.0 * rect_y, rect_y).xzyw * 16.0;  // pixels: min x, min y, max x, max y
  if (any(lessThan(px, rect.xy)) || any(greaterThanEqual(px, rect.zw))) discard;
  float alpha = min(0.99, v_b.y * exp(power));
  if (alpha < 1.0 / 255.0) discard;
  out_color = vec4(vec3(v_b.zw, v_c.x) * alpha, alpha);
}
