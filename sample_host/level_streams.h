// The level's exemplar-scale volumes, each streamed by a TileStream: opened
// once the level is loaded, filled around the view's focus before the first
// picture, and (headless --walk) walked across to measure streaming.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "generation.h"
#include "level.h"
#include "screenshot.h"
#include "streaming.h"

namespace host {

struct LevelStream {
  size_t volume = 0;  // index in level.volumes
  std::unique_ptr<TileStream> stream;
  double fill_ms = 0;
};

// A stream for every exemplar-scale volume; one that cannot open prints
// "volume NAME: failed: REASON" and is left out (the rest of the level loads).
std::vector<LevelStream> open_streams(exg_context* ctx, Generator& generator, const level::Level& level,
                                      const StreamOptions& options);
// Generates each stream's planned tiles for `focus` and prints its volume line
// ("volume NAME: splats N, ms T, tiles K") and a stream line; false when a
// tile failed (printed).
bool fill_streams(std::vector<LevelStream>& streams, const level::Level& level, const float focus[3], TileSink& sink);

// The walk's path: `metres` long (0: 80% of the box) through the middle of the
// volume's box along its longer plan axis, on the ground; the focus of step k of n.
void walk_focus(const level::Volume& volume, unsigned k, unsigned n, float metres, float focus[3]);

// Draws one frame of the view (the host's renderer); false when it fails.
using RenderFrame = std::function<bool(const CameraPose& pose, double& frame_ms, uint64_t& drawn)>;
// Walks the camera (orbiting the focus at yaw, pitch, distance) along the path in
// `steps` steps, streaming up to tiles_per_step tiles a step, one frame a step;
// prints a line a step and a summary ("walk: ...").
bool walk(LevelStream& stream, const level::Level& level, unsigned steps, float metres, unsigned tiles_per_step,
          const float camera[3], const RenderFrame& render, TileSink& sink, const double& upload_ms);

}  // namespace host
