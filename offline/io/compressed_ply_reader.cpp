// PlayCanvas "compressed PLY" reader (the layout SuperSplat and splat-transform
// write; decoding follows splat-transform src/lib/readers/decompress-ply.ts).
//
//   element chunk  ceil(N / 256) rows of float min_x min_y min_z max_x max_y max_z
//                  min_scale_x.. max_scale_z (log scales) and, in newer files,
//                  min_r min_g min_b max_r max_g max_b (displayed-colour range)
//   element vertex N rows of uint packed_position packed_rotation packed_scale packed_color;
//                  vertex i belongs to chunk i / 256
//   element sh     optional, N rows of uchar f_rest_0.. (9, 24 or 45: SH degree 1-3)
//
//   packed_position / packed_scale: 11-10-11 bit unorms (x in bits 21-31, y in 11-20,
//     z in 0-10), value = lerp(chunk min, chunk max, unorm)
//   packed_rotation: smallest three over rot_0..rot_3 (see quaternion_codec.h)
//   packed_color: r,g,b,a bytes from the most significant down; r,g,b are the
//     displayed colour 0.5 + C0 * f_dc (lerped inside the chunk's colour range when
//     the chunk has one), a is sigmoid(opacity)
//   f_rest byte u: (t - 0.5) * 8 with t = 0 for u = 0, 1 for u = 255, else (u + 0.5) / 256
//
// f_rest is channel-major in the file (all R coefficients, then G, then B) and is
// reordered to the scene's RGB-innermost layout. Axes are the PLY ones (RDF).
// Opacity bytes 0 and 255 would give infinite logits; they are clamped to
// [1e-6, 1 - 1e-6] like the .splat reader does.
#include <cmath>
#include <cstring>

#include "io/opacity_limits.h"
#include "io/ply_header.h"
#include "io/quaternion_codec.h"
#include "io/scene_io.h"

