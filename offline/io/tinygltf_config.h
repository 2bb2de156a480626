// tinygltf as the offline tools use it: no images decoded or written (stb_image
// stays out; stb_image_write is image/png.cpp's), its warnings silenced (a
// third-party header). io/gltf_mesh.cpp defines TINYGLTF_IMPLEMENTATION before
// including this; every other user includes it plain, so all agree on the
// configuration.
#pragma once

#define TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wconversion"
#pragma GCC diagnostic ignored "-Wsign-conversion"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wtype-limits"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#include <tiny_gltf.h>
#pragma GCC diagnostic pop

namespace exg::io {

// Images are never needed: this loader accepts and skips them.
inline bool skip_gltf_image(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*,
                            int, void*) {
  return true;
}

}  // namespace exg::io
