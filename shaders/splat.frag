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
  float alpha = min(0.99, v_b.y * exp(power));
  if (alpha < 1.0 / 255.0) discard;
  out_color = vec4(vec3(v_b.zw, v_c) * alpha, alpha);
}
