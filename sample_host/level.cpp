#include "level.h"

#include <cmath>
#include <cstring>

#include <tiny_gltf.h>

#include "level_paths.h"

namespace level {

void Mat4::apply(const float p[3], float out[3]) const {
  for (int r = 0; r < 3; ++r) out[r] = m[4 * r] * p[0] + m[4 * r + 1] * p[1] + m[4 * r + 2] * p[2] + m[4 * r + 3];
}

void Mat4::apply_direction(const float v[3], float out[3]) const {
  for (int r = 0; r < 3; ++r) out[r] = m[4 * r] * v[0] + m[4 * r + 1] * v[1] + m[4 * r + 2] * v[2];
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 r;
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      float s = 0;
      for (int k = 0; k < 4; ++k) s += a.m[4 * i + k] * b.m[4 * k + j];
      r.m[4 * i + j] = s;
    }
  return r;
}

namespace {

Mat4 node_matrix(const tinygltf::Node& n) {
  Mat4 out;
  if (n.matrix.size() == 16) {  // glTF stores column-major
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) out.m[4 * r + c] = static_cast<float>(n.matrix[4 * c + r]);
    return out;
  }
  double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
  for (size_t i = 0; i < 3 && i < n.translation.size(); ++i) t[i] = n.translation[i];
  for (size_t i = 0; i < 4 && i < n.rotation.size(); ++i) q[i] = n.rotation[i];
  for (size_t i = 0; i < 3 && i < n.scale.size(); ++i) s[i] = n.scale[i];
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  const double R[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                       2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                       2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.m[4 * r + c] = static_cast<float>(R[3 * r + c] * s[c]);
    out.m[4 * r + 3] = static_cast<float>(t[r]);
  }
  return out;
}

// Float vec3 accessor -> 3 floats per element; false if the accessor is not that.
bool read_vec3(const tinygltf::Model& m, int index, std::vector<float>& out) {
  if (index < 0 || static_cast<size_t>(index) >= m.accessors.size()) return false;
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  if (a.type != TINYGLTF_TYPE_VEC3 || a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || a.bufferView < 0 ||
      static_cast<size_t>(a.bufferView) >= m.bufferViews.size())
    return false;
  const tinygltf::BufferView& v = m.bufferViews[static_cast<size_t>(a.bufferView)];
  if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= m.buffers.size()) return false;
  const std::vector<unsigned char>& data = m.buffers[static_cast<size_t>(v.buffer)].data;
  const size_t stride = v.byteStride ? v.byteStride : 12;
  const size_t start = v.byteOffset + a.byteOffset;
  if (a.count > 0 && (start + (a.count - 1) * stride + 12 > data.size() || start + (a.count - 1) * stride + 12 > v.byteOffset + v.byteLength))
    return false;
  out.resize(3 * a.count);
  for (size_t i = 0; i < a.count; ++i) std::memcpy(&out[3 * i], &data[start + i * stride], 12);
  return true;
}

bool read_indices(const tinygltf::Model& m, int index, size_t vertex_count, std::vector<uint32_t>& out) {
  if (index < 0) {  // non-indexed
    out.resize(vertex_count);
    for (size_t i = 0; i < vertex_count; ++i) out[i] = static_cast<uint32_t>(i);
    return true;
  }
  if (static_cast<size_t>(index) >= m.accessors.size()) return false;
  const tinygltf::Accessor& a = m.accessors[static_cast<size_t>(index)];
  if (a.type != TINYGLTF_TYPE_SCALAR || a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= m.bufferViews.size())
    return false;
  const tinygltf::BufferView& v = m.bufferViews[static_cast<size_t>(a.bufferView)];
  if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= m.buffers.size()) return false;
  size_t size = 0;
  if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) size = 1;
  else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) size = 2;
  else if (a.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) size = 4;
  else return false;
  const std::vector<unsigned char>& data = m.buffers[static_cast<size_t>(v.buffer)].data;
  const size_t stride = v.byteStride ? v.byteStride : size;
  const size_t start = v.byteOffset + a.byteOffset;
  if (a.count > 0 && start + (a.count - 1) * stride + size > data.size()) return false;
  out.resize(a.count);
  for (size_t i = 0; i < a.count; ++i) {
    uint32_t x = 0;
    std::memcpy(&x, &data[start + i * stride], size);
    if (x >= vertex_count) return false;
    out[i] = x;
  }
  return true;
}

