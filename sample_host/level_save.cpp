// Saving hand-edited conditioning back into a level (edit.h).
#include <cstdio>

#include <tiny_gltf.h>

#include "edit.h"

namespace host {

bool save_level_cells(const std::string& in_path, const std::string& out_path,
                      const std::map<int, std::vector<uint32_t>>& cells, const std::map<int, LatticeEdits>& lattice,
                      std::string& error) {
  tinygltf::Model m;
  tinygltf::TinyGLTF io;
  std::string err, warn;
  const bool binary_in = in_path.size() >= 4 && in_path.compare(in_path.size() - 4, 4, ".glb") == 0;
  const bool read = binary_in ? io.LoadBinaryFromFile(&m, &err, &warn, in_path) : io.LoadASCIIFromFile(&m, &err, &warn, in_path);
  if (!read) return error = "cannot read " + in_path + ": " + err, false;
  // Sets extras.excellgen fields of one node; false when it is not a volume of the file.
  auto set_fields = [&](int node, const std::map<std::string, std::vector<int32_t>>& fields) {
    if (node < 0 || static_cast<size_t>(node) >= m.nodes.size())
      return error = "node " + std::to_string(node) + " is not in " + in_path, false;
    tinygltf::Node& n = m.nodes[static_cast<size_t>(node)];
    if (!n.extras.Has("excellgen") || !n.extras.Get("excellgen").IsObject())
      return error = "node " + std::to_string(node) + " of " + in_path + " is not a generation volume", false;
    tinygltf::Value::Object extras = n.extras.Get<tinygltf::Value::Object>();
    tinygltf::Value::Object e = extras["excellgen"].Get<tinygltf::Value::Object>();
    for (const auto& [field, xyz] : fields) {
      if (xyz.empty() && field != "cells") {  // no edits of that kind: no field (an empty array would read back as null)
        e.erase(field);
        continue;
      }
      tinygltf::Value::Array list;
      list.reserve(xyz.size());
      for (int32_t v : xyz) list.emplace_back(static_cast<int>(v));
      e[field] = tinygltf::Value(std::move(list));
    }
    extras["excellgen"] = tinygltf::Value(std::move(e));
    n.extras = tinygltf::Value(std::move(extras));
    return true;
  };
  for (const auto& [node, xyz] : cells)
    if (!set_fields(node, {{"cells", std::vector<int32_t>(xyz.begin(), xyz.end())}})) return false;
  for (const auto& [node, edits] : lattice)
    if (!set_fields(node, {{"cells_added", edits.added}, {"cells_removed", edits.removed}})) return false;
  const bool binary_out = out_path.size() >= 4 && out_path.compare(out_path.size() - 4, 4, ".glb") == 0;
  const std::string tmp = out_path + ".tmp";
  if (!io.WriteGltfSceneToFile(&m, tmp, false, true, !binary_out, binary_out)) {
    std::remove(tmp.c_str());
    return error = "cannot write " + tmp, false;
  }
  if (std::rename(tmp.c_str(), out_path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return error = "cannot rename " + tmp + " to " + out_path, false;
  }
  return true;
}

}  // namespace host
