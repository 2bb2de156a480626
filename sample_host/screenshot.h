// Cameras and pictures for the sample host: an orbit/fly camera turned into the
// SDK's exg_view and the matching clip matrix for the host's meshes, and an
// atomic PNG writer.
#pragma once

#include <excellgen/excellgen_vulkan.h>

#include <cstdint>
#include <string>
#include <vector>

namespace host {

struct CameraPose {
  float eye[3] = {0, 0, 0};
  float target[3] = {0, 0, -1};
  float fov_y = 0.9f;  // radians
  float znear = 0.05f, zfar = 500.0f;
};

// How much the renderer draws: levels of detail and a splat budget (exg_view).
struct Detail {
  float lod_pixels = EXG_SUGGESTED_LOD_PIXELS;  // 0: full detail always
  uint32_t splat_budget = 0;                    // 0: no limit
};

// An orbit around `centre`: yaw and pitch in degrees, distance in world units.
CameraPose orbit_pose(const float centre[3], float yaw_deg, float pitch_deg, float distance);
exg_view make_view(const CameraPose& pose, uint32_t width, uint32_t height, const Detail& detail = Detail{});
// Row-major world -> clip matching the splat renderer (Vulkan NDC, depth zfar (z - n) / (z (f - n))).
void view_projection(const exg_view& view, float out[16]);
// Writes RGBA8 (top row first) as an RGB PNG via a temporary file and rename.
bool write_png_atomic(const std::string& path, uint32_t width, uint32_t height, const std::vector<uint8_t>& rgba,
                      std::string& error);

}  // namespace host
