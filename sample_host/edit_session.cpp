#include "edit_session.h"

#include <chrono>
#include <cstdio>

namespace host {

long stroke_cells(level::Volume& v, std::vector<uint32_t> cells, uint32_t resolution, const BrushStroke& stroke,
                  std::string& error) {
  const size_t changed = apply_stroke(cells, stroke, resolution);
  if (cells.empty()) return error = "volume " + v.name + ": the stroke would remove its last cell", -1;
  v.cells = std::move(cells);
  v.has_cells = true;
  return static_cast<long>(changed);
}

long stroke_volume(Generator& generator, level::Level& lvl, size_t index, const BrushStroke& stroke, std::string& error) {
  level::Volume& v = lvl.volumes[index];
  std::vector<uint32_t> cells;
  uint32_t resolution = 0;
  // The current conditioning (box, mesh or earlier edits), in the bundle's grid.
  if (!generator.conditioning_cells(v, cells, resolution, error)) return error = "volume " + v.name + ": " + error, -1;
  return stroke_cells(v, std::move(cells), resolution, stroke, error);
}

void regenerate_volume(Generator& generator, const level::Level& lvl, size_t index, const GenerationOptions& options,
                       std::vector<VolumeResult>& results, long added, long removed) {
  GenerationOptions o = options;
  o.only = static_cast<int>(index);
  const auto t0 = std::chrono::steady_clock::now();
  generator.generate(lvl, o, results);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const VolumeResult& r = results[index];
  if (!r.error.empty())
    std::printf("edit %s: +%ld -%ld cells (%zu now), regeneration failed: %s\n", r.name.c_str(), added, removed,
                lvl.volumes[index].cells.size() / 3, r.error.c_str());
  else
    std::printf("edit %s: +%ld -%ld cells (%zu now), regenerated in %.1f ms (generation %.1f ms), splats %zu\n",
                r.name.c_str(), added, removed, lvl.volumes[index].cells.size() / 3, ms, r.ms, r.count);
}

std::string brush_click(Generator& generator, level::Level& lvl, size_t index, const float eye[3], const float direction[3],
                        BrushMode mode, float radius, const GenerationOptions& options, std::vector<VolumeResult>& results,
                        bool& changed) {
  changed = false;
  BrushStroke stroke;
  stroke.mode = mode;
  stroke.radius = radius;
  std::vector<uint32_t> cells;
  uint32_t resolution = 0;
  std::string error;
  exg_placement placement;
  float axis[3];
  bool mirrored = false;
  level::Volume& v = lvl.volumes[index];
  placement_of(v.world, placement, axis, mirrored);
  if (!generator.conditioning_cells(v, cells, resolution, error)) return v.name + ": " + error;
  if (!pick_cell(placement, resolution, cells, eye, direction, mode, stroke.centre)) return "the brush missed " + v.name;
  const long n = stroke_cells(v, std::move(cells), resolution, stroke, error);
  if (n < 0) return error;
  if (n > 0) {
    regenerate_volume(generator, lvl, index, options, results, mode == BrushMode::add ? n : 0, mode == BrushMode::remove ? n : 0);
    changed = true;
  }
  return std::to_string(n) + " cells " + (mode == BrushMode::add ? "added" : "removed") + " in " + v.name;
}

bool run_edits(Generator& generator, level::Level& lvl, const std::vector<std::string>& edits,
               const GenerationOptions& options, std::vector<VolumeResult>& results, bool generate,
               std::map<int, std::vector<uint32_t>>& edited, std::string& error) {
  std::map<size_t, std::pair<long, long>> changes;  // volume -> (added, removed)
  for (const std::string& text : edits) {
    std::string name;
    BrushStroke stroke;
    if (!parse_edit(text, name, stroke, error)) return false;
    size_t index = lvl.volumes.size();
    for (size_t i = 0; i < lvl.volumes.size(); ++i)
      if (lvl.volumes[i].name == name) index = i;
    if (index == lvl.volumes.size()) return error = "--edit: the level has no volume named \"" + name + "\"", false;
    if (lvl.volumes[index].exemplar_scale)
      return error = "--edit: volume " + name + " is at the exemplar's scale (streamed in tiles); edits are for volumes at the node's scale", false;
    const long n = stroke_volume(generator, lvl, index, stroke, error);
    if (n < 0) return error = "--edit: " + error, false;
    (stroke.mode == BrushMode::add ? changes[index].first : changes[index].second) += n;
  }
  for (size_t i = 0; i < lvl.volumes.size(); ++i)
    if (lvl.volumes[i].has_cells) edited[lvl.volumes[i].node] = lvl.volumes[i].cells;
  if (generate)
    for (const auto& [index, c] : changes) regenerate_volume(generator, lvl, index, options, results, c.first, c.second);
  return true;
}

}  // namespace host
