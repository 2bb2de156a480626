#include "cli/bundle_info.h"

#include <cstdio>
#include <cstring>


namespace exg::cli {

bool looks_like_bundle(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[4] = {0, 0, 0, 0};
  const size_t got = std::fread(magic, 1, 4, f);
  std::fclose(f);
  return got == 4 && std::memcmp(magic, bundle::kMagic, 4) == 0;
}

void print_bundle_info(const std::string& path, const Bundle& b) {
  const BundleMetadataView& m = b.metadata();
  auto str = [](std::string_view s) { return std::string(s); };
  std::printf("file: %s\n", path.c_str());
  std::printf("format: excellgen bundle v%u.%u\n", b.format_version(), b.minor_version());
  std::printf("bytes: %zu\n", b.size());
  std::printf("source: %s\n", str(m.source_name).c_str());
  std::printf("trained: %s\n", b.trained() ? "yes" : "no");
  std::printf("resolutions: finest %u, fine %u, coarse %u\n", m.finest_resolution, m.fine_resolution,
              m.coarse_resolution);
  for (const VoxelLevelView& l : b.voxel_levels()) std::printf("voxels_%u: %zu\n", l.resolution, l.keys.size());
  std::printf("splats: %u\n", b.bank().count);
  std::printf("sh_degree: %u\n", b.bank().sh_degree);
  std::printf("bytes_per_splat: %.2f\n", static_cast<double>(b.size()) / static_cast<double>(std::max(1u, b.bank().count)));
  std::printf("region: centre [%.6g, %.6g, %.6g], size %.6g, yaw %.6g deg, up [%.3g, %.3g, %.3g]\n",
              m.region_center[0], m.region_center[1], m.region_center[2], m.region_size, m.region_yaw_degrees,
              m.source_up[0], m.source_up[1], m.source_up[2]);
  if (m.metres_per_unit > 0)
    std::printf("physical_scale: %.6g m per source unit; coarse cell %.4g m, fine voxel %.4g m\n", m.metres_per_unit,
                m.coarse_cell_metres(), m.coarse_cell_metres() * m.coarse_resolution / m.fine_resolution);
  else
    std::printf("physical_scale: not recorded (bake --height-m H or --metres-per-unit U)\n");
  std::printf("semantic_features: %s\n", str(m.semantic_source).c_str());
  std::printf("selection: %u clusters, kept", m.kmeans_clusters);
  for (uint32_t c : m.kept_clusters) std::printf(" %u", c);
  std::printf("; %llu of %llu Gaussians selected\n", static_cast<unsigned long long>(m.selected_gaussians),
              static_cast<unsigned long long>(m.source_gaussians));
  if (!m.selection_features.empty()) std::printf("selection_features: %s\n", str(m.selection_features).c_str());
  if (!m.selection.empty()) {
    // The selection file on one line (bundles from before selection files have none).
    std::string line;
    for (char c : m.selection)
      if (c != '\n' && !(c == ' ' && !line.empty() && line.back() == ' ')) line += c;
    std::printf("selection_file: %s\n", line.c_str());
  }
  const std::string credit = str(m.credit);
  if (!credit.empty()) std::printf("credit: %s\n", credit.substr(0, credit.find('\n')).c_str());
}

}  // namespace exg::cli