// Triangles of a mesh in node-local space; false with a reason when unreadable.
bool mesh_triangles(const tinygltf::Model& m, int mesh, std::vector<float>& positions, std::vector<uint32_t>& indices,
                    std::vector<std::array<float, 3>>* colors, std::string& why) {
  if (mesh < 0 || static_cast<size_t>(mesh) >= m.meshes.size()) return why = "mesh index out of range", false;
  for (const tinygltf::Primitive& p : m.meshes[static_cast<size_t>(mesh)].primitives) {
    if (p.mode != TINYGLTF_MODE_TRIANGLES && p.mode != -1) continue;
    auto it = p.attributes.find("POSITION");
    std::vector<float> pos;
    std::vector<uint32_t> idx;
    if (it == p.attributes.end() || !read_vec3(m, it->second, pos)) return why = "a primitive has no readable float POSITION", false;
    if (!read_indices(m, p.indices, pos.size() / 3, idx) || idx.size() % 3 != 0)
      return why = "a primitive's indices are unreadable or out of range", false;
    std::array<float, 3> color{0.6f, 0.6f, 0.6f};
    if (p.material >= 0 && static_cast<size_t>(p.material) < m.materials.size()) {
      const std::vector<double>& f = m.materials[static_cast<size_t>(p.material)].pbrMetallicRoughness.baseColorFactor;
      if (f.size() >= 3) color = {static_cast<float>(f[0]), static_cast<float>(f[1]), static_cast<float>(f[2])};
    }
    const uint32_t base = static_cast<uint32_t>(positions.size() / 3);
    positions.insert(positions.end(), pos.begin(), pos.end());
    for (uint32_t i : idx) indices.push_back(base + i);
    if (colors)
      for (size_t t = 0; t < idx.size() / 3; ++t) colors->push_back(color);
  }
  return true;
}

// "cells": a flat array of whole numbers, 3 per cell, each in 0..65535 (the SDK
// checks them against the bundle's grid), at most 2^21 cells.
bool parse_cells(const tinygltf::Value& c, std::vector<uint32_t>& out, std::string& why) {
  if (!c.IsArray()) return why = "extras.excellgen.cells must be an array of cell coordinates (x, y, z, ...)", false;
  const size_t n = c.ArrayLen();
  if (n == 0 || n % 3 != 0 || n > 3 * (size_t(1) << 21))
    return why = "extras.excellgen.cells must hold 1..2097152 cells of 3 coordinates each, not " + std::to_string(n) + " numbers", false;
  out.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Value& x = c.Get(static_cast<int>(i));
    const double d = x.IsNumber() ? x.GetNumberAsDouble() : -1;
    if (!(d >= 0 && d <= 65535) || d != std::floor(d))
      return why = "extras.excellgen.cells[" + std::to_string(i) + "] must be a whole number in 0..65535", false;
    out[i] = static_cast<uint32_t>(d);
  }
  return true;
}

// "cells_added" / "cells_removed" (exemplar-scale volumes): lattice cells, 3
// whole numbers each within +-2^22 (the SDK's lattice range), at most 2^21 cells.
bool parse_lattice_cells(const tinygltf::Value& c, const std::string& field, std::vector<int32_t>& out, std::string& why) {
  const std::string f = "extras.excellgen." + field;
  if (!c.IsArray()) return why = f + " must be an array of lattice cell coordinates (x, y, z, ...)", false;
  const size_t n = c.ArrayLen();
  if (n % 3 != 0 || n > 3 * (size_t(1) << 21))
    return why = f + " must hold at most 2097152 cells of 3 coordinates each, not " + std::to_string(n) + " numbers", false;
  out.resize(n);
  const double limit = double(1 << 22);
  for (size_t i = 0; i < n; ++i) {
    const tinygltf::Value& x = c.Get(static_cast<int>(i));
    const double d = x.IsNumber() ? x.GetNumberAsDouble() : limit + 1;
    if (!(d >= -limit && d <= limit) || d != std::floor(d))
      return why = f + "[" + std::to_string(i) + "] must be a whole number in -4194304..4194304", false;
    out[i] = static_cast<int32_t>(d);
  }
  return true;
}

