// Builds the sample level from the shared data: the CC-BY terrain
// (../shared/data/meshes/terrain.glb) with excellgen volumes of several shapes
// and sizes standing on it (boxes, a long hedge, a sphere and a cone mesh),
// written as one self-contained .gltf (buffers embedded).
//   make_sample_level --terrain terrain.glb --bundle plant.exgb --out level.gltf [--bad-volumes]
// --bad-volumes adds three broken volumes (missing bundle, degenerate mesh, a mesh
// too large for the grid) to test that a level with them still loads.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "level.h"

namespace {

// Appends a mesh (positions, triangle indices) to the model as one buffer; returns its index.
int add_mesh(tinygltf::Model& m, const std::vector<float>& p, const std::vector<uint32_t>& idx, const std::string& name) {
  tinygltf::Buffer buffer;
  buffer.data.resize(p.size() * 4 + idx.size() * 4);
  std::memcpy(buffer.data.data(), p.data(), p.size() * 4);
  std::memcpy(buffer.data.data() + p.size() * 4, idx.data(), idx.size() * 4);
  m.buffers.push_back(buffer);
  const int b = static_cast<int>(m.buffers.size() - 1);
  tinygltf::BufferView pv, iv;
  pv.buffer = b, pv.byteOffset = 0, pv.byteLength = p.size() * 4, pv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
  iv.buffer = b, iv.byteOffset = p.size() * 4, iv.byteLength = idx.size() * 4, iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
  m.bufferViews.push_back(pv);
  m.bufferViews.push_back(iv);
  tinygltf::Accessor pa, ia;
  pa.bufferView = static_cast<int>(m.bufferViews.size() - 2);
  pa.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  pa.count = p.size() / 3;
  pa.type = TINYGLTF_TYPE_VEC3;
  pa.minValues = {1e30, 1e30, 1e30};
  pa.maxValues = {-1e30, -1e30, -1e30};
  for (size_t i = 0; i < p.size(); ++i) {
    pa.minValues[i % 3] = std::fmin(pa.minValues[i % 3], p[i]);
    pa.maxValues[i % 3] = std::fmax(pa.maxValues[i % 3], p[i]);
  }
  ia.bufferView = static_cast<int>(m.bufferViews.size() - 1);
  ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  ia.count = idx.size();
  ia.type = TINYGLTF_TYPE_SCALAR;
  m.accessors.push_back(pa);
  m.accessors.push_back(ia);
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = static_cast<int>(m.accessors.size() - 2);
  prim.indices = static_cast<int>(m.accessors.size() - 1);
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh mesh;
  mesh.name = name;
  mesh.primitives.push_back(prim);
  m.meshes.push_back(mesh);
  return static_cast<int>(m.meshes.size() - 1);
}

// A closed surface of revolution about y in [-1, 1]^3: radius(t) for t = 0 (bottom) .. 1 (top).
template <class F>
void revolve(F radius, std::vector<float>& p, std::vector<uint32_t>& idx) {
  const int rings = 10, segments = 16;
  for (int r = 0; r <= rings; ++r) {
    const float t = static_cast<float>(r) / rings;
    for (int s = 0; s < segments; ++s) {
      const float a = 6.2831853f * static_cast<float>(s) / segments;
      p.insert(p.end(), {radius(t) * std::cos(a), -0.95f + 1.9f * t, radius(t) * std::sin(a)});
    }
  }
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const uint32_t a = static_cast<uint32_t>(r * segments + s), b = static_cast<uint32_t>(r * segments + (s + 1) % segments);
      const uint32_t c = a + segments, d = b + segments;
      idx.insert(idx.end(), {a, b, c, b, d, c});
    }
}

float ground_height(const level::Level& l, float x, float z, float fallback) {
  float best = -1e30f;
  for (size_t t = 0; t + 2 < l.opaque.size(); t += 3) {
    const float* a = l.opaque[t].position;
    const float* b = l.opaque[t + 1].position;
    const float* c = l.opaque[t + 2].position;
    const float d = (b[2] - c[2]) * (a[0] - c[0]) + (c[0] - b[0]) * (a[2] - c[2]);
    if (std::fabs(d) < 1e-12f) continue;
    const float u = ((b[2] - c[2]) * (x - c[0]) + (c[0] - b[0]) * (z - c[2])) / d;
    const float v = ((c[2] - a[2]) * (x - c[0]) + (a[0] - c[0]) * (z - c[2])) / d;
    if (u < 0 || v < 0 || u + v > 1) continue;
    best = std::fmax(best, u * a[1] + v * b[1] + (1 - u - v) * c[1]);
  }
  return best > -1e29f ? best : fallback;
}

}  // namespace

