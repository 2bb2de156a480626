#include "image/png.h"

#include <cmath>

#include "util/file.h"

#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STBI_WRITE_NO_STDIO
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <stb/stb_image_write.h>
#pragma GCC diagnostic pop

namespace exg {

uint8_t to_unorm8(float v) {
  if (!(v > 0.0f)) return 0;
  if (v >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

std::vector<uint8_t> encode_png(int width, int height, int channels, const uint8_t* pixels) {
  std::vector<uint8_t> out;
  auto sink = [](void* ctx, void* data, int size) {
    auto* v = static_cast<std::vector<uint8_t>*>(ctx);
    const uint8_t* b = static_cast<const uint8_t*>(data);
    v->insert(v->end(), b, b + size);
  };
  if (stbi_write_png_to_func(sink, &out, width, height, channels, pixels, width * channels) == 0) out.clear();
  return out;
}

Status write_png(const std::string& path, int width, int height, int channels, const uint8_t* pixels) {
  if (width <= 0 || height <= 0 || (channels != 3 && channels != 4))
    return make_error(StatusCode::invalid_argument, path, "bad PNG dimensions or channel count");
  const std::vector<uint8_t> bytes = encode_png(width, height, channels, pixels);
  if (bytes.empty()) return make_error(StatusCode::internal, path, "PNG encoding failed");
  return write_file_atomic(path, bytes.data(), bytes.size());
}

}  // namespace exg