// "scale": "exemplar": the node's box in world axes, and a band's ground and height.
bool parse_exemplar_scale(const tinygltf::Value& e, const std::string& kind, Volume& v, std::string& why) {
  if (kind != "box" && kind != "band" && kind != "mesh")
    return why = "extras.excellgen.volume must be \"box\", \"band\" or \"mesh\" with \"scale\": \"exemplar\", not \"" + kind + "\"", false;
  v.is_band = kind == "band";
  for (int a = 0; a < 3; ++a) v.box_min[a] = 1e30f, v.box_max[a] = -1e30f;
  for (int c = 0; c < 8; ++c) {
    const float p[3] = {c & 1 ? 1.0f : -1.0f, c & 2 ? 1.0f : -1.0f, c & 4 ? 1.0f : -1.0f};
    float w[3];
    v.world.apply(p, w);
    for (int a = 0; a < 3; ++a) v.box_min[a] = std::fmin(v.box_min[a], w[a]), v.box_max[a] = std::fmax(v.box_max[a], w[a]);
  }
  for (int a = 0; a < 3; ++a)
    if (!std::isfinite(v.box_min[a]) || !std::isfinite(v.box_max[a]) || !(v.box_max[a] - v.box_min[a] > 0))
      return why = "the node's box is degenerate or not finite (an exemplar-scale volume is the node's [-1, 1]^3 in world axes)", false;
  if (!v.is_band) return true;
  const tinygltf::Value& ground = e.Get("ground");
  if (!ground.IsString() || ground.Get<std::string>().empty())
    return why = "extras.excellgen.ground must name the mesh node a band stands on", false;
  v.ground = ground.Get<std::string>();
  const tinygltf::Value& height = e.Get("band_height");
  if (!height.IsNumber() || !(height.GetNumberAsDouble() > 0 && height.GetNumberAsDouble() <= 100))
    return why = "extras.excellgen.band_height must be a number of metres in (0, 100]", false;
  v.band_height = static_cast<float>(height.GetNumberAsDouble());
  return true;
}

bool parse_volume(const tinygltf::Model& m, const tinygltf::Node& node, const std::string& name, const std::string& folder,
                  const PathRoot& root, Volume& v, std::string& why) {
  const tinygltf::Value& e = node.extras.Get("excellgen");
  if (!e.IsObject()) return why = "extras.excellgen is not an object", false;
  const tinygltf::Value& bundle = e.Get("bundle");
  if (!bundle.IsString() || bundle.Get<std::string>().empty()) return why = "extras.excellgen.bundle must be a file path", false;
  const tinygltf::Value& seed = e.Get("seed");
  // A whole number in 0..2^31-1: tinygltf keeps JSON integers as int (it wraps larger
  // ones before we see them) and larger numbers as doubles, whose conversion past 2^64
  // is undefined (fuzz_level found 1e26).
  const char* const kSeedRange = "extras.excellgen.seed must be a whole number in 0..2147483647";
  if (seed.IsInt()) {
    if (seed.Get<int>() < 0) return why = kSeedRange, false;
    v.seed = static_cast<uint64_t>(seed.Get<int>());
  } else if (seed.IsNumber()) {
    const double d = seed.Get<double>();
    if (!(d >= 0 && d <= 2147483647.0) || d != std::floor(d)) return why = kSeedRange, false;
    v.seed = static_cast<uint64_t>(d);
  } else if (seed.Type() != tinygltf::NULL_TYPE) {
    return why = "extras.excellgen.seed must be a number", false;
  }
  const tinygltf::Value& scale = e.Get("scale");
  if (scale.Type() != tinygltf::NULL_TYPE) {
    const std::string s = scale.IsString() ? scale.Get<std::string>() : std::string("(not a string)");
    if (s != "exemplar" && s != "node")
      return why = "extras.excellgen.scale must be \"node\" or \"exemplar\", not \"" + s + "\"", false;
    v.exemplar_scale = s == "exemplar";
  }
  const tinygltf::Value& kind = e.Get("volume");
  const std::string k = kind.IsString() ? kind.Get<std::string>() : (node.mesh >= 0 && !v.exemplar_scale ? "mesh" : "box");
  v.name = name;
  if (v.exemplar_scale) {
    if (!parse_exemplar_scale(e, k, v, why)) return false;
  } else if (k != "mesh" && k != "box") {
    return why = "extras.excellgen.volume must be \"mesh\" or \"box\", not \"" + k + "\"", false;
  }
  v.is_mesh = k == "mesh";
  if (e.Has("cells")) {
    if (v.exemplar_scale) return why = "extras.excellgen.cells is for volumes at the node's scale (not \"scale\": \"exemplar\")", false;
    if (!parse_cells(e.Get("cells"), v.cells, why)) return false;
    v.has_cells = true;
  }
  for (const char* field : {"cells_added", "cells_removed"})
    if (e.Has(field)) {
      if (!v.exemplar_scale) return why = std::string("extras.excellgen.") + field + " is for volumes at the exemplar's scale", false;
      std::vector<int32_t>& list = std::string(field) == "cells_added" ? v.lattice_added : v.lattice_removed;
      if (!parse_lattice_cells(e.Get(field), field, list, why)) return false;
    }
  if (v.is_mesh) {
    if (node.mesh < 0) return why = "volume \"mesh\" but the node has no mesh", false;
    if (!mesh_triangles(m, node.mesh, v.local_positions, v.indices, nullptr, why)) return false;
    if (v.indices.empty()) return why = "the volume's mesh has no triangles", false;
  }
  // The path last: every other field is checked (and reported) whatever the file system holds.
  std::string path_why;
  if (!root.resolve(folder, bundle.Get<std::string>(), v.bundle, path_why))
    return why = "bundle \"" + bundle.Get<std::string>() + "\": " + path_why, false;
  return true;
}

