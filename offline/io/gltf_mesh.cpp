#include "io/gltf_mesh.h"

#include <cmath>
#include <cstring>
#include <exception>
#include <limits>

#include "util/file.h"

// tinygltf's implementation lives in this TU only (io/tinygltf_config.h).
#define TINYGLTF_IMPLEMENTATION
#include "io/tinygltf_config.h"

namespace exg {
namespace {

using Mat4 = std::array<double, 16>;  // column-major, as glTF stores it
constexpr Mat4 kIdentity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

Mat4 mul(const Mat4& a, const Mat4& b) {
  Mat4 r{};
  for (int c = 0; c < 4; ++c)
    for (int row = 0; row < 4; ++row)
      for (int k = 0; k < 4; ++k) r[c * 4 + row] += a[k * 4 + row] * b[c * 4 + k];
  return r;
}

bool all_finite(const std::vector<double>& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

class Loader {
 public:
  Loader(const std::string& path, const tinygltf::Model& model, std::vector<float>& positions,
         std::vector<uint32_t>& indices)
      : path_(path), m_(model), positions_(positions), indices_(indices) {}

  Status run() {
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      const int s = m_.defaultScene >= 0 ? m_.defaultScene : 0;
      if (s >= static_cast<int>(m_.scenes.size())) return bad("default scene " + std::to_string(s) + " does not exist");
      roots = m_.scenes[s].nodes;
    } else {
      // No scene: every node that is nobody's child is a root.
      std::vector<bool> child(m_.nodes.size(), false);
      for (const tinygltf::Node& n : m_.nodes)
        for (int c : n.children)
          if (c >= 0 && c < static_cast<int>(child.size())) child[c] = true;
      for (size_t i = 0; i < child.size(); ++i)
        if (!child[i]) roots.push_back(static_cast<int>(i));
    }
    visited_.assign(m_.nodes.size(), false);
    // Explicit stack: a deep hierarchy in a hostile file cannot overflow the call stack.
    std::vector<std::pair<int, Mat4>> stack;
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, kIdentity});
    while (!stack.empty()) {
      const auto [index, parent] = stack.back();
      stack.pop_back();
      if (index < 0 || index >= static_cast<int>(m_.nodes.size()))
        return bad("node " + std::to_string(index) + " does not exist (" + std::to_string(m_.nodes.size()) + " nodes)");
      if (visited_[index]) return bad("node " + std::to_string(index) + " is reached twice (the hierarchy is not a tree)");
      visited_[index] = true;
      const tinygltf::Node& node = m_.nodes[index];
      Mat4 local;
      EXG_RETURN_IF_ERROR(local_transform(index, node, local));
      const Mat4 world = mul(parent, local);
      if (node.mesh >= 0) EXG_RETURN_IF_ERROR(add_mesh(index, node.mesh, world));
      for (auto it = node.children.rbegin(); it != node.children.rend(); ++it) stack.push_back({*it, world});
    }
    if (indices_.empty()) return bad("no triangles in the default scene");
    return Status();
  }

 private:
  Status bad(const std::string& message, StatusCode code = StatusCode::malformed) const {
    return make_error(code, path_, message);
  }

