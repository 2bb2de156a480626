#include "level_streams.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace host {

std::vector<LevelStream> open_streams(exg_context* ctx, Generator& generator, const level::Level& level,
                                      const StreamOptions& options) {
  std::vector<LevelStream> out;
  for (size_t i = 0; options.enabled && i < level.volumes.size(); ++i) {
    const level::Volume& v = level.volumes[i];
    if (!v.exemplar_scale) continue;
    std::string error;
    exg_bundle* b = generator.bundle(v.bundle, error);
    LevelStream s;
    s.volume = i;
    s.stream = std::make_unique<TileStream>(ctx);
    if (!b || !s.stream->open(b, v, options, error)) {
      std::printf("volume %s: failed: %s\n", v.name.c_str(), error.c_str());
      continue;
    }
    out.push_back(std::move(s));
  }
  return out;
}

bool fill_streams(std::vector<LevelStream>& streams, const level::Level& level, const float focus[3], TileSink& sink) {
  bool ok = true;
  for (LevelStream& s : streams) {
    const level::Volume& v = level.volumes[s.volume];
    const auto t0 = std::chrono::steady_clock::now();
    StepReport r;
    do r = step(*s.stream, focus, 1u << 30, sink);
    while (r.error.empty() && !r.complete);
    s.fill_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!r.error.empty()) {
      std::printf("volume %s: failed: tile generation: %s\n", v.name.c_str(), r.error.c_str());
      ok = false;
      continue;
    }
    const TileStream& t = *s.stream;
    std::vector<double> ms = t.tile_ms();
    std::sort(ms.begin(), ms.end());
    std::printf("volume %s: splats %llu, ms %.1f, tiles %zu\n", v.name.c_str(),
                static_cast<unsigned long long>(t.resident_splats()), s.fill_ms, t.held().size());
    std::printf("stream %s: tiles %zu of %.3f m in the volume; generated %llu (ms per tile median %.0f, max %.0f), held "
                "%zu within %.2f m of the focus, splats %llu of a budget of %llu\n",
                v.name.c_str(), t.tile_count(), double(t.tile_metres()), static_cast<unsigned long long>(t.generated()),
                ms.empty() ? 0.0 : ms[ms.size() / 2], ms.empty() ? 0.0 : ms.back(), t.held().size(),
                double(t.options().radius), static_cast<unsigned long long>(t.resident_splats()),
                static_cast<unsigned long long>(t.options().splat_budget));
    // Where a brush stroke (--edit NAME:...:x,y,z) meets the ground under the focus: its lattice cell.
    const float ground[3] = {focus[0], level::ground_height(v, focus[0], focus[2]), focus[2]};
    long cell[3];
    for (int a = 0; a < 3; ++a) cell[a] = static_cast<long>(std::floor(ground[a] / t.cell_metres()));
    std::printf("stream %s: the ground under the focus is lattice cell %ld,%ld,%ld (%.4f m cells)\n", v.name.c_str(), cell[0],
                cell[1], cell[2], double(t.cell_metres()));
    if (t.refused())
      std::printf("stream %s: %llu tiles not drawn: over the budget or the renderer's capacity (--stream-splats)\n",
                  v.name.c_str(), static_cast<unsigned long long>(t.refused()));
  }
  return ok;
}

void walk_focus(const level::Volume& v, unsigned k, unsigned n, float metres, float focus[3]) {
  const int axis = v.box_max[0] - v.box_min[0] >= v.box_max[2] - v.box_min[2] ? 0 : 2;
  for (int a = 0; a < 3; ++a) focus[a] = 0.5f * (v.box_min[a] + v.box_max[a]);
  const float most = 0.8f * (v.box_max[axis] - v.box_min[axis]);
  const float length = metres > 0 ? std::min(metres, most) : most;
  const float t = n > 1 ? static_cast<float>(k) / static_cast<float>(n - 1) : 0.5f;
  focus[axis] += (t - 0.5f) * length;
  focus[1] = level::ground_height(v, focus[0], focus[2]);
}

bool walk(LevelStream& s, const level::Level& level, unsigned steps, float metres, unsigned tiles_per_step,
          const float camera[3], const RenderFrame& render, TileSink& sink, const double& upload_ms) {
  const level::Volume& v = level.volumes[s.volume];
  TileStream& t = *s.stream;
  std::vector<double> tile_ms, frame_ms;
  uint64_t most_resident = 0, generated = 0;
  unsigned lagging = 0;
  for (unsigned k = 0; k < steps; ++k) {
    float focus[3];
    walk_focus(v, k, steps, metres, focus);
    const double upload_before = upload_ms;
    const StepReport r = step(t, focus, tiles_per_step, sink);
    if (!r.error.empty()) return std::printf("walk %u/%u: failed: tile generation: %s\n", k + 1, steps, r.error.c_str()), false;
    double fm = 0;
    uint64_t drawn = 0;
    if (!render(orbit_pose(focus, camera[0], camera[1], camera[2]), fm, drawn)) return false;
    tile_ms.insert(tile_ms.end(), r.ms.begin(), r.ms.end());
    frame_ms.push_back(fm);
    generated += r.generated;
    most_resident = std::max<uint64_t>(most_resident, t.resident_splats());
    lagging += !r.complete;
    double step_ms = 0;
    for (double m : r.ms) step_ms += m;
    std::printf("walk %u/%u: focus (%.2f, %.2f): generated %u (%.0f ms, upload %.0f ms), evicted %zu, held %zu tiles, "
                "%llu splats (budget %llu)%s, frame %.0f ms, drawn %llu\n",
                k + 1, steps, double(focus[0]), double(focus[2]), r.generated, step_ms, upload_ms - upload_before, r.evicted,
                t.held().size(), static_cast<unsigned long long>(t.resident_splats()),
                static_cast<unsigned long long>(t.options().splat_budget), r.complete ? "" : ", behind", fm,
                static_cast<unsigned long long>(drawn));
  }
  std::sort(tile_ms.begin(), tile_ms.end());
  std::sort(frame_ms.begin(), frame_ms.end());
  auto pick = [](const std::vector<double>& x, double q) { return x.empty() ? 0.0 : x[static_cast<size_t>(q * double(x.size() - 1))]; };
  std::printf("walk: %u steps, %llu tiles generated (ms per tile median %.0f, p90 %.0f, max %.0f), most resident %llu "
              "splats of a %llu budget, %u steps behind the plan, frame ms median %.0f\n",
              steps, static_cast<unsigned long long>(generated), pick(tile_ms, 0.5), pick(tile_ms, 0.9), pick(tile_ms, 1.0),
              static_cast<unsigned long long>(most_resident), static_cast<unsigned long long>(t.options().splat_budget),
              lagging, pick(frame_ms, 0.5));
  return true;
}

}  // namespace host
