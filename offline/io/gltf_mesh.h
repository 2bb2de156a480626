// Triangle geometry from a glTF 2.0 file (.glb or .gltf), for voxelising a level
// designer's mesh into GCA conditioning: every TRIANGLES primitive reachable
// from the default scene, with node transforms applied. Materials, textures,
// skins and morph targets are ignored; other primitive modes are skipped.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"

namespace exg {

// positions: 3 floats per vertex (world space of the file); indices: 3 per
// triangle into positions. Errors name the file and, for bad data, the accessor
// or node; both outputs are empty on error (and on a file without triangles,
// which is an error too).
Status load_gltf_triangles(const std::string& path, std::vector<float>& positions, std::vector<uint32_t>& indices);

}  // namespace exg
