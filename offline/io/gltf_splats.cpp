// glTF 2.0 with KHR_gaussian_splatting (ratified by Khronos; PlayCanvas,
// Babylon.js and Cesium load it): splats are a POINTS primitive whose
// attributes are POSITION (VEC3), KHR_gaussian_splatting:ROTATION (VEC4, x y z
// w), :SCALE (VEC3, linear), :OPACITY (SCALAR, after the sigmoid) and
// :SH_DEGREE_d_COEF_n (VEC3, raw SH coefficients, d = 0..3), in glTF's axes
// (+y up, right-handed: RUB; RDF captures are turned as PlayCanvas's tools turn
// them, io/axis_flip.h). Written as GLB with float attributes and a
// COLOR_0 fallback for viewers without the extension; read from GLB or .gltf
// with embedded buffers (external files are not opened: a scene file stands
// alone), float attributes only, node transforms must be identity.
#include <cmath>
#include <cstring>
#include <exception>
#include <limits>
#include <string>

#include "io/axis_flip.h"
#include "io/opacity_limits.h"
#include "io/scene_io.h"
#include "util/file.h"

#include "io/tinygltf_config.h"

namespace exg::io {
namespace {

constexpr const char* kExtension = "KHR_gaussian_splatting";
constexpr int kShCoefficients[4] = {1, 3, 5, 7};  // per degree

std::string attribute(const char* what) { return std::string(kExtension) + ":" + what; }
std::string sh_attribute(int degree, int coef) {
  return attribute(("SH_DEGREE_" + std::to_string(degree) + "_COEF_" + std::to_string(coef)).c_str());
}

// Alpha 0 and 1 clamp to the readers' shared limits (opacity_limits.h).
float logit(float p) {
  if (p <= kOpacityEps) return saturated_opacity_logit(false);
  if (p >= 1.0 - kOpacityEps) return saturated_opacity_logit(true);
  return std::log(p / (1.0f - p));
}

// ---------------------------------------------------------------- writing

struct Blob {
  std::string json_views, json_accessors, json_attributes;
  std::vector<uint8_t> bin;
  int count = 0;

  void add(const std::string& name, const void* data, size_t bytes, size_t n, const char* type, int component,
           bool normalized, const std::string& bounds) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + bytes);
    const std::string sep = count ? "," : "";
    json_views += sep + "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) + ",\"byteLength\":" +
                  std::to_string(bytes) + ",\"target\":34962}";
    json_accessors += sep + "{\"bufferView\":" + std::to_string(count) + ",\"componentType\":" +
                      std::to_string(component) + ",\"count\":" + std::to_string(n) + ",\"type\":\"" + type + "\"" +
                      (normalized ? ",\"normalized\":true" : "") + bounds + "}";
    json_attributes += sep + "\"" + name + "\":" + std::to_string(count);
    ++count;
  }
};

std::string number(float v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.9g", static_cast<double>(v));
  return s;
}

}  // namespace

