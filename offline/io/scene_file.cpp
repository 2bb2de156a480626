#include <cctype>
#include <cstring>

#include "io/scene_io.h"
#include "util/file.h"

namespace exg::io {

const char* scene_format_name(SceneFormat f) {
  switch (f) {
    case SceneFormat::ply: return "ply";
    case SceneFormat::compressed_ply: return "compressed-ply (PlayCanvas)";
    case SceneFormat::splat: return "splat";
    case SceneFormat::spz: return "spz";
    case SceneFormat::gltf: return "gltf (KHR_gaussian_splatting)";
    case SceneFormat::sog: return "sog (PlayCanvas, bundled)";
    case SceneFormat::sog_meta: return "sog (PlayCanvas, meta.json)";
    case SceneFormat::unknown: break;
  }
  return "unknown";
}

static bool ends_with(const std::string& s, const char* suffix) {
  const size_t n = std::strlen(suffix);
  if (s.size() < n) return false;
  for (size_t i = 0; i < n; ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - n + i])) != suffix[i]) return false;
  return true;
}

SceneFormat detect_scene_format(const uint8_t* data, size_t size, const std::string& name) {
  if (size >= 4 && std::memcmp(data, "ply", 3) == 0 && (data[3] == '\n' || data[3] == '\r')) {
    static const char kChunk[] = "element chunk";
    const size_t scan = size < 4096 ? size : 4096;
    const void* hit = memmem(data, scan, kChunk, sizeof kChunk - 1);
    return hit ? SceneFormat::compressed_ply : SceneFormat::ply;
  }
  if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) return SceneFormat::spz;  // gzip (SPZ v1-v3)
  if (size >= 4 && std::memcmp(data, "NGSP", 4) == 0) return SceneFormat::spz;   // SPZ v4
  if (size >= 4 && std::memcmp(data, "glTF", 4) == 0) return SceneFormat::gltf;  // GLB
  if (size >= 4 && std::memcmp(data, "PK\x03\x04", 4) == 0) return SceneFormat::sog;  // ZIP: bundled SOG
  if (ends_with(name, ".sog")) return SceneFormat::sog;
  if (ends_with(name, "meta.json")) return SceneFormat::sog_meta;
  if (ends_with(name, ".gltf") || ends_with(name, ".glb")) return SceneFormat::gltf;
  if (ends_with(name, ".splat")) return SceneFormat::splat;
  if (ends_with(name, ".spz")) return SceneFormat::spz;
  if (ends_with(name, ".ply")) return SceneFormat::ply;
  return SceneFormat::unknown;
}

Status read_scene_file(const std::string& path, GaussianScene& out, SceneFormat* format_out) {
  out = GaussianScene();
  std::vector<uint8_t> bytes;
  EXG_RETURN_IF_ERROR(read_file_bytes(path, bytes));
  const SceneFormat format = detect_scene_format(bytes.data(), bytes.size(), path);
  if (format_out) *format_out = format;
  switch (format) {
    case SceneFormat::ply:
    case SceneFormat::compressed_ply: return read_ply(bytes.data(), bytes.size(), path, out);
    case SceneFormat::splat: return read_splat(bytes.data(), bytes.size(), path, out);
    case SceneFormat::spz: return read_spz(bytes.data(), bytes.size(), path, out);
    case SceneFormat::gltf: return read_gltf_splats(bytes.data(), bytes.size(), path, out);
    case SceneFormat::sog: return read_sog(bytes.data(), bytes.size(), path, out);
    case SceneFormat::sog_meta: {
      const size_t slash = path.find_last_of('/');
      const std::string folder = slash == std::string::npos ? std::string(".") : path.substr(0, slash ? slash : 1);
      return read_sog_meta(bytes.data(), bytes.size(), path, sog_folder_source(folder), out);
    }
    case SceneFormat::unknown: break;
  }
  if (bytes.empty()) return make_error(StatusCode::malformed, path, "empty file");
  return make_error(StatusCode::unsupported, path,
                    "unknown scene format (expected .ply, .splat, .spz, PlayCanvas compressed .ply or SOG (.sog, meta.json), or glTF .glb/.gltf)");
}

Status write_scene_by_extension(const GaussianScene& scene, const std::string& path) {
  auto ends_with = [&path](const char* ext) {
    const size_t n = std::strlen(ext);
    return path.size() > n && path.compare(path.size() - n, n, ext) == 0;
  };
  if (ends_with(".spz")) return write_spz_file(scene, path);
  if (ends_with(".glb")) return write_gltf_splats_file(scene, path);
  if (ends_with(".compressed.ply")) return write_compressed_ply_file(scene, path);
  return write_ply_file(scene, path);
}

}  // namespace exg::io
