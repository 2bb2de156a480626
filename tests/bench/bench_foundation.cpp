// Foundation benchmark: load time of the shared plant in each format, and the
// CPU reference render at 1280x720 with 1 and 2 threads. Prints `name: value`
// lines (median of repeated runs). Not part of the test suite. Only .splat and
// .ply exist as shared files (their times include reading the file); the SPZ and
// compressed PLY versions are encoded here and decoded from memory.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "io/scene_io.h"
#include "reference/raster/cpu_rasterizer.h"
#include "reference/raster/orbit_views.h"
#include "util/file.h"
#include "support/bench_timer.h"
#include "util/thread_pool.h"

using namespace exg;
using test::median_ms;

namespace {



// Median decode time of an in-memory file; false if it does not decode.
bool time_decode(const char* label, const std::vector<uint8_t>& bytes,
                 Status (*read)(const uint8_t*, size_t, const std::string&, GaussianScene&)) {
  if (bytes.empty()) return false;
  GaussianScene s;
  bool ok = true;
  const double ms = median_ms(7, [&] { ok = ok && read(bytes.data(), bytes.size(), label, s).ok(); });
  if (!ok) return false;
  std::printf("load_ms %s: %.2f (%zu splats, %zu bytes, decoded from memory, no file read)\n", label, ms, s.size(),
              bytes.size());
  return true;
}

}  // namespace

int main() {
  const std::string dir = std::string(EXG_SHARED_DATA) + "/exemplars/plant/";
  GaussianScene scene;
  for (const char* file : {"plant.splat", "plant.ply"}) {
    std::vector<uint8_t> bytes;
    if (!read_file_bytes(dir + file, bytes).ok()) {
      std::fprintf(stderr, "cannot read %s\n", file);
      return 1;
    }
    // The PLY is also decoded as ASCII to show the text path's cost.
    const double ms = median_ms(7, [&] {
      GaussianScene s;
      if (!io::read_scene_file(dir + file, s).ok()) std::abort();
      scene = std::move(s);
    });
    std::printf("load_ms %s: %.2f (%zu splats, %zu bytes, file read included)\n", file, ms, scene.size(), bytes.size());
  }
  const std::vector<uint8_t> ply = io::encode_ply(scene);
  std::printf("encode_ply_bytes: %zu\n", ply.size());
  // The plant from plant.ply (the last one loaded) in the two compressed formats.
  std::vector<uint8_t> spz3, spz4, cply;
  const double enc3 = median_ms(3, [&] { spz3 = io::encode_spz(scene, io::SpzWriteOptions{3, 12}); });
  const double enc4 = median_ms(3, [&] { spz4 = io::encode_spz(scene, io::SpzWriteOptions{4, 12}); });
  const double encc = median_ms(3, [&] { cply = io::encode_compressed_ply(scene); });
  std::printf("encode_ms spz v3: %.1f, spz v4: %.1f, compressed ply: %.1f\n", enc3, enc4, encc);
  if (!time_decode("plant.spz (v3, gzip)", spz3, io::read_spz) ||
      !time_decode("plant.spz (v4, zstd)", spz4, io::read_spz) ||
      !time_decode("plant.compressed.ply", cply, io::read_ply)) {
    std::fprintf(stderr, "encode/decode of the plant failed\n");
    return 1;
  }

  const Camera cam = orbit_view(robust_bounds(scene), scene.axes, 0, 1280, 720);
  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    const Parallel par = pool.parallel();
    RasterSettings settings;
    Image image;
    const double ms = median_ms(5, [&] {
      if (!render_reference(scene, cam, settings, par, image).ok()) std::abort();
    });
    std::printf("render_ms threads=%d 1280x720 view 0: %.1f\n", threads, ms);
  }
  return 0;
}
