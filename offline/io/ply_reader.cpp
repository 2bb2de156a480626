// Gaussian PLY: one `vertex` element with float properties matched by name, in any
// order; unknown properties (normals, extra tool output) are ignored.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "io/opacity_limits.h"
#include "io/ply_header.h"
#include "io/scene_io.h"

namespace exg::io {
namespace {

struct IndexedName {
  int index;
  int property;
};

// Parses "<prefix><N>" and returns N, or -1.
int suffix_index(const std::string& name, const std::string& prefix) {
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  int v = 0;
  for (size_t i = prefix.size(); i < name.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i])) || v > 100000) return -1;
    v = v * 10 + (name[i] - '0');
  }
  return v;
}

// Collects properties "<prefix>0..N-1"; they must be numbered contiguously.
Status collect_indexed(const PlyElement& el, const std::string& prefix, const std::string& name,
                       std::vector<IndexedName>& out) {
  out.clear();
  for (size_t p = 0; p < el.properties.size(); ++p) {
    const int k = suffix_index(el.properties[p].name, prefix);
    if (k >= 0) out.push_back({k, static_cast<int>(p)});
  }
  std::sort(out.begin(), out.end(), [](const IndexedName& a, const IndexedName& b) { return a.index < b.index; });
  for (size_t i = 0; i < out.size(); ++i)
    if (out[i].index != static_cast<int>(i))
      return make_error(StatusCode::malformed, name,
                        "vertex properties '" + prefix + "*' are not numbered 0.." + std::to_string(out.size() - 1) +
                            " (missing '" + prefix + std::to_string(i) + "')");
  return Status();
}

Status require_float(const PlyElement& el, int p, const std::string& name) {
  const PlyProperty& prop = el.properties[p];
  if (prop.is_list || (prop.type != PlyType::float32 && prop.type != PlyType::float64))
    return make_error(StatusCode::malformed, name,
                      "vertex property '" + prop.name + "' has type " +
                          (prop.is_list ? std::string("list") : std::string(ply_type_name(prop.type))) +
                          "; Gaussian properties must be float or double");
  return Status();
}

}  // namespace

Status read_ply(const uint8_t* data, size_t size, const std::string& name, GaussianScene& out) {
  out = GaussianScene();
  PlyHeader header;
  EXG_RETURN_IF_ERROR(parse_ply_header(data, size, name, header));
  if (header.find("chunk") >= 0) return read_compressed_ply(data, size, name, out);

  const int vi = header.find("vertex");
  if (vi < 0) return make_error(StatusCode::malformed, name, "PLY has no 'vertex' element");
  const PlyElement& el = header.elements[vi];

  // Required properties, matched by name.
  static const char* kRequired[] = {"x",       "y",       "z",       "scale_0", "scale_1", "scale_2", "rot_0",
                                    "rot_1",   "rot_2",   "rot_3",   "opacity", "f_dc_0",  "f_dc_1",  "f_dc_2"};
  int idx[14];
  for (int i = 0; i < 14; ++i) {
    idx[i] = el.find(kRequired[i]);
    if (idx[i] < 0)
      return make_error(StatusCode::malformed, name,
                        std::string("vertex element has no property '") + kRequired[i] +
                            "' (not a Gaussian splat PLY?)");
    EXG_RETURN_IF_ERROR(require_float(el, idx[i], name));
  }
  std::vector<IndexedName> rest, feats;
  EXG_RETURN_IF_ERROR(collect_indexed(el, "f_rest_", name, rest));
  for (const IndexedName& r : rest) EXG_RETURN_IF_ERROR(require_float(el, r.property, name));
  int degree = -1;
  for (int d = 0; d <= 3; ++d)
    if (rest.size() == static_cast<size_t>(3 * (sh_coeff_count(d) - 1))) degree = d;
  if (degree < 0)
    return make_error(StatusCode::malformed, name,
                      "vertex element has " + std::to_string(rest.size()) +
                          " f_rest properties; SH degrees 0..3 need 0, 9, 24 or 45");
  // Feature channels: f_feat_* or feature_* (whichever the file has).
  EXG_RETURN_IF_ERROR(collect_indexed(el, "f_feat_", name, feats));
  if (feats.empty()) EXG_RETURN_IF_ERROR(collect_indexed(el, "feature_", name, feats));
  for (const IndexedName& f : feats) EXG_RETURN_IF_ERROR(require_float(el, f.property, name));

  PlyElementValues values;
  EXG_RETURN_IF_ERROR(values.open(header, data, size, name, static_cast<size_t>(vi)));

  GaussianScene scene;
  scene.sh_degree = degree;
  scene.source_axes = scene.axes = AxisConvention::rdf;
  for (const IndexedName& f : feats) scene.feature_names.push_back(el.properties[f.property].name);
  const size_t n = static_cast<size_t>(values.rows());
  scene.resize(n);
  const int K = scene.sh_coeffs();
  const size_t F = feats.size();

  auto bad_value = [&](size_t row, int prop, float v) {
    return make_error(StatusCode::malformed, name,
                      "vertex " + std::to_string(row) + ", property '" + el.properties[prop].name + "': value is " +
                          (std::isnan(v) ? "NaN" : "infinite"));
  };
  for (size_t i = 0; i < n; ++i) {
    float v[14];
    for (int k = 0; k < 14; ++k) {
      v[k] = values.get_float(i, static_cast<size_t>(idx[k]));
      // +-inf opacity is alpha 1 / 0 (splat-transform writes -inf for alpha 0); NaN and
      // any other non-finite value are refused.
      if (k == 10 && std::isinf(v[k])) v[k] = saturated_opacity_logit(v[k] > 0);
      if (!std::isfinite(v[k])) return bad_value(i, idx[k], v[k]);
    }
    for (int c = 0; c < 3; ++c) {
      scene.positions[3 * i + c] = v[c];
      scene.log_scales[3 * i + c] = v[3 + c];
      scene.sh[(i * K) * 3 + c] = v[11 + c];
    }
    for (int c = 0; c < 4; ++c) scene.rotations[4 * i + c] = v[6 + c];
    scene.opacity_logits[i] = v[10];
    // f_rest is channel-major: all R coefficients, then G, then B.
    for (size_t r = 0; r < rest.size(); ++r) {
      const float x = values.get_float(i, static_cast<size_t>(rest[r].property));
      if (!std::isfinite(x)) return bad_value(i, rest[r].property, x);
      const size_t channel = r / static_cast<size_t>(K - 1), coeff = 1 + r % static_cast<size_t>(K - 1);
      scene.sh[(i * K + coeff) * 3 + channel] = x;
    }
    for (size_t f = 0; f < F; ++f) {
      const float x = values.get_float(i, static_cast<size_t>(feats[f].property));
      if (!std::isfinite(x)) return bad_value(i, feats[f].property, x);
      scene.features[i * F + f] = x;
    }
  }
  out = std::move(scene);
  return Status();
}

}  // namespace exg::io
