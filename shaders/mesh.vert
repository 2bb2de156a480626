// Sample host: opaque level meshes, world-space vertices with a colour.
#version 450

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec3 in_color;

layout(push_constant) uniform Push {
  mat4 view_projection;  // world -> clip, the splat renderer's depth mapping
  vec4 light_direction;  // world, towards the light
} push;

layout(location = 0) out vec3 out_color;

void main() {
  gl_Position = push.view_projection * vec4(in_position, 1.0);
  // Two-sided Lambert + ambient: level meshes are not always consistently wound.
  float lambert = abs(dot(normalize(in_normal), push.light_direction.xyz));
  out_color = in_color * (0.35 + 0.65 * lambert);
}
