#include "select/selection_spec.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "util/file.h"

namespace exg {

namespace {

using nlohmann::json;

constexpr int kFormatVersion = 1;
constexpr uint32_t kMaxClusters = 64;  // what `select` and `bake` accept

// Error messages carry "origin: where: what".
struct Context {
  const std::string& origin;
  Status error(const std::string& where, const std::string& what) const {
    return make_error(StatusCode::invalid_argument, origin, where + ": " + what);
  }
};

Status only_keys(const Context& ctx, const json& obj, const std::string& where, const std::set<std::string>& allowed) {
  if (!obj.is_object()) return ctx.error(where, "expected an object");
  for (auto it = obj.begin(); it != obj.end(); ++it)
    if (!allowed.count(it.key())) return ctx.error(where, "unknown key '" + it.key() + "'");
  return Status::ok_status();
}

Status get_uint(const Context& ctx, const json& obj, const std::string& where, const char* key, uint64_t lo,
                uint64_t hi, uint64_t& out) {
  if (!obj.contains(key)) return Status::ok_status();  // keep the default
  const json& v = obj.at(key);
  if (!v.is_number_integer() || (v.is_number_integer() && !v.is_number_unsigned() && v.get<int64_t>() < 0))
    return ctx.error(where + "." + key, "expected a non-negative integer");
  const uint64_t x = v.get<uint64_t>();
  if (x < lo || x > hi)
    return ctx.error(where + "." + key, std::to_string(x) + " is outside " + std::to_string(lo) + ".." + std::to_string(hi));
  out = x;
  return Status::ok_status();
}

Status get_vec3(const Context& ctx, const json& obj, const std::string& where, const char* key, float out[3]) {
  if (!obj.contains(key)) return ctx.error(where, "missing '" + std::string(key) + "'");
  const json& v = obj.at(key);
  if (!v.is_array() || v.size() != 3) return ctx.error(where + "." + key, "expected 3 numbers");
  for (int a = 0; a < 3; ++a) {
    if (!v[static_cast<size_t>(a)].is_number()) return ctx.error(where + "." + key, "expected 3 numbers");
    out[a] = v[static_cast<size_t>(a)].get<float>();
    if (!std::isfinite(out[a])) return ctx.error(where + "." + key, "value is not finite");
  }
  return Status::ok_status();
}

Status parse_region(const Context& ctx, const json& step, const std::string& where, const std::string& kind,
                    SelectionRegion& r) {
  const json& body = step.at(kind);
  const std::string w = where + "." + kind;
  if (kind == "box") {
    EXG_RETURN_IF_ERROR(only_keys(ctx, body, w, {"min", "max"}));
    r.kind = SelectionRegion::Kind::box;
    EXG_RETURN_IF_ERROR(get_vec3(ctx, body, w, "min", r.a));
    EXG_RETURN_IF_ERROR(get_vec3(ctx, body, w, "max", r.b));
    for (int a = 0; a < 3; ++a)
      if (r.a[a] > r.b[a]) return ctx.error(w, "min is above max on axis " + std::string(1, "xyz"[a]));
  } else if (kind == "sphere") {
    EXG_RETURN_IF_ERROR(only_keys(ctx, body, w, {"center", "radius"}));
    r.kind = SelectionRegion::Kind::sphere;
    EXG_RETURN_IF_ERROR(get_vec3(ctx, body, w, "center", r.a));
    if (!body.contains("radius") || !body.at("radius").is_number()) return ctx.error(w, "missing number 'radius'");
    r.radius = body.at("radius").get<float>();
    if (!(r.radius >= 0) || !std::isfinite(r.radius)) return ctx.error(w + ".radius", "must be finite and >= 0");
  } else {
    EXG_RETURN_IF_ERROR(only_keys(ctx, body, w, {"point", "normal"}));
    r.kind = SelectionRegion::Kind::half_space;
    EXG_RETURN_IF_ERROR(get_vec3(ctx, body, w, "point", r.a));
    EXG_RETURN_IF_ERROR(get_vec3(ctx, body, w, "normal", r.b));
    if (r.b[0] == 0 && r.b[1] == 0 && r.b[2] == 0) return ctx.error(w + ".normal", "is zero");
  }
  return Status::ok_status();
}

Status parse_step(const Context& ctx, const json& step, size_t index, SelectionStep& s) {
  const std::string where = "steps[" + std::to_string(index) + "]";
  EXG_RETURN_IF_ERROR(only_keys(ctx, step, where, {"op", "clusters", "box", "sphere", "half_space"}));
  if (!step.contains("op") || !step.at("op").is_string()) return ctx.error(where, "missing 'op' (keep, drop or add)");
  const std::string op = step.at("op").get<std::string>();
  if (op == "keep") s.op = SelectionOp::keep;
  else if (op == "drop") s.op = SelectionOp::drop;
  else if (op == "add") s.op = SelectionOp::add;
  else return ctx.error(where + ".op", "'" + op + "' is not keep, drop or add");
  std::vector<std::string> sets;
  for (const char* k : {"clusters", "box", "sphere", "half_space"})
    if (step.contains(k)) sets.push_back(k);
  if (sets.size() != 1) return ctx.error(where, "needs exactly one of clusters, box, sphere, half_space");
  s.by_clusters = sets[0] == "clusters";
  if (!s.by_clusters) return parse_region(ctx, step, where, sets[0], s.region);
  const json& list = step.at("clusters");
  if (!list.is_array()) return ctx.error(where + ".clusters", "expected an array of cluster ids");
  for (const json& c : list) {
    if (!c.is_number_unsigned()) return ctx.error(where + ".clusters", "expected non-negative integer cluster ids");
    const uint64_t id = c.get<uint64_t>();
    if (id >= kMaxClusters) return ctx.error(where + ".clusters", "cluster " + std::to_string(id) + " does not exist");
    s.clusters.push_back(static_cast<uint32_t>(id));
  }
  return Status::ok_status();
}

json vec3(const float v[3]) { return json::array({v[0], v[1], v[2]}); }

}  // namespace

const char* selection_op_name(SelectionOp op) {
  switch (op) {
    case SelectionOp::keep: return "keep";
    case SelectionOp::drop: return "drop";
    case SelectionOp::add: return "add";
  }
  return "keep";
}

const char* region_kind_name(SelectionRegion::Kind kind) {
  switch (kind) {
    case SelectionRegion::Kind::box: return "box";
    case SelectionRegion::Kind::sphere: return "sphere";
    case SelectionRegion::Kind::half_space: return "half_space";
  }
  return "box";
}

bool SelectionRegion::contains(const float p[3]) const {
  switch (kind) {
    case Kind::box:
      return p[0] >= a[0] && p[0] <= b[0] && p[1] >= a[1] && p[1] <= b[1] && p[2] >= a[2] && p[2] <= b[2];
    case Kind::sphere: {
      const float d[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
      return d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= radius * radius;
    }
    case Kind::half_space:
      return (p[0] - a[0]) * b[0] + (p[1] - a[1]) * b[1] + (p[2] - a[2]) * b[2] >= 0;
  }
  return false;
}

Status parse_selection_spec(const std::string& text, const std::string& origin, SelectionSpec& out) {
  const Context ctx{origin};
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    return make_error(StatusCode::invalid_argument, origin, std::string("not valid JSON: ") + e.what());
  }
  EXG_RETURN_IF_ERROR(only_keys(ctx, doc, "top level", {"excellgen_selection", "clustering", "start", "steps"}));
  if (!doc.contains("excellgen_selection") || !doc.at("excellgen_selection").is_number_integer())
    return ctx.error("top level", "missing 'excellgen_selection' (the format version, 1)");
  const int64_t version = doc.at("excellgen_selection").get<int64_t>();
  if (version != kFormatVersion)
    return ctx.error("excellgen_selection", "format version " + std::to_string(version) + " is not supported (this build reads 1)");
  SelectionSpec s;
  if (doc.contains("clustering")) {
    const json& c = doc.at("clustering");
    EXG_RETURN_IF_ERROR(only_keys(ctx, c, "clustering", {"clusters", "iterations", "seed", "smooth_radius"}));
    uint64_t k = s.clustering.clusters, it = s.clustering.iterations, seed = s.clustering.seed,
             r = s.features.smooth_radius;
    EXG_RETURN_IF_ERROR(get_uint(ctx, c, "clustering", "clusters", 1, kMaxClusters, k));
    EXG_RETURN_IF_ERROR(get_uint(ctx, c, "clustering", "iterations", 0, 1000, it));
    EXG_RETURN_IF_ERROR(get_uint(ctx, c, "clustering", "seed", 0, 2147483647ull, seed));
    EXG_RETURN_IF_ERROR(get_uint(ctx, c, "clustering", "smooth_radius", 0, 8, r));
    s.clustering.clusters = static_cast<uint32_t>(k);
    s.clustering.iterations = static_cast<uint32_t>(it);
    s.clustering.seed = seed;
    s.features.smooth_radius = static_cast<uint32_t>(r);
  }
  if (doc.contains("start")) {
    const json& st = doc.at("start");
    if (!st.is_string() || (st != "all" && st != "none")) return ctx.error("start", "expected \"all\" or \"none\"");
    s.start_all = st == "all";
  }
  if (doc.contains("steps")) {
    const json& steps = doc.at("steps");
    if (!steps.is_array()) return ctx.error("steps", "expected an array");
    for (size_t i = 0; i < steps.size(); ++i) {
      SelectionStep step;
      EXG_RETURN_IF_ERROR(parse_step(ctx, steps[i], i, step));
      s.steps.push_back(std::move(step));
    }
  }
  const uint32_t k = s.clustering.clusters;
  Status bad = check_selection_clusters(s, k);
  if (!bad.ok()) return make_error(StatusCode::invalid_argument, origin, bad.message());
  out = std::move(s);
  return Status::ok_status();
}

Status read_selection_file(const std::string& path, SelectionSpec& out) {
  std::vector<uint8_t> bytes;
  EXG_RETURN_IF_ERROR(read_file_bytes(path, bytes));
  return parse_selection_spec(std::string(bytes.begin(), bytes.end()), path, out);
}

std::string selection_spec_json(const SelectionSpec& spec) {
  json doc;
  doc["excellgen_selection"] = kFormatVersion;
  doc["clustering"] = {{"clusters", spec.clustering.clusters},
                       {"iterations", spec.clustering.iterations},
                       {"seed", spec.clustering.seed},
                       {"smooth_radius", spec.features.smooth_radius}};
  doc["start"] = spec.start_all ? "all" : "none";
  json steps = json::array();
  for (const SelectionStep& s : spec.steps) {
    json j;
    j["op"] = selection_op_name(s.op);
    if (s.by_clusters) {
      j["clusters"] = s.clusters;
    } else if (s.region.kind == SelectionRegion::Kind::box) {
      j["box"] = {{"min", vec3(s.region.a)}, {"max", vec3(s.region.b)}};
    } else if (s.region.kind == SelectionRegion::Kind::sphere) {
      j["sphere"] = {{"center", vec3(s.region.a)}, {"radius", s.region.radius}};
    } else {
      j["half_space"] = {{"point", vec3(s.region.a)}, {"normal", vec3(s.region.b)}};
    }
    steps.push_back(std::move(j));
  }
  doc["steps"] = std::move(steps);
  return doc.dump(2) + "\n";
}

Status check_selection_clusters(const SelectionSpec& spec, uint32_t clusters) {
  for (size_t i = 0; i < spec.steps.size(); ++i)
    for (uint32_t c : spec.steps[i].clusters)
      if (c >= clusters)
        return make_error(StatusCode::invalid_argument, "selection",
                          "steps[" + std::to_string(i) + "]: cluster " + std::to_string(c) +
                              " does not exist (clusters are 0.." + std::to_string(clusters - 1) + ")");
  return Status::ok_status();
}

std::vector<uint8_t> apply_selection(const SelectionSpec& spec, const GaussianScene& scene,
                                     const std::vector<uint32_t>& cluster_of, std::vector<size_t>* changed) {
  std::vector<uint8_t> sel(scene.size(), spec.start_all ? 1 : 0);
  if (changed) changed->assign(spec.steps.size(), 0);
  for (size_t k = 0; k < spec.steps.size(); ++k) {
    const SelectionStep& s = spec.steps[k];
    std::vector<uint8_t> in_set(s.by_clusters ? kMaxClusters : 0, 0);
    for (uint32_t c : s.clusters) in_set[c] = 1;
    for (size_t i = 0; i < scene.size(); ++i) {
      const bool member = s.by_clusters ? (cluster_of[i] < in_set.size() && in_set[cluster_of[i]])
                                        : s.region.contains(&scene.positions[3 * i]);
      uint8_t next = sel[i];
      if (s.op == SelectionOp::keep) next = sel[i] && member;
      else if (s.op == SelectionOp::drop) next = sel[i] && !member;
      else next = sel[i] || member;
      if (changed && next != sel[i]) ++(*changed)[k];
      sel[i] = next;
    }
  }
  return sel;
}

}  // namespace exg