  Status local_transform(int index, const tinygltf::Node& n, Mat4& out) const {
    const std::string where = "node " + std::to_string(index) + ": ";
    if (!all_finite(n.matrix) || !all_finite(n.translation) || !all_finite(n.rotation) || !all_finite(n.scale))
      return bad(where + "non-finite transform");
    if (!n.matrix.empty()) {
      if (n.matrix.size() != 16) return bad(where + "matrix has " + std::to_string(n.matrix.size()) + " values, not 16");
      std::copy(n.matrix.begin(), n.matrix.end(), out.begin());
      return Status();
    }
    if ((!n.translation.empty() && n.translation.size() != 3) || (!n.rotation.empty() && n.rotation.size() != 4) ||
        (!n.scale.empty() && n.scale.size() != 3))
      return bad(where + "translation/rotation/scale of the wrong length");
    const double t[3] = {n.translation.empty() ? 0 : n.translation[0], n.translation.empty() ? 0 : n.translation[1],
                         n.translation.empty() ? 0 : n.translation[2]};
    const double s[3] = {n.scale.empty() ? 1 : n.scale[0], n.scale.empty() ? 1 : n.scale[1],
                         n.scale.empty() ? 1 : n.scale[2]};
    double x = 0, y = 0, z = 0, w = 1;  // glTF quaternions are (x, y, z, w)
    if (!n.rotation.empty()) {
      const double len = std::sqrt(n.rotation[0] * n.rotation[0] + n.rotation[1] * n.rotation[1] +
                                   n.rotation[2] * n.rotation[2] + n.rotation[3] * n.rotation[3]);
      if (!(len > 0)) return bad(where + "zero rotation quaternion");
      x = n.rotation[0] / len, y = n.rotation[1] / len, z = n.rotation[2] / len, w = n.rotation[3] / len;
    }
    const double r[9] = {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),     2 * (x * z + w * y),
                         2 * (x * y + w * z),     1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                         2 * (x * z - w * y),     2 * (y * z + w * x),     1 - 2 * (x * x + y * y)};  // row-major
    // T * R * S, column-major.
    for (int c = 0; c < 3; ++c) {
      for (int row = 0; row < 3; ++row) out[c * 4 + row] = r[row * 3 + c] * s[c];
      out[c * 4 + 3] = 0;
    }
    out[12] = t[0], out[13] = t[1], out[14] = t[2], out[15] = 1;
    return Status();
  }

  // Validates an accessor against its bufferView and buffer; `base` is null for
  // an accessor without bufferView (all zeros, per the spec).
  Status span(int index, const std::string& what, int type, size_t elem_size, const uint8_t*& base, size_t& stride,
              size_t& count) const {
    const std::string where = "accessor " + std::to_string(index) + " (" + what + "): ";
    if (index < 0 || index >= static_cast<int>(m_.accessors.size()))
      return bad("accessor " + std::to_string(index) + " (" + what + ") does not exist (" +
                 std::to_string(m_.accessors.size()) + " accessors)");
    const tinygltf::Accessor& a = m_.accessors[index];
    if (a.type != type) return bad(where + "wrong element type", StatusCode::unsupported);
    if (a.sparse.isSparse) return bad(where + "sparse accessors are not supported", StatusCode::unsupported);
    count = a.count;
    base = nullptr;
    stride = elem_size;
    if (a.bufferView < 0 || count == 0) return Status();
    if (a.bufferView >= static_cast<int>(m_.bufferViews.size()))
      return bad(where + "bufferView " + std::to_string(a.bufferView) + " does not exist");
    const tinygltf::BufferView& v = m_.bufferViews[a.bufferView];
    const std::string view = "bufferView " + std::to_string(a.bufferView);
    if (v.buffer < 0 || v.buffer >= static_cast<int>(m_.buffers.size()))
      return bad(where + view + " names buffer " + std::to_string(v.buffer) + ", which does not exist");
    const size_t buffer_size = m_.buffers[v.buffer].data.size();
    if (v.byteOffset > buffer_size || v.byteLength > buffer_size - v.byteOffset)
      return bad(where + view + " (offset " + std::to_string(v.byteOffset) + ", length " +
                 std::to_string(v.byteLength) + ") ends past buffer " + std::to_string(v.buffer) + " (" +
                 std::to_string(buffer_size) + " bytes)");
    if (v.byteStride != 0) {
      if (v.byteStride < elem_size) return bad(where + view + " stride " + std::to_string(v.byteStride) + " is too small");
      stride = v.byteStride;
    }
    const size_t avail = v.byteLength;
    if (a.byteOffset > avail || elem_size > avail - a.byteOffset || (count - 1) > (avail - a.byteOffset - elem_size) / stride)
      return bad(where + std::to_string(count) + " elements from offset " + std::to_string(a.byteOffset) +
                 " do not fit in " + view + " (" + std::to_string(avail) + " bytes)");
    base = m_.buffers[v.buffer].data.data() + v.byteOffset + a.byteOffset;
    return Status();
  }

  Status add_mesh(int node, int mesh_index, const Mat4& world) {
    if (mesh_index >= static_cast<int>(m_.meshes.size()))
      return bad("node " + std::to_string(node) + " names mesh " + std::to_string(mesh_index) + ", which does not exist");
    const tinygltf::Mesh& mesh = m_.meshes[mesh_index];
    for (size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& prim = mesh.primitives[p];
      if (prim.mode != TINYGLTF_MODE_TRIANGLES) continue;
      const std::string where = "mesh " + std::to_string(mesh_index) + " primitive " + std::to_string(p);
      if (prim.extensions.count("KHR_draco_mesh_compression"))
        return bad(where + ": Draco-compressed meshes are not supported", StatusCode::unsupported);
      const auto pos = prim.attributes.find("POSITION");
      if (pos == prim.attributes.end()) continue;
      EXG_RETURN_IF_ERROR(add_primitive(where, pos->second, prim.indices, world));
    }
    return Status();
  }

  Status add_primitive(const std::string& where, int pos_accessor, int index_accessor, const Mat4& w) {
    const uint8_t* base;
    size_t stride, count;
    EXG_RETURN_IF_ERROR(span(pos_accessor, "POSITION of " + where, TINYGLTF_TYPE_VEC3, 12, base, stride, count));
    if (m_.accessors[pos_accessor].componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      return bad("accessor " + std::to_string(pos_accessor) + " (POSITION of " + where +
                     "): only float positions are supported (not KHR_mesh_quantization)",
                 StatusCode::unsupported);
    const uint64_t first = positions_.size() / 3;
    if (first + count > std::numeric_limits<uint32_t>::max())
      return bad(where + ": too many vertices", StatusCode::unsupported);
    for (size_t i = 0; i < count; ++i) {
      float p[3] = {0, 0, 0};
      if (base) std::memcpy(p, base + i * stride, sizeof p);
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
        return bad("accessor " + std::to_string(pos_accessor) + " (POSITION of " + where + "): vertex " +
                   std::to_string(i) + " is not finite");
      for (int r = 0; r < 3; ++r)
        positions_.push_back(static_cast<float>(w[r] * p[0] + w[4 + r] * p[1] + w[8 + r] * p[2] + w[12 + r]));
    }
    if (index_accessor < 0) {  // non-indexed: consecutive vertex triples
      if (count % 3 != 0) return bad(where + ": " + std::to_string(count) + " vertices, not a multiple of 3");
      for (size_t i = 0; i < count; ++i) indices_.push_back(static_cast<uint32_t>(first + i));
      return Status();
    }
    const std::string what = "indices of " + where;
    if (index_accessor >= static_cast<int>(m_.accessors.size()))
      return bad("accessor " + std::to_string(index_accessor) + " (" + what + ") does not exist");
    const int ctype = m_.accessors[index_accessor].componentType;
    const size_t size = ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                        : ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                        : ctype == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                          : 0;
    if (size == 0)
      return bad("accessor " + std::to_string(index_accessor) + " (" + what + "): component type " +
                 std::to_string(ctype) + " is not an unsigned integer");
    size_t icount;
    EXG_RETURN_IF_ERROR(span(index_accessor, what, TINYGLTF_TYPE_SCALAR, size, base, stride, icount));
    if (icount % 3 != 0)
      return bad("accessor " + std::to_string(index_accessor) + " (" + what + "): " + std::to_string(icount) +
                 " indices, not a multiple of 3");
    for (size_t i = 0; i < icount; ++i) {
      uint32_t v = 0;
      if (base && size == 1) v = base[i * stride];
      if (base && size == 2) {
        uint16_t s;
        std::memcpy(&s, base + i * stride, 2);
        v = s;
      }
      if (base && size == 4) std::memcpy(&v, base + i * stride, 4);
      if (v >= count)
        return bad("accessor " + std::to_string(index_accessor) + " (" + what + "): index " + std::to_string(v) +
                   " at " + std::to_string(i) + " is out of range (" + std::to_string(count) + " vertices)");
      indices_.push_back(static_cast<uint32_t>(first + v));
    }
    return Status();
  }

  const std::string& path_;
  const tinygltf::Model& m_;
  std::vector<float>& positions_;
  std::vector<uint32_t>& indices_;
  std::vector<bool> visited_;
};

