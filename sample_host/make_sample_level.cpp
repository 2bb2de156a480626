// Builds the sample level from the shared data: the CC-BY terrain
// (../shared/data/meshes/terrain.glb) with excellgen volumes of several shapes
// and sizes standing on it (boxes, a long hedge, a sphere and a cone mesh), each
// beside one of the terrain's props (its trees), sized in their median height and
// based on the lowest ground under its footprint; one self-contained .gltf.
//   make_sample_level --terrain terrain.glb --bundle plant.exgb --out level.gltf [--volumes N] [--bad-volumes]
// --bad-volumes adds three broken volumes (missing bundle, degenerate mesh, a mesh
// too large for the grid) to test that a level with them still loads.
// ground_cover: a band over the terrain's top surface at the bundle's own scale
// ("scale": "exemplar", --ground-cover-height M metres, default 0.1; the host
// streams its tiles), 60% of the terrain across around the volumes;
// --no-ground-cover leaves it out.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

// Highest point of mesh node `g` at (x, z), or `fallback` where it has none.
float ground_height(const level::Level& l, const level::MeshNode& g, float x, float z, float fallback) {
  float best = -1e30f;
  for (size_t t = g.first_vertex; t + 2 < g.first_vertex + g.vertex_count; t += 3) {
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

// The ground: the mesh node with the largest footprint.
const level::MeshNode& ground_node(const level::Level& l) {
  size_t best = 0;
  float area = -1;
  for (size_t i = 0; i < l.meshes.size(); ++i) {
    const level::MeshNode& n = l.meshes[i];
    const float a = (n.max[0] - n.min[0]) * (n.max[2] - n.min[2]);
    if (a > area) area = a, best = i;
  }
  return l.meshes[best];
}

// What stands on the ground (trees, rocks, houses: mesh nodes whose base is on
// the ground at their centre, unlike clouds), as (x, z, height).
struct Prop {
  float x, z, height;
};

std::vector<Prop> standing_props(const level::Level& l, const level::MeshNode& ground) {
  std::vector<Prop> props;
  for (const level::MeshNode& n : l.meshes) {
    if (&n == &ground) continue;
    const float x = 0.5f * (n.min[0] + n.max[0]), z = 0.5f * (n.min[2] + n.max[2]);
    const float h = n.max[1] - n.min[1];
    const float g = ground_height(l, ground, x, z, -1e30f);
    if (h > 0 && g > -1e29f && std::fabs(n.min[1] - g) <= 0.25f * h) props.push_back({x, z, h});
  }
  return props;
}

// `count` props spread out over one grove: the 2 * count props nearest the one
// nearest their centroid, taken in farthest-point order from it (a level's
// volumes then sit together in one view, each beside a different tree).
std::vector<Prop> spread_props(std::vector<Prop> props, size_t count) {
  std::vector<Prop> chosen;
  if (props.empty()) return chosen;
  float cx = 0, cz = 0;
  for (const Prop& p : props) cx += p.x / static_cast<float>(props.size()), cz += p.z / static_cast<float>(props.size());
  auto d2 = [](float ax, float az, float bx, float bz) { return (ax - bx) * (ax - bx) + (az - bz) * (az - bz); };
  size_t first = 0;
  for (size_t i = 1; i < props.size(); ++i)
    if (d2(props[i].x, props[i].z, cx, cz) < d2(props[first].x, props[first].z, cx, cz)) first = i;
  const Prop start = props[first];
  std::stable_sort(props.begin(), props.end(), [&](const Prop& a, const Prop& b) {
    return d2(a.x, a.z, start.x, start.z) < d2(b.x, b.z, start.x, start.z);
  });
  props.resize(std::min(props.size(), 2 * count));
  chosen.push_back(props[0]);
  while (chosen.size() < count && chosen.size() < props.size()) {
    size_t best = 0;
    float far = -1;
    for (size_t i = 0; i < props.size(); ++i) {
      float nearest = 1e30f;
      for (const Prop& c : chosen) nearest = std::fmin(nearest, d2(props[i].x, props[i].z, c.x, c.z));
      if (nearest > far) far = nearest, best = i;
    }
    chosen.push_back(props[best]);
  }
  return chosen;
}

float median_height(std::vector<Prop> props, float fallback) {
  if (props.empty()) return fallback;
  std::sort(props.begin(), props.end(), [](const Prop& a, const Prop& b) { return a.height < b.height; });
  return props[props.size() / 2].height;
}

}  // namespace

int main(int argc, char** argv) {
  std::string terrain, bundle = "plant.exgb", out;
  bool bad = false;
  long volumes = 5;
  float ground_cover = 0.1f;  // metres of the band; 0: none
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--terrain" && i + 1 < argc) terrain = argv[++i];
    else if (a == "--bundle" && i + 1 < argc) bundle = argv[++i];
    else if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--bad-volumes") bad = true;
    else if (a == "--no-ground-cover") ground_cover = 0;
    else if (a == "--ground-cover-height" && i + 1 < argc) {
      char* end = nullptr;
      ground_cover = std::strtof(argv[++i], &end);
      if (*end != '\0' || !(ground_cover > 0 && ground_cover <= 100))
        return std::fprintf(stderr, "make_sample_level: --ground-cover-height needs metres in (0, 100]\n"), 2;
    }
    else if (a == "--volumes" && i + 1 < argc) {
      char* end = nullptr;
      volumes = std::strtol(argv[++i], &end, 10);
      if (*end != '\0' || volumes < 1 || volumes > 1000)
        return std::fprintf(stderr, "make_sample_level: --volumes needs a whole number in 1..1000\n"), 2;
    } else
      return std::fprintf(stderr, "usage: make_sample_level --terrain T.glb --bundle B.exgb --out L.gltf [--volumes N] [--bad-volumes]\n"
                        "                         [--ground-cover-height M | --no-ground-cover]\n"), 2;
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
  if (ground.meshes.empty()) return std::fprintf(stderr, "make_sample_level: %s has no mesh to stand on\n", terrain.c_str()), 1;
  const level::MeshNode& floor = ground_node(ground);
  // Sizes in units of what stands on the terrain (its trees: the median height
  // of the props), so bushes come out bush-sized whatever the terrain's units.
  const std::vector<Prop> props = standing_props(ground, floor);
  const float tree = median_height(props, 0.05f * extent);
  std::vector<float> p;
  std::vector<uint32_t> idx;
  revolve([](float t) { return 0.95f * std::sqrt(std::fmax(0.0f, 1 - (2 * t - 1) * (2 * t - 1))); }, p, idx);
  const int sphere = add_mesh(m, p, idx, "volume_sphere");
  p.clear(), idx.clear();
  revolve([](float t) { return 0.95f * (1 - t) + 0.02f; }, p, idx);
  const int cone = add_mesh(m, p, idx, "volume_cone");

  // Half-extents in tree heights; each volume stands next to one of the spread-out props.
  struct Spot { const char* name; const char* kind; float hx, hy, hz, yaw_deg; int seed; int mesh; };
  const std::vector<Spot> kinds = {
      {"shrub_box", "box", 0.4f, 0.25f, 0.3f, 0, 1, -1},
      {"hedge_long", "box", 0.9f, 0.22f, 0.22f, 30, 2, -1},
      {"bush_sphere", "mesh", 0.3f, 0.3f, 0.3f, 0, 3, sphere},
      {"tall_cone", "mesh", 0.2f, 0.45f, 0.2f, 0, 4, cone},
      {"small_box", "box", 0.25f, 0.12f, 0.18f, 15, 5, -1},
  };
  // --volumes N: the five kinds in turn (the first five as named above, then
  // NAME_K with seed K + 1), around the props again when there are fewer props.
  std::vector<Spot> spots;
  std::vector<std::string> names;
  names.reserve(static_cast<size_t>(volumes));
  for (long k = 0; k < volumes; ++k) {
    Spot s = kinds[static_cast<size_t>(k) % kinds.size()];
    names.push_back(k < static_cast<long>(kinds.size()) ? std::string(s.name) : s.name + std::string("_") + std::to_string(k));
    s.name = names.back().c_str();
    s.seed = static_cast<int>(k + 1);
    spots.push_back(s);
  }
  std::vector<Prop> sites = spread_props(props, std::min(spots.size(), std::max<size_t>(props.size(), 1)));
  for (size_t k = 0; !sites.empty() && sites.size() < spots.size() && !props.empty(); ++k) sites.push_back(sites[k]);
  while (sites.size() < spots.size())  // no props: a ring around the terrain's middle
    sites.push_back({lo[0] + (0.5f + 0.15f * std::cos(static_cast<float>(sites.size()))) * (hi[0] - lo[0]),
                     lo[2] + (0.5f + 0.15f * std::sin(static_cast<float>(sites.size()))) * (hi[2] - lo[2]), tree});
  if (bad) {
    spots.push_back({"bad_missing_bundle", "box", 0.3f, 0.3f, 0.3f, 0, 6, -1});
    p = {0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f, 0.1f};
    idx = {0, 1, 2};
    spots.push_back({"bad_degenerate_mesh", "mesh", 0.3f, 0.3f, 0.3f, 0, 7, add_mesh(m, p, idx, "degenerate")});
    p = {-3, -1, -1, 3, -1, -1, 0, 2, 1};
    spots.push_back({"bad_too_large", "mesh", 0.3f, 0.3f, 0.3f, 0, 8, add_mesh(m, p, idx, "too_large")});
    for (size_t k = 0; k < 3; ++k) sites.push_back(sites[k % sites.size()]);
  }
  for (size_t i = 0; i < spots.size(); ++i) {
    const Spot& s = spots[i];
    tinygltf::Node n;
    n.name = s.name;
    // Beside the prop (one tree height away, a different side for each), base on
    // the lowest ground under its footprint so no corner floats.
    const float side = 1.3f * static_cast<float>(i);
    const float x = sites[i].x + tree * std::cos(side), z = sites[i].z + tree * std::sin(side);
    const float r = std::fmax(s.hx, s.hz) * tree;
    float base = ground_height(ground, floor, x, z, lo[1]);
    for (int k = 0; k < 8; ++k) {
      const float a = 0.785398f * static_cast<float>(k);
      base = std::fmin(base, ground_height(ground, floor, x + r * std::cos(a), z + r * std::sin(a), base));
    }
    n.translation = {x, base + 0.95f * s.hy * tree, z};
    n.scale = {s.hx * tree, s.hy * tree, s.hz * tree};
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
  if (ground_cover > 0) {
    // Ground cover at the bundle's own scale (it must record its physical size):
    // a band over the terrain's top surface around the volumes, 60% of the
    // terrain across, streamed in tiles by the host.
    float cx = 0, cz = 0;
    for (size_t i = 0; i < spots.size(); ++i) cx += sites[i].x / float(spots.size()), cz += sites[i].z / float(spots.size());
    const float half = 0.3f * extent;
    cx = std::fmin(std::fmax(cx, lo[0] + half), hi[0] - half);
    cz = std::fmin(std::fmax(cz, lo[2] + half), hi[2] - half);
    tinygltf::Node n;
    n.name = "ground_cover";
    n.translation = {cx, 0.5f * (floor.min[1] + floor.max[1]), cz};
    n.scale = {half, 0.5f * (floor.max[1] - floor.min[1]) + 1.0f, half};
    tinygltf::Value::Object e;
    e["bundle"] = tinygltf::Value(bundle);
    e["seed"] = tinygltf::Value(static_cast<int>(spots.size() + 1));
    e["scale"] = tinygltf::Value(std::string("exemplar"));
    e["volume"] = tinygltf::Value(std::string("band"));
    e["ground"] = tinygltf::Value(floor.name);
    e["band_height"] = tinygltf::Value(static_cast<double>(ground_cover));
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
  std::printf("wrote: %s (%zu volumes over the terrain, extent %.2f; %zu props standing on it, median height %.2f%s)\n",
              out.c_str(), spots.size(), extent, props.size(), tree,
              ground_cover > 0 ? "; ground_cover: a band at the bundle's own scale, streamed in tiles" : "");
  return 0;
}
