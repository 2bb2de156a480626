// A level as the sample host sees it: opaque meshes flattened to world space, and
// generation volumes: nodes with extras.excellgen = {"bundle": PATH, "seed": N,
// "volume": "mesh" | "box"}. A volume's mesh (or the unit box [-1, 1]^3) is in
// the node's local frame, which maps to the bundle's canonical cube; the node's
// world transform is the placement.
// An edited volume carries its coarse cells ("cells", written by the host's
// brush; edit.h), which replace its mesh or box; an edited exemplar-scale one
// carries the lattice cells the brush added and removed ("cells_added",
// "cells_removed") on top of its box, band or mesh.
// Exemplar-scale volumes ("scale": "exemplar") keep the capture's own size
// (the level's units are metres, as glTF's): the node's box, in world axes,
// bounds them, and "volume" is "box" (every cell in it), "band" (the top
// surface of the mesh node named by "ground", "band_height" metres deep, over
// the box's plan) or "mesh" (the cells the node's mesh, in world space,
// overlaps or encloses). They are generated in tiles (the host streams them).
// Levels may come from untrusted sources (mods, downloaded maps): the files a
// level names stay inside a root (level_paths.h) and its size is capped
// (LoadLimits); what breaks a rule is refused node by node, the rest loads.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace level {

struct Mat4 {
  std::array<float, 16> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // row-major
  void apply(const float p[3], float out[3]) const;
  void apply_direction(const float v[3], float out[3]) const;
};
Mat4 multiply(const Mat4& a, const Mat4& b);

struct OpaqueVertex {
  float position[3];
  float normal[3];
  float color[3];
};

struct Volume {
  std::string name;        // the node's name (or "node N")
  std::string bundle;      // canonical path, inside the level root
  uint64_t seed = 1;
  bool is_mesh = false;
  Mat4 world;              // node -> world
  std::vector<float> local_positions;  // mesh volumes: node-local vertices (3 each)
  std::vector<uint32_t> indices;
  int node = -1;           // its index in the file's nodes (saving edits writes back to it)
  // "cells": [x, y, z, ...]: coarse cells of the bundle's grid, the conditioning
  // as edited by hand (they replace the mesh or box; the node still places them).
  bool has_cells = false;
  std::vector<uint32_t> cells;
  // "scale": "exemplar": the world box the node's [-1, 1]^3 spans (its axis-aligned
  // bounds); a band's ground is that mesh node's world triangles.
  bool exemplar_scale = false;
  bool is_band = false;
  float box_min[3] = {0, 0, 0}, box_max[3] = {0, 0, 0};
  float band_height = 0;               // metres
  std::string ground;                  // the ground node's name
  std::vector<float> ground_positions;  // world space, 3 per vertex
  std::vector<uint32_t> ground_indices;
  // Brush edits of an exemplar-scale volume ("cells_added", "cells_removed"):
  // lattice cells (metres / cell size, world axes) added to and removed from
  // what its box, band or mesh holds; disjoint, 3 per cell.
  std::vector<int32_t> lattice_added, lattice_removed;
};

// One opaque mesh node: its vertices in `opaque` and its world bounds.
struct MeshNode {
  std::string name;
  size_t first_vertex = 0, vertex_count = 0;
  float min[3] = {0, 0, 0}, max[3] = {0, 0, 0};
};

struct Level {
  std::vector<OpaqueVertex> opaque;  // triangle list, world space
  std::vector<MeshNode> meshes;      // the nodes `opaque` came from, in order
  std::vector<Volume> volumes;
  std::vector<std::string> warnings;  // nodes skipped, each naming the node and why
  float bounds_min[3] = {0, 0, 0}, bounds_max[3] = {0, 0, 0};  // of the opaque meshes and volumes
};

// What a host lets a level do. The defaults suit a level made of a few hundred
// volumes; a host raises them for larger worlds.
struct LoadLimits {
  std::string root;              // bundle and buffer paths stay inside it (empty: the level file's folder)
  size_t max_volumes = 1024;     // volume nodes past this many are refused
  size_t max_nodes = 1u << 20;   // nodes past this many are not visited
};

// Loads a .gltf/.glb level. false with `error` when the file itself cannot be
// read; problems with single nodes go to level.warnings and the rest loads.
bool load_level(const std::string& path, Level& out, std::string& error, const LoadLimits& limits = LoadLimits());
// The same from bytes (.glb or .gltf JSON); paths resolve against `folder`
// (the root, unless limits.root names one).
bool load_level_memory(const uint8_t* bytes, size_t size, const std::string& folder, Level& out, std::string& error,
                       const LoadLimits& limits = LoadLimits());

// The ground's height under (x, z): the highest triangle of a band's ground
// there, else the volume box's floor.
float ground_height(const Volume& volume, float x, float z);

}  // namespace level
