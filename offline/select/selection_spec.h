// A selection of a capture's Gaussians as a reusable, inspectable file (issue 15):
// how to cluster, then steps applied in order, each keeping (intersect), dropping
// (subtract) or adding (union) a set given as clusters or as a region primitive
// in the capture's own coordinates. `excellgen select --selection` previews and
// exports it, `excellgen bake --selection` bakes exactly what it selects.
//
//   {
//     "excellgen_selection": 1,
//     "clustering": {"clusters": 10, "iterations": 10, "seed": 1, "smooth_radius": 2},
//     "start": "all",                                   // or "none"
//     "steps": [
//       {"op": "keep", "clusters": [1, 4, 7]},
//       {"op": "drop", "box": {"min": [-1, 0.2, -1], "max": [1, 1, 1]}},
//       {"op": "add",  "sphere": {"center": [0, 0, 0], "radius": 0.1}},
//       {"op": "drop", "half_space": {"point": [0, 0.22, 0], "normal": [0, 1, 0]}}
//     ]
//   }
// A region holds the points p with min <= p <= max (box), |p - center| <= radius
// (sphere), (p - point) . normal >= 0 (half_space). Gaussians are tested by
// their centre. Unknown keys, missing values and out-of-range numbers are errors
// that name the file, the step and the key.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/status.h"
#include "scene/gaussian_scene.h"
#include "select/kmeans.h"
#include "select/selection_features.h"

namespace exg {

enum class SelectionOp { keep, drop, add };

struct SelectionRegion {
  enum class Kind { box, sphere, half_space } kind = Kind::box;
  float a[3] = {0, 0, 0};  // box min, sphere centre, plane point
  float b[3] = {0, 0, 0};  // box max, plane normal
  float radius = 0;
  bool contains(const float p[3]) const;
};

struct SelectionStep {
  SelectionOp op = SelectionOp::keep;
  bool by_clusters = true;
  std::vector<uint32_t> clusters;  // when by_clusters
  SelectionRegion region;          // otherwise
};

struct SelectionSpec {
  KMeansOptions clustering;
  SelectionFeatureOptions features;
  bool start_all = true;
  std::vector<SelectionStep> steps;
};

// "keep", "drop", "add"; "box", "sphere", "half_space" (the file's words).
const char* selection_op_name(SelectionOp op);
const char* region_kind_name(SelectionRegion::Kind kind);

// Parses the JSON text; `origin` (a file name) starts every error message.
Status parse_selection_spec(const std::string& text, const std::string& origin, SelectionSpec& out);
Status read_selection_file(const std::string& path, SelectionSpec& out);
// The JSON text parse_selection_spec reads back to the same spec.
std::string selection_spec_json(const SelectionSpec& spec);

// Cluster ids the steps name must exist: invalid_argument naming the step and
// the cluster otherwise.
Status check_selection_clusters(const SelectionSpec& spec, uint32_t clusters);

// Applies the steps to every Gaussian (cluster_of: one cluster per Gaussian).
// `changed`, when given, receives how many Gaussians each step flipped.
std::vector<uint8_t> apply_selection(const SelectionSpec& spec, const GaussianScene& scene,
                                     const std::vector<uint32_t>& cluster_of, std::vector<size_t>* changed = nullptr);

}  // namespace exg