Status encode_gltf_splats(const GaussianScene& in, std::vector<uint8_t>& out) {
  out.clear();
  // glTF is +y up: RDF scenes (captures) are turned as glTF tools turn them
  // (io/axis_flip.h), RUB ones (generated, +y up already) kept.
  const GaussianScene s = in.axes == AxisConvention::rdf ? rdf_to_gltf(in) : in;
  const size_t n = s.size();
  if (n == 0) return Status(StatusCode::invalid_argument, "glTF: an empty scene has no splats to write");
  if (n > static_cast<size_t>(std::numeric_limits<int32_t>::max()))
    return Status(StatusCode::unsupported, "glTF: too many splats for one primitive");
  float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  std::vector<float> rotation(4 * n), scale(3 * n), opacity(n);
  std::vector<uint8_t> color(4 * n);
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      const float p = s.positions[3 * i + a];
      if (!std::isfinite(p)) return Status(StatusCode::invalid_argument, "glTF: splat " + std::to_string(i) + " has a non-finite position");
      lo[a] = std::min(lo[a], p), hi[a] = std::max(hi[a], p);
      scale[3 * i + a] = std::exp(s.log_scales[3 * i + a]);
    }
    const float* q = &s.rotations[4 * i];
    const float norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    const float inv = norm > 0 ? 1.0f / norm : 0.0f;
    rotation[4 * i + 0] = q[1] * inv, rotation[4 * i + 1] = q[2] * inv, rotation[4 * i + 2] = q[3] * inv;
    rotation[4 * i + 3] = norm > 0 ? q[0] * inv : 1.0f;
    opacity[i] = 1.0f / (1.0f + std::exp(-s.opacity_logits[i]));
    for (int c = 0; c < 3; ++c) {
      const float shown = 0.5f + kShC0 * s.sh[i * k * 3 + static_cast<size_t>(c)];
      color[4 * i + static_cast<size_t>(c)] = static_cast<uint8_t>(std::lround(std::min(1.0f, std::max(0.0f, shown)) * 255.0f));
    }
    color[4 * i + 3] = static_cast<uint8_t>(std::lround(opacity[i] * 255.0f));
  }
  Blob b;
  const std::string bounds = ",\"min\":[" + number(lo[0]) + "," + number(lo[1]) + "," + number(lo[2]) + "],\"max\":[" +
                             number(hi[0]) + "," + number(hi[1]) + "," + number(hi[2]) + "]";
  b.add("POSITION", s.positions.data(), 12 * n, n, "VEC3", 5126, false, bounds);
  b.add("COLOR_0", color.data(), 4 * n, n, "VEC4", 5121, true, "");
  b.add(attribute("ROTATION"), rotation.data(), 16 * n, n, "VEC4", 5126, false, "");
  b.add(attribute("SCALE"), scale.data(), 12 * n, n, "VEC3", 5126, false, "");
  b.add(attribute("OPACITY"), opacity.data(), 4 * n, n, "SCALAR", 5126, false, "");
  std::vector<float> coef(3 * n);
  for (int degree = 0, j = 0; degree <= s.sh_degree; ++degree)
    for (int c = 0; c < kShCoefficients[degree]; ++c, ++j) {
      for (size_t i = 0; i < n; ++i)
        for (size_t ch = 0; ch < 3; ++ch) coef[3 * i + ch] = s.sh[(i * k + static_cast<size_t>(j)) * 3 + ch];
      b.add(sh_attribute(degree, c), coef.data(), 12 * n, n, "VEC3", 5126, false, "");
    }
  while (b.bin.size() % 4) b.bin.push_back(0);
  std::string json = std::string("{\"asset\":{\"version\":\"2.0\",\"generator\":\"excellgen\"},") +
                     "\"extensionsUsed\":[\"" + kExtension + "\"],\"scene\":0,\"scenes\":[{\"nodes\":[0]}]," +
                     "\"nodes\":[{\"mesh\":0}],\"buffers\":[{\"byteLength\":" + std::to_string(b.bin.size()) + "}]," +
                     "\"bufferViews\":[" + b.json_views + "],\"accessors\":[" + b.json_accessors + "]," +
                     "\"meshes\":[{\"primitives\":[{\"attributes\":{" + b.json_attributes + "},\"mode\":0," +
                     "\"extensions\":{\"" + kExtension + "\":{\"kernel\":\"ellipse\"}}}]}]}";
  while (json.size() % 4) json.push_back(' ');
  auto u32 = [&out](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  const size_t total = 12 + 8 + json.size() + 8 + b.bin.size();
  if (total > std::numeric_limits<uint32_t>::max()) return Status(StatusCode::unsupported, "glTF: a GLB file is limited to 4 GiB");
  out.reserve(total);
  u32(0x46546C67u), u32(2), u32(static_cast<uint32_t>(total));
  u32(static_cast<uint32_t>(json.size())), u32(0x4E4F534Au);
  out.insert(out.end(), json.begin(), json.end());
  u32(static_cast<uint32_t>(b.bin.size())), u32(0x004E4942u);
  out.insert(out.end(), b.bin.begin(), b.bin.end());
  return Status();
}

Status write_gltf_splats_file(const GaussianScene& scene, const std::string& path) {
  std::vector<uint8_t> bytes;
  const Status st = encode_gltf_splats(scene, bytes);
  if (!st.ok()) return make_error(st.code(), path, st.message());
  return write_file_atomic(path, bytes.data(), bytes.size());
}

// ---------------------------------------------------------------- reading

namespace {

// A scene file stands alone: no external buffer or image is opened.
bool no_file_exists(const std::string&, void*) { return false; }
std::string no_expand(const std::string& p, void*) { return p; }
bool no_read(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err += "external file '" + path + "' not read (embed the buffers, or write GLB)";
  return false;
}
bool no_write(std::string*, const std::string&, const std::vector<unsigned char>&, void*) { return false; }

class Reader {
 public:
  Reader(const tinygltf::Model& m, const std::string& name) : m_(m), name_(name) {}

