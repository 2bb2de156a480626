// The host's side of hand edits: strokes applied to a level's volumes (their
// cells taken from the current conditioning the first time), and the edited
// volumes regenerated alone, timed.
#pragma once

#include <map>
#include <utility>
#include <string>
#include <vector>

#include "edit.h"
#include "generation.h"
#include "level.h"
#include "level_streams.h"

namespace host {

// One stroke on volume `v` whose current cells are `cells` (at `resolution`):
// they become v.cells. Returns the cells changed (-1 with `error` when it would
// leave the volume empty).
long stroke_cells(level::Volume& v, std::vector<uint32_t> cells, uint32_t resolution, const BrushStroke& stroke,
                  std::string& error);

// One stroke on volume `index`: its cells become lvl.volumes[index].cells.
// Returns the cells changed (-1 with `error` when its conditioning cannot be built).
long stroke_volume(Generator& generator, level::Level& lvl, size_t index, const BrushStroke& stroke, std::string& error);

// Regenerates volume `index` alone; prints "edit NAME: ... regenerated in T ms".
void regenerate_volume(Generator& generator, const level::Level& lvl, size_t index, const GenerationOptions& options,
                       std::vector<VolumeResult>& results, long added, long removed);

// A click of the brush along the ray (eye, direction) under the cursor: the
// cell it meets in volume `index`, the stroke there, and the volume regenerated
// when cells changed (`changed`). Returns what happened, for the title bar.
std::string brush_click(Generator& generator, level::Level& lvl, size_t index, const float eye[3], const float direction[3],
                        BrushMode mode, float radius, const GenerationOptions& options, std::vector<VolumeResult>& results,
                        bool& changed);

// A click of the brush on an exemplar-scale volume's stream: the lattice cell
// the ray meets (within 4096 cells), the stroke there; shown tiles it changes
// are taken down (the stream brings them back). Same thread as the stream's
// generation. Returns what happened, for the title bar; `changed` when cells changed.
std::string tile_brush_click(LevelStream& stream, const level::Volume& volume, const float eye[3], const float direction[3],
                             BrushMode mode, float radius, TileSink& sink, bool& changed);

// The --edit strokes ("NAME:add|remove:x,y,z[:r]"), then each edited volume
// regenerated (when `generate`); `edited` maps node index -> cells for saving.
// Strokes on exemplar-scale volumes go to `tiled` (volume index, stroke) for
// their streams. false with `error` for a bad stroke or an unknown volume.
bool run_edits(Generator& generator, level::Level& lvl, const std::vector<std::string>& edits,
               const GenerationOptions& options, std::vector<VolumeResult>& results, bool generate,
               std::map<int, std::vector<uint32_t>>& edited, std::vector<std::pair<size_t, BrushStroke>>& tiled,
               std::string& error);

// The strokes on exemplar-scale volumes, after their streams were filled: each
// applied, the changed tiles regenerated around `focus`; prints "edit NAME:
// +A -R cells, K tiles changed (S shown), regenerated in T ms". Fills `saved`
// (node -> the volume's net edits). false with `error` when a stroke fails.
bool run_tile_edits(std::vector<LevelStream>& streams, const level::Level& lvl,
                    const std::vector<std::pair<size_t, BrushStroke>>& strokes, const float focus[3], TileSink& sink,
                    std::map<int, LatticeEdits>& saved, std::string& error);

}  // namespace host