// Textures are irrelevant to geometry: accept every image without decoding it.
std::string folder_of(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? std::string(".") : path.substr(0, slash);
}

}  // namespace

Status load_gltf_triangles(const std::string& path, std::vector<float>& positions, std::vector<uint32_t>& indices) {
  positions.clear();
  indices.clear();
  std::vector<uint8_t> bytes;
  EXG_RETURN_IF_ERROR(read_file_bytes(path, bytes));
  if (bytes.size() > std::numeric_limits<unsigned int>::max())
    return make_error(StatusCode::unsupported, path, "file over 4 GiB");
  tinygltf::Model model;
  std::string err, warn;
  bool loaded = false;
  try {
    tinygltf::TinyGLTF gltf;
    gltf.SetImageLoader(&io::skip_gltf_image, nullptr);
    const auto length = static_cast<unsigned int>(bytes.size());
    if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) {
      loaded = gltf.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(), length, folder_of(path));
    } else {
      loaded = gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()), length,
                                        folder_of(path));
    }
  } catch (const std::exception& e) {
    err = e.what();
    loaded = false;
  }
  if (!loaded) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return make_error(StatusCode::malformed, path, "not a readable glTF file: " + (err.empty() ? "unknown error" : err));
  }
  Status s = Loader(path, model, positions, indices).run();
  if (!s.ok()) {
    positions.clear();
    indices.clear();
  }
  return s;
}

}  // namespace exg
