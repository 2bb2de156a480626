// WebP images decoded to 8-bit RGBA through libwebp (SOG's textures).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg::io {

struct RgbaImage {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba;  // width * height * 4, row-major, top row first
};

// malformed (prefixed with `name`) when the bytes are not a decodable WebP image;
// images over kMaxWebpPixels are refused before anything is allocated.
constexpr uint64_t kMaxWebpPixels = uint64_t{1} << 26;  // 256 MiB decoded; more texels than kMaxSplats needs
Status decode_webp_rgba(const uint8_t* data, size_t size, const std::string& name, RgbaImage& out);

}  // namespace exg::io
