#version 450
// Per-splat preprocess with the reference rasterizer's semantics
// (runtime/render/cpu_rasterizer.cpp): near cull at z <= 0.2, 2D covariance with
// the clamped Jacobian, +0.3 px^2 low pass, culling by the tile rectangle of the
// 3-sigma radius, SH colour. Writes one projected record a splat; culled splats
// get opacity 0, which the vertex shader turns into an empty quad.
#extension GL_GOOGLE_include_directive : require
#include "splat_bindings.h"

layout(local_size_x = EXG_PREPROCESS_LOCAL_SIZE) in;

layout(std430, set = 0, binding = EXG_BIND_SPLATS) readonly buffer Splats { float v[]; } splats;

struct Projected {
  vec4 geom;   // mean.x, mean.y (pixels, centre-at-integer), depth value, opacity (0: culled)
  vec4 conic;  // a, b, c, minor semi-axis length (pixels)
  vec4 color;  // rgb, unused
  vec4 quad;   // major semi-axis vector x, y; tile rectangle min and max as x + 2048 y (exact in a float)
};
layout(std430, set = 0, binding = EXG_BIND_PROJECTED) writeonly buffer Out { Projected p[]; } outp;

layout(push_constant, std430) uniform Push {
  vec4 m0, m1, m2;
  vec4 campos;
  vec4 focal;
  vec2 lim;
  uint width, height;
  uint base, count, sh_degree, stride;
  float znear, zfar;
  uint flags, pad;
} pc;

const float C0 = 0.28209479177387814;
const float C1 = 0.4886025119029199;
const float C2[5] = float[](1.0925484305920792, -1.0925484305920792, 0.31539156525252005, -1.0925484305920792,
                            0.5462742152960396);
const float C3[7] = float[](-0.5900435899266435, 2.890611442640554, -0.4570457994644658, 0.3731763325901154,
                            -0.4570457994644658, 1.445305721320277, -0.5900435899266435);

vec3 coeff(uint o, uint k) { return vec3(splats.v[o + 3u * k], splats.v[o + 3u * k + 1u], splats.v[o + 3u * k + 2u]); }

// Same basis, signs and summation order as runtime/render/sh.cpp.
vec3 sh_color(uint o, uint degree, vec3 d) {
  precise vec3 c = C0 * coeff(o, 0u);
  if (degree >= 1u) {
    float x = d.x, y = d.y, z = d.z;
    c = c + (-(C1 * y)) * coeff(o, 1u);
    c = c + (C1 * z) * coeff(o, 2u);
    c = c + (-(C1 * x)) * coeff(o, 3u);
    if (degree >= 2u) {
      float xx = x * x, yy = y * y, zz = z * z, xy = x * y, yz = y * z, xz = x * z;
      c = c + (C2[0] * xy) * coeff(o, 4u);
      c = c + (C2[1] * yz) * coeff(o, 5u);
      c = c + (C2[2] * (2.0 * zz - xx - yy)) * coeff(o, 6u);
      c = c + (C2[3] * xz) * coeff(o, 7u);
      c = c + (C2[4] * (xx - yy)) * coeff(o, 8u);
      if (degree >= 3u) {
        c = c + (C3[0] * y * (3.0 * xx - yy)) * coeff(o, 9u);
        c = c + (C3[1] * xy * z) * coeff(o, 10u);
        c = c + (C3[2] * y * (4.0 * zz - xx - yy)) * coeff(o, 11u);
        c = c + (C3[3] * z * (2.0 * zz - 3.0 * xx - 3.0 * yy)) * coeff(o, 12u);
        c = c + (C3[4] * x * (4.0 * zz - xx - yy)) * coeff(o, 13u);
        c = c + (C3[5] * z * (xx - yy)) * coeff(o, 14u);
        c = c + (C3[6] * x * (xx - 3.0 * yy)) * coeff(o, 15u);
      }
    }
  }
  return max(c + 0.5, vec3(0.0));
}

// Tile bound as the reference computes it: clamp to [0, grid], then truncate.
int tile_bound(float value, int grid) { return int(min(float(grid), max(0.0, value))); }

