// Readers and writers for the Gaussian scene formats users have. Every reader takes
// the bytes plus a display name (used in error messages: "<name>: <place>: <reason>")
// and either fills `out` completely and returns ok, or returns an error and leaves
// `out` empty. Readers never trust counts in a header: sizes are checked against
// the bytes before anything is allocated.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/status.h"
#include "scene/gaussian_scene.h"

namespace exg::io {

enum class SceneFormat { unknown, ply, compressed_ply, splat, spz, gltf, sog, sog_meta };
const char* scene_format_name(SceneFormat f);

// Guesses the format from the first bytes (PLY magic, gzip/NGSP magic) and the
// file name's extension (.splat has no magic).
SceneFormat detect_scene_format(const uint8_t* data, size_t size, const std::string& name);

// PLY (binary little endian or ASCII). Dispatches to the PlayCanvas compressed
// layout when the header has a `chunk` element.
Status read_ply(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
Status read_compressed_ply(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
Status read_splat(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
// SPZ v1-v3 (gzip) and v4 (zstd streams); converted from RUB to RDF axes.
Status read_spz(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
// glTF 2.0 with KHR_gaussian_splatting, GLB or .gltf with embedded buffers (io/gltf_splats.cpp); scenes get RUB.
Status read_gltf_splats(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
// SOG (PlayCanvas; io/sog_reader.cpp), versions 1 and 2, RDF like PLY. A bundled
// .sog is a ZIP archive holding meta.json and its WebP textures; an unbundled one
// is a meta.json whose textures `files` supplies by their plain names.
using SogFileSource = std::function<Status(const std::string& file, std::vector<uint8_t>& bytes)>;
Status read_sog(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out);
Status read_sog_meta(const uint8_t* meta, size_t size, const std::string& name, const SogFileSource& files,
                     GaussianScene& out);
// Files from `folder` (a meta.json's own folder).
SogFileSource sog_folder_source(const std::string& folder);

// Reads a whole file and dispatches on its format. `format_out` may be null.
Status read_scene_file(const std::string& path, GaussianScene& out, SceneFormat* format_out = nullptr);

// Binary little-endian PLY in the original trainer's property order
// (x y z nx ny nz f_dc_0..2 f_rest_* opacity scale_0..2 rot_0..3, then f_feat_*).
std::vector<uint8_t> encode_ply(const GaussianScene& scene);
Status write_ply_file(const GaussianScene& scene, const std::string& path);

// SPZ writer. version 3 = one gzip stream (what every SPZ loader reads), 4 = zstd
// streams. Positions are 24-bit fixed point with `fractional_bits` (12: 1/4096
// steps, |x| < 2048). Scenes in RDF or unknown axes are converted to SPZ's RUB
// exactly (read_spz converts back); feature channels are dropped.
struct SpzWriteOptions {
  int version = 3;
  int fractional_bits = 12;
};
// Error (invalid_argument) for bad options, an inconsistent scene, or a position
// that does not fit 24 bits (the message names the Gaussian); `out` is then empty.
Status encode_spz(const GaussianScene& scene, const SpzWriteOptions& options, std::vector<uint8_t>& out);
// Same bytes; empty on any error the form above reports (a valid file never is).
std::vector<uint8_t> encode_spz(const GaussianScene& scene, const SpzWriteOptions& options);
Status write_spz_file(const GaussianScene& scene, const std::string& path, const SpzWriteOptions& options = {});

// PlayCanvas compressed PLY (chunks of 256; see compressed_ply_writer.cpp). Keeps
// the Gaussians' order; RDF output; feature channels are dropped. Empty for an
// inconsistent scene.
std::vector<uint8_t> encode_compressed_ply(const GaussianScene& scene);
Status write_compressed_ply_file(const GaussianScene& scene, const std::string& path);

// GLB with KHR_gaussian_splatting: float attributes in glTF's +y-up axes (RDF
// scenes flipped), a COLOR_0 fallback; invalid_argument for an empty scene.
Status encode_gltf_splats(const GaussianScene& scene, std::vector<uint8_t>& out);
Status write_gltf_splats_file(const GaussianScene& scene, const std::string& path);

// Writes the format the path's extension names: .spz, .glb, .compressed.ply, else .ply.
Status write_scene_by_extension(const GaussianScene& scene, const std::string& path);

}  // namespace exg::io
