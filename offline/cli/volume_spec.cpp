#include "cli/volume_spec.h"

#include <cstdlib>
#include <vector>

#include "generate/gca/bundle_weights.h"
#include "grid/conditioning.h"
#include "io/gltf_mesh.h"

namespace exg::cli {

Status parse_volume(const std::string& spec, const Bundle& bundle, VoxelSet& cond, bool& is_exemplar) {
  const uint32_t coarse = bundle.metadata().coarse_resolution;
  is_exemplar = spec == "exemplar";
  if (is_exemplar) return gca::exemplar_level(bundle, coarse, cond);
  if (spec.rfind("box:", 0) == 0) {
    std::vector<float> v;
    size_t pos = 4;
    while (pos <= spec.size()) {
      size_t comma = spec.find(',', pos);
      if (comma == std::string::npos) comma = spec.size();
      char* end = nullptr;
      const std::string tok = spec.substr(pos, comma - pos);
      v.push_back(std::strtof(tok.c_str(), &end));
      if (tok.empty() || *end != '\0') return Status(StatusCode::invalid_argument, "--volume box: '" + tok + "' is not a number");
      pos = comma + 1;
    }
    if (v.size() != 6) return Status(StatusCode::invalid_argument, "--volume box:x0,y0,z0,x1,y1,z1 needs 6 numbers");
    return conditioning_from_box(&v[0], &v[3], coarse, cond);
  }
  if (spec.rfind("mesh:", 0) == 0) {
    std::vector<float> positions;
    std::vector<uint32_t> indices;
    EXG_RETURN_IF_ERROR(load_gltf_triangles(spec.substr(5), positions, indices));
    fit_positions_to_canonical(positions, 0.05f);
    return conditioning_from_mesh(positions, indices, MeshFill::surface, coarse, cond);
  }
  return Status(StatusCode::invalid_argument, "--volume must be exemplar, box:x0,y0,z0,x1,y1,z1 or mesh:FILE.glb");
}

}  // namespace exg::cli