  Status run(GaussianScene& out) {
    const tinygltf::Primitive* prim = find_primitive();
    if (!prim) return bad("no mesh primitive carries KHR_gaussian_splatting attributes");
    for (const tinygltf::Node& node : m_.nodes)
      if (!node.matrix.empty() || !node.translation.empty() || !node.rotation.empty() || !node.scale.empty())
        if (!identity(node)) return unsupported("node '" + node.name + "' has a transform (only identity nodes are read)");
    const int degree = sh_degree(*prim);
    if (degree < 0) return bad(why_);
    std::vector<float> pos, rot, scl, opa;
    EXG_RETURN_IF_ERROR(floats(*prim, "POSITION", 3, pos));
    const size_t n = pos.size() / 3;
    EXG_RETURN_IF_ERROR(floats(*prim, attribute("ROTATION"), 4, rot, n));
    EXG_RETURN_IF_ERROR(floats(*prim, attribute("SCALE"), 3, scl, n));
    EXG_RETURN_IF_ERROR(floats(*prim, attribute("OPACITY"), 1, opa, n));
    GaussianScene s;
    s.sh_degree = degree;
    s.axes = s.source_axes = AxisConvention::rub;
    s.resize(n);
    const size_t k = static_cast<size_t>(s.sh_coeffs());
    for (int d = 0, j = 0; d <= degree; ++d)
      for (int c = 0; c < kShCoefficients[d]; ++c, ++j) {
        std::vector<float> coef;
        EXG_RETURN_IF_ERROR(floats(*prim, sh_attribute(d, c), 3, coef, n));
        for (size_t i = 0; i < n; ++i)
          for (size_t ch = 0; ch < 3; ++ch) s.sh[(i * k + static_cast<size_t>(j)) * 3 + ch] = coef[3 * i + ch];
      }
    for (size_t i = 0; i < n; ++i) {
      for (size_t a = 0; a < 3; ++a) {
        s.positions[3 * i + a] = pos[3 * i + a];
        if (!(scl[3 * i + a] > 0)) return bad("splat " + std::to_string(i) + ": scale is not positive");
        s.log_scales[3 * i + a] = std::log(scl[3 * i + a]);
      }
      s.rotations[4 * i] = rot[4 * i + 3];
      for (size_t a = 0; a < 3; ++a) s.rotations[4 * i + 1 + a] = rot[4 * i + a];
      if (!(opa[i] >= 0 && opa[i] <= 1)) return bad("splat " + std::to_string(i) + ": opacity outside [0, 1]");
      s.opacity_logits[i] = logit(opa[i]);
    }
    out = std::move(s);
    return Status();
  }

 private:
  Status bad(const std::string& m) const { return make_error(StatusCode::malformed, name_, m); }
  Status unsupported(const std::string& m) const { return make_error(StatusCode::unsupported, name_, m); }

  static bool identity(const tinygltf::Node& n) {
    if (!n.matrix.empty()) {
      for (size_t i = 0; i < n.matrix.size(); ++i)
        if (n.matrix[i] != (i % 5 == 0 ? 1.0 : 0.0)) return false;
      return true;
    }
    for (double t : n.translation)
      if (t != 0) return false;
    if (n.rotation.size() == 4 && (n.rotation[0] != 0 || n.rotation[1] != 0 || n.rotation[2] != 0 || n.rotation[3] != 1))
      return false;
    for (double v : n.scale)
      if (v != 1) return false;
    return true;
  }

  const tinygltf::Primitive* find_primitive() const {
    for (const tinygltf::Mesh& mesh : m_.meshes)
      for (const tinygltf::Primitive& p : mesh.primitives)
        if (p.extensions.count(kExtension) || p.attributes.count(attribute("SCALE"))) return &p;
    return nullptr;
  }

  // The highest degree d whose coefficients are all there (and every lower one).
  int sh_degree(const tinygltf::Primitive& p) {
    if (!p.attributes.count(sh_attribute(0, 0))) return why_ = "no SH_DEGREE_0_COEF_0 attribute (the splats' colour)", -1;
    int degree = 0;
    for (int d = 1; d <= 3; ++d) {
      int present = 0;
      for (int c = 0; c < kShCoefficients[d]; ++c) present += p.attributes.count(sh_attribute(d, c)) ? 1 : 0;
      if (present == 0) break;
      if (present != kShCoefficients[d])
        return why_ = "SH degree " + std::to_string(d) + " has " + std::to_string(present) + " of " +
                      std::to_string(kShCoefficients[d]) + " coefficients",
               -1;
      degree = d;
    }
    return degree;
  }

