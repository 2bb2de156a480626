#include "cli/volume_spec.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iterator>
#include <vector>

#include "generate/gca/bundle_weights.h"
#include "grid/conditioning.h"
#include "io/gltf_mesh.h"
#include "io/scene_io.h"
#include "select/region.h"

namespace exg::cli {

namespace {

// The six numbers of a `PREFIX:x0,y0,z0,x1,y1,z1` box.
Status parse_box(const std::string& spec, size_t prefix, std::vector<float>& v) {
  const std::string name = spec.substr(0, prefix);
  size_t pos = prefix;
  while (pos <= spec.size()) {
    size_t comma = spec.find(',', pos);
    if (comma == std::string::npos) comma = spec.size();
    char* end = nullptr;
    const std::string tok = spec.substr(pos, comma - pos);
    v.push_back(std::strtof(tok.c_str(), &end));
    if (tok.empty() || *end != '\0') return Status(StatusCode::invalid_argument, "--volume " + name + " '" + tok + "' is not a number");
    pos = comma + 1;
  }
  if (v.size() != 6) return Status(StatusCode::invalid_argument, "--volume " + name + "x0,y0,z0,x1,y1,z1 needs 6 numbers");
  return Status();
}

// Another capture's shape: its Gaussians above the bundle's opacity threshold,
// fitted into the canonical cube as the bake fits an exemplar (default region:
// the capture's up axis, its bounding box), then the bake's cell rule.
Status scene_conditioning(const std::string& path, const Bundle& bundle, VoxelSet& cond) {
  GaussianScene scene;
  EXG_RETURN_IF_ERROR(io::read_scene_file(path, scene));
  const float tau = bundle.metadata().opacity_threshold;
  std::vector<uint8_t> kept(scene.size());
  for (size_t i = 0; i < scene.size(); ++i) kept[i] = 1.0f / (1.0f + std::exp(-scene.opacity_logits[i])) > tau;
  Region region;
  EXG_RETURN_IF_ERROR(resolve_region(RegionOptions(), scene, kept, region));
  std::vector<float> points;
  for (size_t i = 0; i < scene.size(); ++i) {
    if (!kept[i]) continue;
    float p[3];
    region.to_canonical.apply(&scene.positions[3 * i], p);
    points.insert(points.end(), p, p + 3);
  }
  const Status st = conditioning_from_points(points, bundle.metadata().coarse_resolution, cond);
  if (!st.ok()) return Status(st.code(), "--volume scene:" + path + ": " + st.message());
  return st;
}

}  // namespace

Status parse_volume(const std::string& spec, const Bundle& bundle, VoxelSet& cond, bool& is_exemplar) {
  const uint32_t coarse = bundle.metadata().coarse_resolution;
  is_exemplar = spec == "exemplar";
  if (is_exemplar) return gca::exemplar_level(bundle, coarse, cond);
  if (spec.rfind("box:", 0) == 0) {
    std::vector<float> v;
    EXG_RETURN_IF_ERROR(parse_box(spec, 4, v));
    return conditioning_from_box(&v[0], &v[3], coarse, cond);
  }
  if (spec.rfind("exemplar-box:", 0) == 0) {  // the exemplar's own coarse cells inside the box
    std::vector<float> v;
    EXG_RETURN_IF_ERROR(parse_box(spec, 13, v));
    VoxelSet exemplar, box;
    EXG_RETURN_IF_ERROR(gca::exemplar_level(bundle, coarse, exemplar));
    EXG_RETURN_IF_ERROR(conditioning_from_box(&v[0], &v[3], coarse, box));
    cond = VoxelSet();
    cond.resolution = coarse;
    std::set_intersection(exemplar.keys.begin(), exemplar.keys.end(), box.keys.begin(), box.keys.end(),
                          std::back_inserter(cond.keys));
    if (cond.keys.empty())
      return Status(StatusCode::invalid_argument, "--volume exemplar-box: the box holds none of the exemplar's " +
                                                      std::to_string(exemplar.size()) + " coarse cells");
    return Status();
  }
  if (spec.rfind("scene:", 0) == 0) return scene_conditioning(spec.substr(6), bundle, cond);
  if (spec.rfind("mesh:", 0) == 0) {
    std::vector<float> positions;
    std::vector<uint32_t> indices;
    EXG_RETURN_IF_ERROR(load_gltf_triangles(spec.substr(5), positions, indices));
    fit_positions_to_canonical(positions, 0.05f);
    return conditioning_from_mesh(positions, indices, MeshFill::surface, coarse, cond);
  }
  return Status(StatusCode::invalid_argument,
                "--volume must be exemplar, box:x0,y0,z0,x1,y1,z1, exemplar-box:x0,y0,z0,x1,y1,z1, mesh:FILE.glb or "
                "scene:FILE (a splat scene: .ply, .splat, .spz, .sog, .glb)");
}

}  // namespace exg::cli
