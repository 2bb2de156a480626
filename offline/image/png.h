// PNG output for renders and previews (stb_image_write), written atomically.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg {

// channels: 3 (RGB) or 4 (RGBA), 8 bits each, rows top to bottom.
Status write_png(const std::string& path, int width, int height, int channels, const uint8_t* pixels);
// Encodes into memory (for tests and for callers that store images elsewhere).
std::vector<uint8_t> encode_png(int width, int height, int channels, const uint8_t* pixels);
// Float [0,1] -> 8 bits, rounding to nearest, clamped.
uint8_t to_unorm8(float v);

}  // namespace exg
