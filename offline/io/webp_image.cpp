#include "io/webp_image.h"

#include <webp/decode.h>

namespace exg::io {

Status decode_webp_rgba(const uint8_t* data, size_t size, const std::string& name, RgbaImage& out) {
  out = RgbaImage();
  int width = 0, height = 0;
  if (!data || !WebPGetInfo(data, size, &width, &height) || width <= 0 || height <= 0)
    return make_error(StatusCode::malformed, name, "not a WebP image (or its header is damaged)");
  const uint64_t pixels = uint64_t(width) * uint64_t(height);
  if (pixels > kMaxWebpPixels)
    return make_error(StatusCode::unsupported, name,
                      "WebP image of " + std::to_string(width) + "x" + std::to_string(height) + " is too large");
  out.rgba.resize(pixels * 4);
  const int stride = width * 4;
  if (!WebPDecodeRGBAInto(data, size, out.rgba.data(), out.rgba.size(), stride)) {
    out = RgbaImage();
    return make_error(StatusCode::malformed, name, "WebP image data is damaged or truncated");
  }
  out.width = uint32_t(width);
  out.height = uint32_t(height);
  return Status();
}

}  // namespace exg::io