void grow(Level& l, const float p[3], bool& first) {
  for (int a = 0; a < 3; ++a) {
    l.bounds_min[a] = first ? p[a] : std::fmin(l.bounds_min[a], p[a]);
    l.bounds_max[a] = first ? p[a] : std::fmax(l.bounds_max[a], p[a]);
  }
  first = false;
}

}  // namespace

namespace {

bool build_level(const tinygltf::Model& m, const std::string& folder, const PathRoot& root, const LoadLimits& limits,
                 Level& out);

// A band's ground: the world triangles of the mesh node it names (any order in
// the file); a band whose ground is missing is skipped, by name.
void resolve_grounds(Level& out) {
  std::vector<Volume> kept;
  for (Volume& v : out.volumes) {
    if (v.is_band) {
      const MeshNode* ground = nullptr;
      for (const MeshNode& n : out.meshes)
        if (n.name == v.ground) ground = &n;
      if (!ground) {
        out.warnings.push_back("volume " + v.name + ": skipped: its ground \"" + v.ground + "\" is not a mesh node of the level");
        continue;
      }
      for (size_t i = 0; i < ground->vertex_count; ++i) {
        const float* p = out.opaque[ground->first_vertex + i].position;
        v.ground_positions.insert(v.ground_positions.end(), p, p + 3);
        v.ground_indices.push_back(static_cast<uint32_t>(i));
      }
    }
    kept.push_back(std::move(v));
  }
  out.volumes = std::move(kept);
}


// tinygltf's file access (external buffers), held to the level root; the
// level file itself is the one file outside that rule. No path expansion
// (tinygltf's default runs wordexp, which expands ~ and $VARIABLES).
struct FsGuard {
  const PathRoot* root;
  std::string level_file;
  std::vector<std::string> refusals;
};
bool guarded_exists(const std::string& path, void* user) {
  FsGuard& g = *static_cast<FsGuard*>(user);
  std::string resolved, why;
  if (path == g.level_file || g.root->check(path, resolved, why)) return true;
  g.refusals.push_back(path + " refused: " + why);
  return false;
}
std::string no_expansion(const std::string& path, void*) { return path; }
bool guarded_read(std::vector<unsigned char>* out, std::string* err, const std::string& path, void* user) {
  FsGuard& g = *static_cast<FsGuard*>(user);
  std::string resolved = path, why;
  if (path != g.level_file && !g.root->check(path, resolved, why)) {
    if (err) *err += path + " refused: " + why + "\n";
    g.refusals.push_back(path + " refused: " + why);
    return false;
  }
  return tinygltf::ReadWholeFile(out, err, resolved, nullptr);
}
bool refuse_writes(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

void guard(tinygltf::TinyGLTF& loader, FsGuard& g) {
  tinygltf::FsCallbacks fs;
  fs.FileExists = guarded_exists;
  fs.ExpandFilePath = no_expansion;
  fs.ReadWholeFile = guarded_read;
  fs.WriteWholeFile = refuse_writes;
  fs.user_data = &g;
  loader.SetFsCallbacks(fs);
}

}  // namespace

bool load_level(const std::string& path, Level& out, std::string& error, const LoadLimits& limits) {
  const std::string folder = folder_of(path);
  const PathRoot root(limits.root.empty() ? (folder.empty() ? "." : folder) : limits.root);
  FsGuard g{&root, path, {}};
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  guard(loader, g);
  std::string err, warn;
  const bool binary = path.size() > 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromFile(&m, &err, &warn, path) : loader.LoadASCIIFromFile(&m, &err, &warn, path);
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!ok) {
    error = path + ": not a readable glTF level" + (err.empty() ? "" : ": " + err);
    for (const std::string& r : g.refusals) error += "; " + r;
    return false;
  }
  return build_level(m, folder, root, limits, out);
}