void cull(uint i) { outp.p[i] = Projected(vec4(0.0), vec4(0.0), vec4(0.0), vec4(0.0)); }

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  uint gi = pc.base + i;
  uint o = i * pc.stride;
  vec3 p = vec3(splats.v[o], splats.v[o + 1u], splats.v[o + 2u]);
  precise vec3 pv = vec3(pc.m0.x * p.x + pc.m0.y * p.y + pc.m0.z * p.z + pc.m0.w,
                         pc.m1.x * p.x + pc.m1.y * p.y + pc.m1.z * p.z + pc.m1.w,
                         pc.m2.x * p.x + pc.m2.y * p.y + pc.m2.z * p.z + pc.m2.w);
  // The NaN-safe form also culls non-finite positions.
  if (!(pv.z > 0.2) || any(isinf(pv)) || any(isnan(pv))) { cull(gi); return; }
  float fx = pc.focal.x, fy = pc.focal.y;
  vec2 mean = vec2(fx * (pv.x / pv.z) + pc.focal.z, fy * (pv.y / pv.z) + pc.focal.w);

  // cov2d = J W Sigma W^T J^T, W = the linear part of view * model.
  float tz = pv.z;
  float tx = min(pc.lim.x, max(-pc.lim.x, pv.x / tz)) * tz;
  float ty = min(pc.lim.y, max(-pc.lim.y, pv.y / tz)) * tz;
  float j00 = fx / tz, j02 = -(fx * tx) / (tz * tz);
  float j11 = fy / tz, j12 = -(fy * ty) / (tz * tz);
  vec3 r0 = j00 * pc.m0.xyz + j02 * pc.m2.xyz;
  vec3 r1 = j11 * pc.m1.xyz + j12 * pc.m2.xyz;
  mat3 S = mat3(splats.v[o + 4u], splats.v[o + 5u], splats.v[o + 6u],
                splats.v[o + 5u], splats.v[o + 7u], splats.v[o + 8u],
                splats.v[o + 6u], splats.v[o + 8u], splats.v[o + 9u]);
  vec3 u0 = S * r0, u1 = S * r1;  // S is symmetric
  float det_raw_a = dot(u0, r0), cov_b = dot(u0, r1), det_raw_c = dot(u1, r1);
  float det_raw = det_raw_a * det_raw_c - cov_b * cov_b;
  float cov_a = det_raw_a + 0.3, cov_c = det_raw_c + 0.3;
  float det = cov_a * cov_c - cov_b * cov_b;
  if (!(det > 0.0) || isinf(det)) { cull(gi); return; }
  float opacity = splats.v[o + 3u];
  if ((pc.flags & EXG_FLAG_ANTIALIASED) != 0u) opacity *= sqrt(max(0.000025, det_raw / det));
  // A splat below 1/255 never passes the alpha test.
  if (!(opacity >= 1.0 / 255.0)) { cull(gi); return; }
  float det_inv = 1.0 / det;
  vec3 conic = vec3(cov_c * det_inv, -cov_b * det_inv, cov_a * det_inv);
  if (any(isinf(conic)) || any(isnan(conic))) { cull(gi); return; }

  // The reference's tile rectangle of radius ceil(3 sqrt(lambda_max)).
  float mid = 0.5 * (cov_a + cov_c);
  float disc = sqrt(max(0.1, mid * mid - det));
  float radius = ceil(3.0 * sqrt(max(mid + disc, mid - disc)));
  int gx = int((pc.width + 15u) / 16u), gy = int((pc.height + 15u) / 16u);
  ivec2 tmin = ivec2(tile_bound((mean.x - radius) / 16.0, gx), tile_bound((mean.y - radius) / 16.0, gy));
  ivec2 tmax = ivec2(tile_bound((mean.x + radius + 15.0) / 16.0, gx), tile_bound((mean.y + radius + 15.0) / 16.0, gy));
  if ((tmax.x - tmin.x) * (tmax.y - tmin.y) == 0 || any(isnan(mean)) || any(isinf(mean))) { cull(gi); return; }

  // Footprint: the ellipse where opacity * exp(power) reaches 1/255, along the
  // eigenvectors of cov2d, plus a tenth of a pixel against rounding at its edge.
  float root = sqrt(max(0.0, mid * mid - det));
  float l1 = mid + root, l2 = max(mid - root, 0.0);
  vec2 e1 = abs(cov_b) > 1e-12 ? normalize(vec2(cov_b, l1 - cov_a)) : (cov_a >= cov_c ? vec2(1, 0) : vec2(0, 1));
  float k = sqrt(max(0.0, 2.0 * log(255.0 * opacity)));
  vec2 axis1 = e1 * (k * sqrt(l1) + 0.1);
  float axis2 = k * sqrt(l2) + 0.1;

  float depth = pc.zfar * (pv.z - pc.znear) / (pv.z * (pc.zfar - pc.znear));
  if ((pc.flags & EXG_FLAG_REVERSE_Z) != 0u) depth = 1.0 - depth;
  depth = clamp(depth, 0.0, 1.0);

  // Direction in object space (the placement moves the camera, not the SH).
  vec3 dir = normalize(p - pc.campos.xyz);
  vec3 color = sh_color(o + EXG_SPLAT_HEADER_FLOATS,  pc.sh_degree, dir);
  outp.p[gi] = Projected(vec4(mean, depth, min(opacity, 1.0)), vec4(conic, axis2), vec4(color, 0.0),
                         vec4(axis1, float(tmin.x + 2048 * tmin.y), float(tmax.x + 2048 * tmax.y)));
}
