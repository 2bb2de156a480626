#version 450
// The reference kernel at the pixel centre, premultiplied for back-to-front
// blending (ONE, ONE_MINUS_SRC_ALPHA): same power, skip and clamp rules.
// No depth writes, so early depth tests against the host's depth are valid.
layout(early_fragment_tests) in;

layout(location = 0) flat in vec4 v_a;  // mean.x, mean.y, conic a, conic b
layout(location = 1) flat in vec4 v_b;  // conic c, opacity, red, green
layout(location = 2) flat in float v_c;  // blue

layout(location = 0) out vec4 out_color;

void main() {
  vec2 px = gl_FragCoord.xy - 0.5;  // integer pixel coordinates
  vec2 d = v_a.xy - px;
  precise float power = -0.5 * (v_a.z * d.x * d.x + v_b.x * d.y * d.y) - v_a.w * d.x * d.y;
  if (power > 0.0) discard;
  // Unlike the reference, pixels outside its 16-pixel tiles touched by the
  // radius ceil(3 sqrt(lambda_max)) are not skipped: there alpha is at most
  // opacity * exp(-4.5), only for opaque elongated splats; the test cost 8% of
  // lavapipe's draw for 0.01 dB on the plant.
  // exp(power) for power in [-6, 0] as (Taylor_4(power / 16))^16: relative
  // error 9e-4 where an opaque splat's alpha reaches 1/255 (power = -5.5),
  // 4e-5 at -3, 1e-7 at -1: far below RGBA8's step. lavapipe's exp cost 8% of
  // the draw. Below -6 the clamp holds it at 0.0025, which the 1/255 test discards.
  float x = max(power * 0.0625, -0.375);
  float e = 1.0 + x * (1.0 + x * (0.5 + x * (0.16666667 + x * 0.041666668)));
  e *= e;
  e *= e;
  e *= e;
  e *= e;
  float alpha = min(0.99, v_b.y * e);
  if (alpha < 1.0 / 255.0) discard;
  out_color = vec4(vec3(v_b.zw, v_c) * alpha, alpha);
}
