// Load-time generation of every volume of a level through the C API: bundles
// loaded once each, conditioning from the volume's box or mesh in its node frame,
// the node's transform as the placement, all volumes in parallel on the host's
// threads. A volume that fails is reported with its node's name; the rest load.
#pragma once

#include <excellgen/excellgen.h>

#include <map>
#include <string>
#include <vector>

#include "level.h"

namespace host {

// The last message the SDK logged on this thread (the host's logger records it),
// so a failure can be reported with its reason next to the volume's name.
inline thread_local std::string last_sdk_message;

struct VolumeResult {
  std::string name;
  std::string error;          // empty on success
  exg_splats* splats = nullptr;
  size_t count = 0;
  double ms = 0;
  double inside = 0;          // fraction of splat centres inside the placed volume (+ one coarse cell)
  uint32_t conditioning_cells = 0;
};

struct GenerationOptions {
  unsigned threads = 2;
  bool exact = false;         // the sample host's default is the fast search (load time)
  uint64_t seed_offset = 0;   // added to every volume's seed (regenerate with new seeds)
  int only = -1;              // >= 0: regenerate just that volume, keep the other results
  // Coarse conditioning cells over all volumes (a full volume of a 16^3 grid
  // is 4,096; the sample level, 5,024): volumes past it are refused, in node order.
  size_t max_level_cells = 65536;
};

class Generator {
 public:
  explicit Generator(exg_context* ctx) : ctx_(ctx) {}
  ~Generator();
  Generator(const Generator&) = delete;
  Generator& operator=(const Generator&) = delete;

  // Loads (and prepares) every bundle the level's volumes name, once each;
  // generate() does it too, this lets a host time the two apart.
  void load_bundles(const level::Level& level);
  // Generates every volume; results[i] is level.volumes[i]. Exemplar-scale
  // volumes are streamed (streaming.h), not generated here: their results stay empty.
  void generate(const level::Level& level, const GenerationOptions& options, std::vector<VolumeResult>& results);
  // Coarse cells of a volume's conditioning, in world space (centres), for display.
  std::vector<float> conditioning_centres(const level::Volume& volume, float& cell_size);
  // A volume's conditioning as coarse cells of its bundle's grid (3 per cell)
  // and that grid's resolution; false with the reason.
  bool conditioning_cells(const level::Volume& volume, std::vector<uint32_t>& cells, uint32_t& resolution,
                          std::string& error);
  // A bundle by its level path, loaded once (nullptr with the reason).
  exg_bundle* bundle(const std::string& path, std::string& error);

 private:
  exg_context* ctx_;
  std::map<std::string, exg_bundle*> bundles_;
  std::map<std::string, std::string> bundle_errors_;
};

// The volume's placement (rotation, translation, largest axis scale) and the
// remaining per-axis scale that the conditioning takes (<= 1).
void placement_of(const level::Mat4& world, exg_placement& placement, float axis_scale[3], bool& mirrored);

}  // namespace host
