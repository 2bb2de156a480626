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

std::string tile_brush_click(LevelStream& s, const level::Volume& v, const float eye[3], const float direction[3],
                             BrushMode mode, float radius, TileSink& sink, bool& changed) {
  changed = false;
  BrushStroke stroke;
  stroke.mode = mode;
  stroke.radius = radius;
  auto occupied = [&](const int32_t* c) { return s.stream->has_cell({c[0], c[1], c[2]}); };
  if (!pick_lattice_cell(s.stream->cell_metres(), occupied, eye, direction, mode, 4096, stroke.centre))
    return "the brush missed " + v.name;
  TileEdit report;
  std::string error;
  if (!s.stream->edit(stroke, sink, report, error)) return v.name + ": " + error;
  changed = report.added + report.removed > 0;
  char line[160];
  std::snprintf(line, sizeof line, "%zu cells %s in %s, %zu tiles changed (%zu shown, streaming again)",
                report.added + report.removed, mode == BrushMode::add ? "added" : "removed", v.name.c_str(),
                report.tiles_changed, report.hidden);
  return line;
}

bool run_edits(Generator& generator, level::Level& lvl, const std::vector<std::string>& edits,
               const GenerationOptions& options, std::vector<VolumeResult>& results, bool generate,
               std::map<int, std::vector<uint32_t>>& edited, std::vector<std::pair<size_t, BrushStroke>>& tiled,
               std::string& error) {
  std::map<size_t, std::pair<long, long>> changes;  // volume -> (added, removed)
  for (const std::string& text : edits) {
    std::string name;
    BrushStroke stroke;
    if (!parse_edit(text, name, stroke, error)) return false;
    size_t index = lvl.volumes.size();
    for (size_t i = 0; i < lvl.volumes.size(); ++i)
      if (lvl.volumes[i].name == name) index = i;
    if (index == lvl.volumes.size()) return error = "--edit: the level has no volume named \"" + name + "\"", false;
    if (lvl.volumes[index].exemplar_scale) {  // its tiles stream: edited once they are there
      tiled.emplace_back(index, stroke);
      continue;
    }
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

bool run_tile_edits(std::vector<LevelStream>& streams, const level::Level& lvl,
                    const std::vector<std::pair<size_t, BrushStroke>>& strokes, const float focus[3], TileSink& sink,
                    std::map<int, LatticeEdits>& saved, std::string& error) {
  for (const auto& [index, stroke] : strokes) {
    const level::Volume& v = lvl.volumes[index];
    LevelStream* s = nullptr;
    for (LevelStream& candidate : streams)
      if (candidate.volume == index) s = &candidate;
    if (!s) return error = "--edit: volume " + v.name + " does not stream (it failed to open)", false;
    const auto t0 = std::chrono::steady_clock::now();
    TileEdit report;
    if (!s->stream->edit(stroke, sink, report, error)) return error = "--edit: volume " + v.name + ": " + error, false;
    const auto t1 = std::chrono::steady_clock::now();
    StepReport r;
    unsigned regenerated = 0;
    do {
      r = step(*s->stream, focus, 1u << 30, sink);
      regenerated += r.generated;
    } while (r.error.empty() && !r.complete);
    if (!r.error.empty()) return error = "--edit: volume " + v.name + ": tile generation: " + r.error, false;
    const auto t2 = std::chrono::steady_clock::now();
    const int32_t* cells = nullptr;
    size_t count = 0;
    s->stream->cells(cells, count);
    std::printf("edit %s: +%zu -%zu cells (%zu now), %zu tiles changed (%zu shown), regenerated in %.1f ms (%u tiles; the edit %.1f ms)\n",
                v.name.c_str(), report.added, report.removed, count, report.tiles_changed, report.hidden,
                std::chrono::duration<double, std::milli>(t2 - t0).count(), regenerated,
                std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  for (const LevelStream& s : streams) {
    std::vector<int32_t> added = s.stream->cells_added(), removed = s.stream->cells_removed();
    if (!added.empty() || !removed.empty() || !lvl.volumes[s.volume].lattice_added.empty() ||
        !lvl.volumes[s.volume].lattice_removed.empty())
      saved[lvl.volumes[s.volume].node] = {std::move(added), std::move(removed)};
  }
  return true;
}

}  // namespace host
