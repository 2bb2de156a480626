#include "screenshot.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb/stb_image_write.h>

namespace host {

CameraPose orbit_pose(const float c[3], float yaw_deg, float pitch_deg, float distance) {
  CameraPose p;
  const float yaw = yaw_deg * 3.14159265f / 180.0f, pitch = pitch_deg * 3.14159265f / 180.0f;
  p.eye[0] = c[0] + distance * std::cos(pitch) * std::sin(yaw);
  p.eye[1] = c[1] + distance * std::sin(pitch);
  p.eye[2] = c[2] + distance * std::cos(pitch) * std::cos(yaw);
  std::memcpy(p.target, c, sizeof p.target);
  p.znear = std::fmax(0.01f, distance * 0.01f);
  p.zfar = distance * 10.0f;
  return p;
}

exg_view make_view(const CameraPose& pose, uint32_t width, uint32_t height, const Detail& detail) {
  exg_view v;
  std::memset(&v, 0, sizeof v);
  v.struct_size = sizeof v;
  v.lod_pixels = detail.lod_pixels;
  v.splat_budget = detail.splat_budget;
  v.width = width, v.height = height;
  v.fy = 0.5f * static_cast<float>(height) / std::tan(0.5f * pose.fov_y);
  v.fx = v.fy;
  v.cx = 0.5f * static_cast<float>(width) - 0.5f;
  v.cy = 0.5f * static_cast<float>(height) - 0.5f;
  // Camera rows: right, down, forward (world +y is up).
  float f[3] = {pose.target[0] - pose.eye[0], pose.target[1] - pose.eye[1], pose.target[2] - pose.eye[2]};
  float n = std::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
  for (float& x : f) x /= n;
  const float up[3] = {0, 1, 0};
  float r[3] = {f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]};
  n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  if (n < 1e-6f) r[0] = 1, r[1] = 0, r[2] = 0, n = 1;
  for (float& x : r) x /= n;
  const float d[3] = {f[1] * r[2] - f[2] * r[1], f[2] * r[0] - f[0] * r[2], f[0] * r[1] - f[1] * r[0]};
  for (int i = 0; i < 3; ++i) v.rotation[i] = r[i], v.rotation[3 + i] = d[i], v.rotation[6 + i] = f[i];
  for (int i = 0; i < 3; ++i)
    v.translation[i] = -(v.rotation[3 * i] * pose.eye[0] + v.rotation[3 * i + 1] * pose.eye[1] + v.rotation[3 * i + 2] * pose.eye[2]);
  v.znear = pose.znear;
  v.zfar = pose.zfar;
  v.max_sh_degree = 3;
  return v;
}

void view_projection(const exg_view& v, float out[16]) {
  const float W = static_cast<float>(v.width), H = static_cast<float>(v.height);
  const float n = v.znear, f = v.zfar;
  // clip from camera space: u = fx x/z + cx at pixel centres i, ndc = 2 (u + 0.5) / W - 1.
  const float P[16] = {2 * v.fx / W, 0, (2 * v.cx + 1) / W - 1, 0,
                       0, 2 * v.fy / H, (2 * v.cy + 1) / H - 1, 0,
                       0, 0, f / (f - n), -f * n / (f - n),
                       0, 0, 1, 0};
  float V[16] = {v.rotation[0], v.rotation[1], v.rotation[2], v.translation[0],
                 v.rotation[3], v.rotation[4], v.rotation[5], v.translation[1],
                 v.rotation[6], v.rotation[7], v.rotation[8], v.translation[2],
                 0, 0, 0, 1};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      float s = 0;
      for (int k = 0; k < 4; ++k) s += P[4 * i + k] * V[4 * k + j];
      out[4 * i + j] = s;
    }
}

bool write_png_atomic(const std::string& path, uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba,
                      std::string& error) {
  std::vector<uint8_t> rgb(static_cast<size_t>(width) * height * 3);
  for (size_t p = 0; p < rgb.size() / 3; ++p)
    for (int c = 0; c < 3; ++c) rgb[3 * p + c] = rgba[4 * p + c];
  const std::string tmp = path + ".tmp";
  if (!stbi_write_png(tmp.c_str(), static_cast<int>(width), static_cast<int>(height), 3, rgb.data(), static_cast<int>(width) * 3)) {
    error = path + ": cannot write the PNG";
    return false;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    error = path + ": cannot move the PNG into place";
    return false;
  }
  return true;
}

}  // namespace host