  // A float accessor of `width` components a row, `expect` rows (0: any).
  Status floats(const tinygltf::Primitive& p, const std::string& name, int width, std::vector<float>& out,
                size_t expect = 0) const {
    const auto it = p.attributes.find(name);
    if (it == p.attributes.end()) return bad("attribute " + name + " is missing");
    if (it->second < 0 || static_cast<size_t>(it->second) >= m_.accessors.size())
      return bad("attribute " + name + " names accessor " + std::to_string(it->second) + ", which does not exist");
    const tinygltf::Accessor& a = m_.accessors[static_cast<size_t>(it->second)];
    if (a.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT)
      return unsupported("attribute " + name + ": only float components are read (componentType " +
                         std::to_string(a.componentType) + ")");
    if (a.sparse.isSparse) return unsupported("attribute " + name + ": sparse accessors are not read");
    const int comps = tinygltf::GetNumComponentsInType(static_cast<uint32_t>(a.type));
    if (comps != width) return bad("attribute " + name + " has " + std::to_string(comps) + " components, not " + std::to_string(width));
    if (expect != 0 && a.count != expect)
      return bad("attribute " + name + " has " + std::to_string(a.count) + " values for " + std::to_string(expect) + " splats");
    if (a.bufferView < 0 || static_cast<size_t>(a.bufferView) >= m_.bufferViews.size())
      return bad("attribute " + name + " has no buffer view");
    const tinygltf::BufferView& v = m_.bufferViews[static_cast<size_t>(a.bufferView)];
    if (v.buffer < 0 || static_cast<size_t>(v.buffer) >= m_.buffers.size()) return bad("attribute " + name + " has no buffer");
    const std::vector<unsigned char>& data = m_.buffers[static_cast<size_t>(v.buffer)].data;
    const size_t row = 4 * static_cast<size_t>(width);
    const size_t stride = v.byteStride ? v.byteStride : row;
    if (stride < row) return bad("attribute " + name + ": byteStride " + std::to_string(stride) + " is smaller than a value");
    const size_t start = v.byteOffset + a.byteOffset;
    if (a.count > 0) {
      const size_t need = (a.count - 1) * stride + row;  // count <= 2^32 (tinygltf): no overflow in size_t
      if (start > data.size() || need > data.size() - start || a.byteOffset + need > v.byteLength)
        return bad("attribute " + name + " runs past its buffer (truncated file?)");
    }
    out.resize(a.count * static_cast<size_t>(width));
    for (size_t i = 0; i < a.count; ++i) std::memcpy(&out[i * static_cast<size_t>(width)], &data[start + i * stride], row);
    for (size_t i = 0; i < out.size(); ++i)
      if (!std::isfinite(out[i]))
        return bad("attribute " + name + ": value " + std::to_string(i / static_cast<size_t>(width)) + " is not finite");
    return Status();
  }

  const tinygltf::Model& m_;
  std::string name_, why_;
};

}  // namespace

Status read_gltf_splats(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  if (size > std::numeric_limits<unsigned int>::max()) return make_error(StatusCode::unsupported, name, "file over 4 GiB");
  tinygltf::Model model;
  std::string err, warn;
  bool loaded = false;
  try {
    tinygltf::TinyGLTF gltf;
    gltf.SetImageLoader(&skip_gltf_image, nullptr);
    tinygltf::FsCallbacks fs;
    fs.FileExists = &no_file_exists;
    fs.ExpandFilePath = &no_expand;
    fs.ReadWholeFile = &no_read;
    fs.WriteWholeFile = &no_write;
    fs.user_data = nullptr;
    gltf.SetFsCallbacks(fs);
    const auto length = static_cast<unsigned int>(size);
    if (size >= 4 && std::memcmp(data, "glTF", 4) == 0)
      loaded = gltf.LoadBinaryFromMemory(&model, &err, &warn, data, length, "");
    else
      loaded = gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data), length, "");
  } catch (const std::exception& e) {
    err = e.what();
    loaded = false;
  }
  if (!loaded) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return make_error(StatusCode::malformed, name, "not a readable glTF file: " + (err.empty() ? "unknown error" : err));
  }
  return Reader(model, name).run(out);
}

}  // namespace exg::io