bool load_level_memory(const uint8_t* bytes, size_t size, const std::string& folder, Level& out, std::string& error,
                       const LoadLimits& limits) {
  const PathRoot root(limits.root.empty() ? (folder.empty() ? "." : folder) : limits.root);
  FsGuard g{&root, std::string(), {}};
  tinygltf::Model m;
  tinygltf::TinyGLTF loader;
  guard(loader, g);
  std::string err, warn;
  const bool binary = size >= 4 && std::memcmp(bytes, "glTF", 4) == 0;
  bool ok = false;
  try {
    ok = binary ? loader.LoadBinaryFromMemory(&m, &err, &warn, bytes, static_cast<unsigned int>(size), folder)
                : loader.LoadASCIIFromString(&m, &err, &warn, reinterpret_cast<const char*>(bytes),
                                             static_cast<unsigned int>(size), folder);
  } catch (const std::exception& e) {
    err = e.what();
  }
  if (!ok) {
    error = "not a readable glTF level" + (err.empty() ? "" : ": " + err);
    for (const std::string& r : g.refusals) error += "; " + r;
    return false;
  }
  return build_level(m, folder, root, limits, out);
}

namespace {

bool build_level(const tinygltf::Model& m, const std::string& folder, const PathRoot& root, const LoadLimits& limits,
                 Level& out) {
  out = Level();
  size_t visited = 0;
  bool first = true;
  // Depth-first over the default scene (or every root), with world matrices.
  std::vector<std::pair<int, Mat4>> stack;
  std::vector<int> roots;
  if (m.defaultScene >= 0 && static_cast<size_t>(m.defaultScene) < m.scenes.size())
    roots = m.scenes[static_cast<size_t>(m.defaultScene)].nodes;
  else if (!m.scenes.empty())
    roots = m.scenes[0].nodes;
  // Pushed in reverse so nodes are visited (and volumes listed) in document order.
  for (auto r = roots.rbegin(); r != roots.rend(); ++r) stack.push_back({*r, Mat4()});
  // glTF nodes form a forest: a node reached twice (a cycle, or a child shared by
  // two parents) is visited once and reported, never expanded again.
  std::vector<char> seen(m.nodes.size(), 0);
  while (!stack.empty()) {
    auto [index, parent] = stack.back();
    stack.pop_back();
    if (index < 0 || static_cast<size_t>(index) >= m.nodes.size()) {
      out.warnings.push_back("node " + std::to_string(index) + ": skipped: no such node");
      continue;
    }
    if (seen[static_cast<size_t>(index)]) {
      out.warnings.push_back("node " + std::to_string(index) + ": skipped: reached twice (the node graph is not a tree)");
      continue;
    }
    seen[static_cast<size_t>(index)] = 1;
    if (++visited > limits.max_nodes) {
      out.warnings.push_back("level: nodes past " + std::to_string(limits.max_nodes) +
                             " not visited (the host's limit on nodes); the first ones loaded");
      break;
    }
    const tinygltf::Node& node = m.nodes[static_cast<size_t>(index)];
    const Mat4 world = multiply(parent, node_matrix(node));
    for (auto c = node.children.rbegin(); c != node.children.rend(); ++c) stack.push_back({*c, world});
    const std::string name = node.name.empty() ? "node " + std::to_string(index) : node.name;
    if (node.extras.Has("excellgen")) {
      Volume v;
      std::string why;
      v.world = world;
      v.node = index;
      if (out.volumes.size() >= limits.max_volumes) {
        out.warnings.push_back("volume " + name + ": refused: the level has more than " +
                               std::to_string(limits.max_volumes) + " volumes (the host's limit)");
        continue;
      }
      if (!parse_volume(m, node, name, folder, root, v, why)) {
        out.warnings.push_back("volume " + name + ": skipped: " + why);
        continue;
      }
      const float corners[2] = {-1, 1};
      for (float x : corners)
        for (float y : corners)
          for (float z : corners) {
            const float p[3] = {x, y, z};
            float w[3];
            world.apply(p, w);
            grow(out, w, first);
          }
      out.volumes.push_back(std::move(v));
      continue;
    }
    if (node.mesh < 0) continue;
    std::vector<float> pos;
    std::vector<uint32_t> idx;
    std::vector<std::array<float, 3>> colors;
    std::string why;
    if (!mesh_triangles(m, node.mesh, pos, idx, &colors, why)) {
      out.warnings.push_back("mesh " + name + ": skipped: " + why);
      continue;
    }
    if (out.opaque.size() + idx.size() > (size_t(1) << 26)) {
      out.warnings.push_back("mesh " + name + ": skipped: the level exceeds 64M opaque vertices");
      continue;
    }
    MeshNode record;
    record.name = name;
    record.first_vertex = out.opaque.size();
    bool first_vertex = true;
    for (size_t t = 0; t < idx.size() / 3; ++t) {
      float w[3][3];
      for (int k = 0; k < 3; ++k) world.apply(&pos[3 * idx[3 * t + static_cast<size_t>(k)]], w[k]);
      const float e1[3] = {w[1][0] - w[0][0], w[1][1] - w[0][1], w[1][2] - w[0][2]};
      const float e2[3] = {w[2][0] - w[0][0], w[2][1] - w[0][1], w[2][2] - w[0][2]};
      float n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
      const float len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (!(len > 0)) continue;
      for (float& c : n) c /= len;
      for (int k = 0; k < 3; ++k) {
        OpaqueVertex v{};
        std::memcpy(v.position, w[k], sizeof v.position);
        std::memcpy(v.normal, n, sizeof v.normal);
        std::memcpy(v.color, colors[t].data(), sizeof v.color);
        out.opaque.push_back(v);
        grow(out, w[k], first);
        for (int a = 0; a < 3; ++a) {
          record.min[a] = first_vertex ? w[k][a] : std::fmin(record.min[a], w[k][a]);
          record.max[a] = first_vertex ? w[k][a] : std::fmax(record.max[a], w[k][a]);
        }
        first_vertex = false;
      }
    }
    record.vertex_count = out.opaque.size() - record.first_vertex;
    if (record.vertex_count) out.meshes.push_back(std::move(record));
  }
  resolve_grounds(out);
  return true;
}

}  // namespace

float ground_height(const Volume& v, float x, float z) {
  float best = -1e30f;
  const std::vector<float>& p = v.ground_positions;
  for (size_t t = 0; t + 2 < v.ground_indices.size(); t += 3) {
    const float* a = &p[3 * v.ground_indices[t]];
    const float* b = &p[3 * v.ground_indices[t + 1]];
    const float* c = &p[3 * v.ground_indices[t + 2]];
    // Barycentric coordinates of (x, z) in the triangle's plan.
    const float det = (b[2] - c[2]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[2] - c[2]);
    if (std::fabs(det) < 1e-12f) continue;
    const float l0 = ((b[2] - c[2]) * (x - c[0]) + (c[0] - b[0]) * (z - c[2])) / det;
    const float l1 = ((c[2] - a[2]) * (x - c[0]) + (a[0] - c[0]) * (z - c[2])) / det;
    const float l2 = 1 - l0 - l1;
    if (l0 < 0 || l1 < 0 || l2 < 0) continue;
    best = std::fmax(best, l0 * a[1] + l1 * b[1] + l2 * c[1]);
  }
  return best > -1e29f ? best : v.box_min[1];
}

}  // namespace level