int main(int argc, char** argv) {
  std::string terrain, bundle = "plant.exgb", out;
  bool bad = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--terrain" && i + 1 < argc) terrain = argv[++i];
    else if (a == "--bundle" && i + 1 < argc) bundle = argv[++i];
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--bad-volumes") bad = true;
    else return std::fprintf(stderr, "usage: make_sample_level --terrain T.glb --bundle B.exgb --out L.gltf [--bad-volumes]\n"), 2;
  }
  if (terrain.empty() || out.empty()) return std::fprintf(stderr, "make_sample_level: --terrain and --out are required\n"), 2;
  level::Level ground;
  std::string error;
  if (!level::load_level(terrain, ground, error)) return std::fprintf(stderr, "make_sample_level: %s\n", error.c_str()), 1;
  tinygltf::Model m;
  tinygltf::TinyGLTF io;
  std::string err, warn;
  if (!io.LoadBinaryFromFile(&m, &err, &warn, terrain)) return std::fprintf(stderr, "make_sample_level: %s\n", err.c_str()), 1;
  if (m.scenes.empty()) m.scenes.emplace_back();
  if (m.defaultScene < 0) m.defaultScene = 0;
  tinygltf::Scene& scene = m.scenes[static_cast<size_t>(m.defaultScene)];

  const float* lo = ground.bounds_min;
  const float* hi = ground.bounds_max;
  const float extent = std::fmax(hi[0] - lo[0], hi[2] - lo[2]);
  std::vector<float> p;
  std::vector<uint32_t> idx;
  revolve([](float t) { return 0.95f * std::sqrt(std::fmax(0.0f, 1 - (2 * t - 1) * (2 * t - 1))); }, p, idx);
  const int sphere = add_mesh(m, p, idx, "volume_sphere");
  p.clear(), idx.clear();
  revolve([](float t) { return 0.95f * (1 - t) + 0.02f; }, p, idx);
  const int cone = add_mesh(m, p, idx, "volume_cone");

  struct Spot { const char* name; const char* kind; float fx, fz, hx, hy, hz, yaw_deg; int seed; int mesh; };
  std::vector<Spot> spots = {
      {"shrub_box", "box", 0.42f, 0.45f, 0.05f, 0.02f, 0.03f, 0, 1, -1},
      {"hedge_long", "box", 0.55f, 0.58f, 0.11f, 0.035f, 0.03f, 30, 2, -1},
      {"bush_sphere", "mesh", 0.38f, 0.56f, 0.06f, 0.06f, 0.06f, 0, 3, sphere},
      {"tall_cone", "mesh", 0.56f, 0.44f, 0.035f, 0.08f, 0.035f, 0, 4, cone},
      {"small_box", "box", 0.48f, 0.60f, 0.03f, 0.012f, 0.015f, 15, 5, -1},
  };
  if (bad) {
    spots.push_back({"bad_missing_bundle", "box", 0.3f, 0.3f, 0.03f, 0.03f, 0.03f, 0, 6, -1});
    p = {0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f};
    idx = {0, 1, 2};
    spots.push_back({"bad_degenerate_mesh", "mesh", 0.7f, 0.3f, 0.03f, 0.03f, 0.03f, 0, 7, add_mesh(m, p, idx, "degenerate")});
    p = {-3, -1, -1, 3, -1, -1, 0, 2, 1};
    spots.push_back({"bad_too_large", "mesh", 0.3f, 0.7f, 0.03f, 0.03f, 0.03f, 0, 8, add_mesh(m, p, idx, "too_large")});
  }
  for (const Spot& s : spots) {
    tinygltf::Node n;
    n.name = s.name;
    const float x = lo[0] + s.fx * (hi[0] - lo[0]), z = lo[2] + s.fz * (hi[2] - lo[2]);
    const float y = ground_height(ground, x, z, lo[1]) + 0.8f * s.hy * extent;
    n.translation = {x, y, z};
    n.scale = {s.hx * extent, s.hy * extent, s.hz * extent};
    const double half = 0.5 * s.yaw_deg * 3.14159265358979 / 180.0;
    n.rotation = {0, std::sin(half), 0, std::cos(half)};
    if (s.mesh >= 0) n.mesh = s.mesh;
    tinygltf::Value::Object e;
    e["bundle"] = tinygltf::Value(std::string(std::strcmp(s.name, "bad_missing_bundle") == 0 ? "missing.exgb" : bundle));
    e["seed"] = tinygltf::Value(s.seed);
    e["volume"] = tinygltf::Value(std::string(s.kind));
    tinygltf::Value::Object extras;
    extras["excellgen"] = tinygltf::Value(e);
    n.extras = tinygltf::Value(extras);
    m.nodes.push_back(n);
    scene.nodes.push_back(static_cast<int>(m.nodes.size() - 1));
  }
  m.asset.generator = "excellgen make_sample_level (terrain: CC-BY-4.0, see README)";
  const std::string tmp = out + ".tmp";
  if (!io.WriteGltfSceneToFile(&m, tmp, false, true, true, false) || std::rename(tmp.c_str(), out.c_str()) != 0)
    return std::fprintf(stderr, "make_sample_level: cannot write %s\n", out.c_str()), 1;
  std::printf("wrote: %s (%zu volumes over the terrain, extent %.2f)\n", out.c_str(), spots.size(), extent);
  return 0;
}