namespace exg::io {
namespace {

constexpr uint64_t kChunkSize = 256;
constexpr uint64_t kMaxPoints = 50000000;

// Chunk columns in the order they are stored in ChunkTable::values.
const char* const kChunkProps[18] = {"min_x",       "min_y",       "min_z",       "max_x",       "max_y",
                                     "max_z",       "min_scale_x", "min_scale_y", "min_scale_z", "max_scale_x",
                                     "max_scale_y", "max_scale_z", "min_r",       "min_g",       "min_b",
                                     "max_r",       "max_g",       "max_b"};
constexpr size_t kRequiredChunkProps = 12;
const char* const kVertexProps[4] = {"packed_position", "packed_rotation", "packed_scale", "packed_color"};

enum ChunkCol { kMinPos = 0, kMaxPos = 3, kMinScale = 6, kMaxScale = 9, kMinColor = 12, kMaxColor = 15 };

struct ChunkTable {
  std::vector<float> values;  // 18 per chunk (colour columns left 0 without a colour range)
  bool has_color = false;
};

Status malformed(const std::string& name, const std::string& why) {
  return make_error(StatusCode::malformed, name, why);
}

float lerp(float a, float b, float t) { return a * (1.0f - t) + b * t; }

float unorm(uint32_t v, int bits) {
  const uint32_t max = (1u << bits) - 1u;
  return static_cast<float>(v & max) / static_cast<float>(max);
}

// Property indices for `names`, checking each exists (and has `type`, unless null).
Status find_props(const PlyElement& e, const char* const* names, size_t count, const PlyType* type,
                  const std::string& name, std::vector<size_t>& idx) {
  idx.clear();
  for (size_t k = 0; k < count; ++k) {
    const int p = e.find(names[k]);
    if (p < 0) return malformed(name, "compressed PLY element '" + e.name + "' has no property '" + names[k] + "'");
    const PlyType t = e.properties[static_cast<size_t>(p)].type;
    if (type && t != *type)
      return malformed(name, "compressed PLY element '" + e.name + "', property '" + names[k] + "' is " + ply_type_name(t) +
                                 ", expected " + ply_type_name(*type));
    idx.push_back(static_cast<size_t>(p));
  }
  return Status();
}

// Colour range columns: all six or none.
Status has_color_range(const PlyElement& chunk, const std::string& name, bool& has) {
  size_t present = 0;
  for (size_t k = kRequiredChunkProps; k < 18; ++k) present += chunk.find(kChunkProps[k]) >= 0 ? 1 : 0;
  if (present != 0 && present != 6)
    return malformed(name, "compressed PLY element 'chunk' has " + std::to_string(present) +
                               " of the 6 colour range properties min_r..max_b (all or none)");
  has = present == 6;
  return Status();
}

// Checks the chunk element's row count and columns; fills `cols` with the property
// index of each kChunkProps entry in use.
Status chunk_layout(const PlyElement& e, uint64_t vertices, const std::string& name, ChunkTable& table,
                    std::vector<size_t>& cols) {
  const uint64_t expected = (vertices + kChunkSize - 1) / kChunkSize;
  if (e.count != expected)
    return malformed(name, "compressed PLY element 'chunk' has " + std::to_string(e.count) + " rows, but " +
                               std::to_string(vertices) + " vertices need " + std::to_string(expected) + " (one per 256)");
  EXG_RETURN_IF_ERROR(has_color_range(e, name, table.has_color));
  return find_props(e, kChunkProps, table.has_color ? 18 : kRequiredChunkProps, nullptr, name, cols);
}

Status read_chunks(const PlyHeader& header, const uint8_t* data, size_t size, const std::string& name, size_t element,
                   const std::vector<size_t>& cols, ChunkTable& table) {
  PlyElementValues values;
  EXG_RETURN_IF_ERROR(values.open(header, data, size, name, element));
  const size_t rows = static_cast<size_t>(values.rows());
  table.values.assign(rows * 18, 0.0f);
  for (size_t c = 0; c < rows; ++c) {
    for (size_t k = 0; k < cols.size(); ++k) {
      const float v = values.get_float(c, cols[k]);
      if (!std::isfinite(v))
        return malformed(name, "chunk " + std::to_string(c) + ", property '" + kChunkProps[k] + "': value is " +
                                   (std::isnan(v) ? "NaN" : "infinite"));
      table.values[c * 18 + k] = v;
    }
  }
  return Status();
}

int sh_degree_for(size_t rest_count) {
  for (int d = 1; d <= 3; ++d)
    if (rest_count == static_cast<size_t>(3 * (sh_coeff_count(d) - 1))) return d;
  return -1;
}

float unpack_sh_byte(uint32_t u) {
  const float t = u == 0 ? 0.0f : u == 255 ? 1.0f : (static_cast<float>(u) + 0.5f) / 256.0f;
  return (t - 0.5f) * 8.0f;
}

// The `sh` element's degree (0 when absent) and its f_rest property indices in file order.
Status sh_layout(const PlyHeader& header, uint64_t vertices, const std::string& name, int& degree,
                 std::vector<size_t>& idx) {
  degree = 0;
  idx.clear();
  const int el = header.find("sh");
  if (el < 0) return Status();
  const PlyElement& e = header.elements[static_cast<size_t>(el)];
  if (e.count != vertices)
    return malformed(name, "compressed PLY element 'sh' has " + std::to_string(e.count) + " rows, element 'vertex' has " +
                               std::to_string(vertices));
  degree = sh_degree_for(e.properties.size());
  if (degree < 0)
    return malformed(name, "compressed PLY element 'sh' has " + std::to_string(e.properties.size()) +
                               " properties; expected 9, 24 or 45 f_rest_* (SH degree 1-3)");
  std::vector<std::string> names;
  for (size_t k = 0; k < e.properties.size(); ++k) names.push_back("f_rest_" + std::to_string(k));
  std::vector<const char*> cnames;
  for (const std::string& s : names) cnames.push_back(s.c_str());
  const PlyType uchar = PlyType::uint8;
  return find_props(e, cnames.data(), cnames.size(), &uchar, name, idx);
}

// Reorders channel-major f_rest bytes into sh[(i*K + k)*3 + c], k >= 1.
Status read_sh(const PlyHeader& header, const uint8_t* data, size_t size, const std::string& name,
               const std::vector<size_t>& idx, GaussianScene& s) {
  if (idx.empty()) return Status();
  PlyElementValues values;
  EXG_RETURN_IF_ERROR(values.open(header, data, size, name, static_cast<size_t>(header.find("sh"))));
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t c = 0; c < 3; ++c)
      for (size_t j = 1; j < k; ++j)
        s.sh[(i * k + j) * 3 + c] = unpack_sh_byte(values.get_uint(i, idx[c * (k - 1) + (j - 1)]));
  return Status();
}

void decode_vertex(const ChunkTable& chunks, const uint32_t packed[4], size_t i, GaussianScene& s) {
  const float* ch = &chunks.values[(i / kChunkSize) * 18];
  const uint32_t pos = packed[0], scale = packed[2], color = packed[3];
  const float tp[3] = {unorm(pos >> 21, 11), unorm(pos >> 11, 10), unorm(pos, 11)};
  const float ts[3] = {unorm(scale >> 21, 11), unorm(scale >> 11, 10), unorm(scale, 11)};
  const float tc[3] = {unorm(color >> 24, 8), unorm(color >> 16, 8), unorm(color >> 8, 8)};
  const size_t k = static_cast<size_t>(s.sh_coeffs());
  for (size_t c = 0; c < 3; ++c) {
    s.positions[3 * i + c] = lerp(ch[kMinPos + c], ch[kMaxPos + c], tp[c]);
    s.log_scales[3 * i + c] = lerp(ch[kMinScale + c], ch[kMaxScale + c], ts[c]);
    const float shown = chunks.has_color ? lerp(ch[kMinColor + c], ch[kMaxColor + c], tc[c]) : tc[c];
    s.sh[i * k * 3 + c] = (shown - 0.5f) / kShC0;
  }
  decode_playcanvas_smallest_three(packed[1], &s.rotations[4 * i]);
  double a = static_cast<double>(color & 0xffu) / 255.0;
  a = std::fmin(std::fmax(a, kOpacityEps), 1.0 - kOpacityEps);
  s.opacity_logits[i] = static_cast<float>(std::log(a / (1.0 - a)));
}

// Everything about the header a decode relies on, checked before any body access.
struct Layout {
  size_t chunk_el = 0, vertex_el = 0;
  uint64_t n = 0;
  std::vector<size_t> vertex_cols, chunk_cols, sh_cols;
  int sh_degree = 0;
};

Status check_layout(const PlyHeader& header, const std::string& name, ChunkTable& chunks, Layout& l) {
  const int chunk_el = header.find("chunk");
  const int vertex_el = header.find("vertex");
  if (chunk_el < 0) return malformed(name, "compressed PLY has no 'chunk' element");
  if (vertex_el < 0) return malformed(name, "compressed PLY has no 'vertex' element");
  l.chunk_el = static_cast<size_t>(chunk_el);
  l.vertex_el = static_cast<size_t>(vertex_el);
  const PlyElement& vertex = header.elements[l.vertex_el];
  l.n = vertex.count;
  if (l.n > kMaxPoints)
    return malformed(name, "compressed PLY element 'vertex' declares " + std::to_string(l.n) +
                               " Gaussians, more than this reader accepts (" + std::to_string(kMaxPoints) + ")");
  const PlyType uint_type = PlyType::uint32;
  EXG_RETURN_IF_ERROR(find_props(vertex, kVertexProps, 4, &uint_type, name, l.vertex_cols));
  EXG_RETURN_IF_ERROR(chunk_layout(header.elements[l.chunk_el], l.n, name, chunks, l.chunk_cols));
  return sh_layout(header, l.n, name, l.sh_degree, l.sh_cols);
}

Status read_compressed_ply_impl(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  PlyHeader header;
  EXG_RETURN_IF_ERROR(parse_ply_header(data, size, name, header));
  ChunkTable chunks;
  Layout l;
  EXG_RETURN_IF_ERROR(check_layout(header, name, chunks, l));
  PlyElementValues vertices;
  EXG_RETURN_IF_ERROR(vertices.open(header, data, size, name, l.vertex_el));
  EXG_RETURN_IF_ERROR(read_chunks(header, data, size, name, l.chunk_el, l.chunk_cols, chunks));
  GaussianScene s;
  s.sh_degree = l.sh_degree;
  s.source_axes = s.axes = AxisConvention::rdf;
  s.resize(static_cast<size_t>(l.n));
  for (size_t i = 0; i < s.size(); ++i) {
    uint32_t packed[4];
    for (size_t k = 0; k < 4; ++k) packed[k] = vertices.get_uint(i, l.vertex_cols[k]);
    decode_vertex(chunks, packed, i, s);
  }
  EXG_RETURN_IF_ERROR(read_sh(header, data, size, name, l.sh_cols, s));
  out = std::move(s);
  return Status();
}

}  // namespace

Status read_compressed_ply(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  Status st = read_compressed_ply_impl(data, size, name, out);
  if (!st.ok()) out = GaussianScene();
  return st;
}

}  // namespace exg::io
