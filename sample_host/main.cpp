// excellgen sample host: loads a glTF level, generates every excellgen volume at
// load time through the C API, and draws the splats with the level's meshes,
// headless (--screenshot) or in a window.
//   sample_host --level L.gltf --screenshot OUT.png [--width W --height H]
//               [--camera yaw,pitch,distance] [--no-generate] [--threads T] [--exact]
//               [--stream-radius M] [--stream-splats N] [--walk STEPS]
//   sample_host --level L.gltf            (interactive window; see README for keys)
#include <excellgen/excellgen_headless.h>

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <thread>

#include <sys/stat.h>

#include "generation.h"
#include "edit_session.h"
#include "host_pool.h"
#include "level_streams.h"
#include "level.h"
#include "mesh_pass.h"
#include "screenshot.h"
#include "streaming.h"
#include "window.h"

namespace {

void log_to_stderr(void*, exg_log_level level, uint32_t id, const char* message) {
  if (level >= EXG_LOG_WARNING) std::fprintf(stderr, "excellgen [%u]: %s\n", id, message);
  if (level >= EXG_LOG_ERROR) host::last_sdk_message = message;
}

int usage() {
  std::fprintf(stderr,
               "usage: sample_host --level FILE.gltf|.glb [--screenshot OUT.png] [--width 1280 --height 720]\n"
               "                   [--camera yaw,pitch,distance] [--no-generate] [--threads T] [--exact]\n"
               "                   [--root DIR] [--max-volumes N] [--max-level-cells N] [--cache DIR]\n"
               "                   [--lod-pixels P] [--splat-budget N] [--frames N]\n"
               "                   [--stream-radius M] [--stream-splats N] [--walk STEPS] [--tiles-per-step K]\n"
               "                   [--edit NAME:add|remove:x,y,z[:r]]... [--save-level OUT.gltf]\n"
               "  --root DIR           files the level names must stay inside DIR (default: the level's folder)\n"
               "  --max-volumes N      volume nodes past N are refused (default 1024)\n"
               "  --max-level-cells N  coarse cells over all volumes; volumes past it are refused (default 65536)\n"
               "  --cache DIR          reuse generated volumes stored in DIR (made if missing); new ones are stored there\n"
               "  --lod-pixels P       a set draws its coarsest level whose cell spans at most P pixels (default 1; 0: full detail)\n"
               "  --splat-budget N     most splats a frame draws; the farthest volumes lose detail first (default 0: no limit)\n"
               "  --frames N           with --screenshot: draw N frames (each re-sorted) and print the median frame time\n"
               "  --edit NAME:add|remove:x,y,z[:r]  a brush stroke on a volume's coarse cells (repeatable), then it regenerates\n"
               "  --save-level OUT     writes the level with the edited volumes' cells (extras.excellgen.cells; exemplar-scale\n"
               "                       volumes: cells_added / cells_removed, lattice cells)\n"
               "  --stream-radius M    exemplar-scale volumes hold their tiles within M metres of the view's focus (default 4)\n"
               "  --stream-splats N    and at most N splats each (default 1000000)\n"
               "  --walk STEPS         with --screenshot: after the picture, fly across the first exemplar-scale volume in\n"
               "                       STEPS steps, streaming up to --tiles-per-step K tiles a step (default 1); a line a step\n");
  return 2;
}

struct Frame {
  host::MeshPass* meshes;
  float vp[16];
  uint32_t width, height;
};

}  // namespace

int main(int argc, char** argv) {
  std::string level_path, screenshot, cache_dir, save_level;
  std::vector<std::string> edits;
  uint32_t width = 1280, height = 720;
  bool generate = true, have_camera = false;
  float camera[3] = {35, 28, 0};
  host::GenerationOptions options;
  host::Detail detail;
  unsigned frames = 1, walk_steps = 0, tiles_per_step = 1;
  float walk_metres = 0;
  host::StreamOptions stream_options;
  level::LoadLimits limits;
  options.threads = std::max(1u, std::thread::hardware_concurrency());
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "sample_host: %s needs a value\n", name);
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--level") level_path = value("--level");
    else if (a == "--screenshot") screenshot = value("--screenshot");
    else if (a == "--width") width = static_cast<uint32_t>(std::strtoul(value("--width"), nullptr, 10));
    else if (a == "--height") height = static_cast<uint32_t>(std::strtoul(value("--height"), nullptr, 10));
    else if (a == "--threads") options.threads = static_cast<unsigned>(std::strtoul(value("--threads"), nullptr, 10));
    else if (a == "--root") limits.root = value("--root");
    else if (a == "--cache") cache_dir = value("--cache");
    else if (a == "--max-volumes" || a == "--max-level-cells") {
      const char* v = value(a.c_str());
      char* end = nullptr;
      const unsigned long long n = std::strtoull(v, &end, 10);
      if (end == v || *end != '\0' || v[0] == '-' || n == 0 || n > (1ull << 40))
        return std::fprintf(stderr, "sample_host: %s needs a whole number in 1..2^40, not \"%s\"\n", a.c_str(), v), 2;
      (a == "--max-volumes" ? limits.max_volumes : options.max_level_cells) = static_cast<size_t>(n);
    }
    else if (a == "--lod-pixels") {
      const char* v = value("--lod-pixels");
      char* end = nullptr;
      detail.lod_pixels = std::strtof(v, &end);
      if (end == v || *end != '\0' || !(detail.lod_pixels >= 0.0f) || !std::isfinite(detail.lod_pixels))
        return std::fprintf(stderr, "sample_host: --lod-pixels needs a number >= 0, not \"%s\"\n", v), 2;
    } else if (a == "--splat-budget" || a == "--frames") {
      const char* v = value(a.c_str());
      char* end = nullptr;
      const unsigned long long n = std::strtoull(v, &end, 10);
      const unsigned long long top = a == "--frames" ? 1000 : 0xffffffffull;
      if (end == v || *end != '\0' || v[0] == '-' || n > top || (a == "--frames" && n == 0))
        return std::fprintf(stderr, "sample_host: %s needs a whole number in %s..%llu, not \"%s\"\n", a.c_str(),
                            a == "--frames" ? "1" : "0", top, v), 2;
      if (a == "--frames") frames = static_cast<unsigned>(n);
      else detail.splat_budget = static_cast<uint32_t>(n);
    }
    else if (a == "--stream-radius" || a == "--walk-metres") {
      const char* v = value(a.c_str());
      char* end = nullptr;
      const float m = std::strtof(v, &end);
      if (end == v || *end != '\0' || !(m > 0.0f) || !std::isfinite(m))
        return std::fprintf(stderr, "sample_host: %s needs a positive number of metres, not \"%s\"\n", a.c_str(), v), 2;
      (a == "--stream-radius" ? stream_options.radius : walk_metres) = m;
    } else if (a == "--stream-splats" || a == "--walk" || a == "--tiles-per-step") {
      const char* v = value(a.c_str());
      char* end = nullptr;
      const unsigned long long n = std::strtoull(v, &end, 10);
      const unsigned long long top = a == "--stream-splats" ? (1ull << 40) : 100000;
      if (end == v || *end != '\0' || v[0] == '-' || n == 0 || n > top)
        return std::fprintf(stderr, "sample_host: %s needs a whole number in 1..%llu, not \"%s\"\n", a.c_str(), top, v), 2;
      if (a == "--stream-splats") stream_options.splat_budget = n;
      else (a == "--walk" ? walk_steps : tiles_per_step) = static_cast<unsigned>(n);
    }
    else if (a == "--edit") edits.push_back(value("--edit"));
    else if (a == "--save-level") save_level = value("--save-level");
    else if (a == "--no-generate") generate = false;
    else if (a == "--exact") options.exact = true;
    else if (a == "--camera") {
      have_camera = std::sscanf(value("--camera"), "%f,%f,%f", &camera[0], &camera[1], &camera[2]) == 3;
      if (!have_camera) return std::fprintf(stderr, "sample_host: --camera needs yaw,pitch,distance\n"), 2;
    } else return usage();
  }
  if (level_path.empty()) return usage();
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    return std::fprintf(stderr, "sample_host: --width/--height must be in 16..8192\n"), 2;
  if (options.threads == 0) options.threads = 1;
  if (walk_steps && screenshot.empty()) return std::fprintf(stderr, "sample_host: --walk needs --screenshot (it is headless)\n"), 2;
  stream_options.exact = options.exact;
  stream_options.enabled = generate;

  exg_context_desc cd;
  std::memset(&cd, 0, sizeof cd);
  cd.struct_size = sizeof cd;
  cd.api_version = EXG_API_VERSION;
  cd.logger.log = log_to_stderr;
  // The host's threads, for the SDK's parallel loops (a lone volume regenerated
  // in the window uses them inside its generation).
  cd.parallel.parallel_for = host::parallel_for_hook;
  cd.parallel.user = &options.threads;
  cd.parallel.workers = options.threads;
  exg_context* ctx = nullptr;
  if (exg_context_create(&cd, &ctx) != EXG_OK) return std::fprintf(stderr, "sample_host: cannot create the context\n"), 1;
  if (!cache_dir.empty()) {
    ::mkdir(cache_dir.c_str(), 0755);  // an existing folder is fine; the SDK checks what is there
    exg_cache_desc cache;
    std::memset(&cache, 0, sizeof cache);
    cache.struct_size = sizeof cache;
    cache.folder = cache_dir.c_str();
    if (exg_context_set_cache(ctx, &cache) != EXG_OK) {
      std::fprintf(stderr, "sample_host: --cache %s: %s\n", cache_dir.c_str(), host::last_sdk_message.c_str());
      exg_context_destroy(ctx);
      return 2;
    }
  }

  const auto t0 = std::chrono::steady_clock::now();
  int rc_save = 0;
  level::Level lvl;
  std::string error;
  if (!level::load_level(level_path, lvl, error, limits)) {
    std::fprintf(stderr, "sample_host: %s\n", error.c_str());
    exg_context_destroy(ctx);
    return 1;
  }
  for (const std::string& w : lvl.warnings) std::fprintf(stderr, "sample_host: %s\n", w.c_str());
  std::printf("level: %s (%zu opaque triangles, %zu volumes)\n", level_path.c_str(), lvl.opaque.size() / 3, lvl.volumes.size());
  // The generator's bundles were made through ctx: they must go before it does.
  std::optional<host::Generator> generator_storage;
  host::Generator& generator = generator_storage.emplace(ctx);
  std::vector<host::VolumeResult> results;
  double bundles_ms = 0, generation_ms = 0;
  if (generate) {
    const auto b0 = std::chrono::steady_clock::now();
    generator.load_bundles(lvl);
    const auto g0 = std::chrono::steady_clock::now();
    generator.generate(lvl, options, results);
    bundles_ms = std::chrono::duration<double, std::milli>(g0 - b0).count();
    generation_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - g0).count();
    for (size_t i = 0; i < results.size(); ++i) {
      const host::VolumeResult& r = results[i];
      if (lvl.volumes[i].exemplar_scale) continue;  // streamed: its line comes with its tiles
      if (!r.error.empty()) std::printf("volume %s: failed: %s\n", r.name.c_str(), r.error.c_str());
      else std::printf("volume %s: splats %zu, ms %.1f, cells %u, inside %.3f\n", r.name.c_str(), r.count, r.ms,
                       r.conditioning_cells, r.inside);
    }
  }
  const double load_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("load_ms: %.1f (%s search, %u threads%s; bundles %.1f ms, generation %.1f ms)\n", load_ms,
              options.exact ? "exact" : "fast", options.threads, generate ? "" : ", --no-generate", bundles_ms,
              generation_ms);
  // Hand edits (--edit), each volume regenerated after its strokes, then saved (--save-level).
  // Strokes on exemplar-scale volumes wait for their streams (after the first fill).
  std::map<int, std::vector<uint32_t>> edited;
  std::map<int, host::LatticeEdits> lattice_edited;
  std::vector<std::pair<size_t, host::BrushStroke>> tiled_strokes;
  auto save_edits = [&] {
    if (save_level.empty()) return 0;
    if (!host::save_level_cells(level_path, save_level, edited, lattice_edited, error)) {
      std::fprintf(stderr, "sample_host: --save-level: %s\n", error.c_str());
      return 1;
    }
    std::printf("saved: %s (%zu volumes with edited cells)\n", save_level.c_str(), edited.size() + lattice_edited.size());
    return 0;
  };
  if (!edits.empty() || !save_level.empty()) {
    if (!host::run_edits(generator, lvl, edits, options, results, generate, edited, tiled_strokes, error) ||
        (!tiled_strokes.empty() && (screenshot.empty() || !generate))) {
      if (error.empty())
        error = "--edit: volume " + lvl.volumes[tiled_strokes[0].first].name +
                " is at the exemplar's scale: its edits need --screenshot and generation (its tiles stream around the view)";
      std::fprintf(stderr, "sample_host: %s\n", error.c_str());
      for (host::VolumeResult& r : results) exg_splats_destroy(r.splats);
      generator_storage.reset();
      exg_context_destroy(ctx);
      return 2;
    }
    if (screenshot.empty()) rc_save = save_edits();
  }

  float centre[3], diag = 0;
  for (int a = 0; a < 3; ++a) {
    centre[a] = 0.5f * (lvl.bounds_min[a] + lvl.bounds_max[a]);
    diag += (lvl.bounds_max[a] - lvl.bounds_min[a]) * (lvl.bounds_max[a] - lvl.bounds_min[a]);
  }
  if (!have_camera) camera[2] = 0.9f * std::sqrt(diag);
  // Frame the volumes (what the level is about) when there are any; exemplar-scale
  // ones cover large parts of the level and are streamed around this view.
  size_t framed = 0;
  for (const level::Volume& v : lvl.volumes) framed += !v.exemplar_scale;
  if (framed) {
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (const level::Volume& v : lvl.volumes)
      if (!v.exemplar_scale)
        for (int a = 0; a < 3; ++a) lo[a] = std::fmin(lo[a], v.world.m[4 * a + 3]), hi[a] = std::fmax(hi[a], v.world.m[4 * a + 3]);
    float spread = 0;
    for (int a = 0; a < 3; ++a) centre[a] = 0.5f * (lo[a] + hi[a]), spread = std::fmax(spread, hi[a] - lo[a]);
    if (!have_camera) camera[2] = std::fmax(1.5f * spread, 0.05f * std::sqrt(diag));
  } else {
    // Only exemplar-scale volumes: look at the middle of the first, on its ground.
    for (const level::Volume& v : lvl.volumes)
      if (v.exemplar_scale) {
        for (int a = 0; a < 3; ++a) centre[a] = 0.5f * (v.box_min[a] + v.box_max[a]);
        centre[1] = level::ground_height(v, centre[0], centre[2]);
        break;
      }
  }
  int rc = rc_save;
  if (!screenshot.empty()) {
    exg_headless_desc hd;
    std::memset(&hd, 0, sizeof hd);
    hd.struct_size = sizeof hd;
    hd.get_instance_proc_addr = vkGetInstanceProcAddr;
    exg_headless* headless = nullptr;
    const exg_result hr = exg_headless_create(ctx, &hd, &headless);
    if (hr != EXG_OK) {
      std::fprintf(stderr, "sample_host: no headless Vulkan device: %s\n", exg_result_string(hr));
      rc = 1;
    } else {
      exg_vulkan_handles handles;
      exg_headless_handles(headless, &handles);
      host::MeshPass meshes;
      if (!meshes.create(handles.physical_device, handles.device, handles.render_pass, lvl.opaque, error)) {
        std::fprintf(stderr, "sample_host: %s\n", error.c_str());
        rc = 1;
      }
      exg_renderer* renderer = exg_headless_renderer(headless);
      const auto added_from = std::chrono::steady_clock::now();
      for (const host::VolumeResult& r : results) {
        uint32_t id = 0;
        const exg_result ar = r.splats ? exg_renderer_add_splats(renderer, r.splats, nullptr, &id) : EXG_OK;
        if (ar != EXG_OK) std::printf("volume %s: not drawn: %s\n", r.name.c_str(), exg_result_string(ar));
      }
      std::printf("renderer: %zu volumes added in %.0f ms (levels of detail built)\n", results.size(),
                  std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - added_from).count());
      // Exemplar-scale volumes: their tiles nearest the view's focus, within the stream's budget.
      std::vector<host::LevelStream> streams;
      double upload_ms = 0;
      host::TileSink sink;
      sink.show = [&](const exg_splats* s) {
        const auto u0 = std::chrono::steady_clock::now();
        uint32_t id = 0;
        if (exg_renderer_add_splats(renderer, s, nullptr, &id) != EXG_OK) id = 0;
        upload_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - u0).count();
        return id;
      };
      sink.hide = [&](uint32_t id) { exg_renderer_remove_set(renderer, id); };
      if (generate) {
        streams = host::open_streams(ctx, generator, lvl, stream_options);
        if (!host::fill_streams(streams, lvl, centre, sink)) rc = 1;
        if (rc == 0 && !tiled_strokes.empty() &&
            !host::run_tile_edits(streams, lvl, tiled_strokes, centre, sink, lattice_edited, error)) {
          std::fprintf(stderr, "sample_host: %s\n", error.c_str());
          rc = 1;
        }
      }
      if (rc == 0 && (!edits.empty() || !save_level.empty())) rc = save_edits();
      const exg_view view =
          host::make_view(host::orbit_pose(centre, camera[0], camera[1], camera[2]), width, height, detail);
      Frame frame{&meshes, {}, width, height};
      host::view_projection(view, frame.vp);
      exg_headless_frame hf;
      std::memset(&hf, 0, sizeof hf);
      const float sky[4] = {0.62f, 0.74f, 0.86f, 1.0f};
      std::memcpy(hf.clear_color, sky, sizeof sky);
      hf.opaque = [](void* user, VkCommandBuffer cmd) {
        const Frame& f = *static_cast<Frame*>(user);
        f.meshes->record(cmd, f.vp, f.width, f.height);
      };
      hf.opaque_user = &frame;
      std::vector<uint8_t> rgba(static_cast<size_t>(width) * height * 4);
      // Frames after the first turn the camera by a thousandth of a degree each,
      // so every one re-sorts like a moving camera's; the picture is the first's.
      std::vector<exg_frame_timings> runs(frames);
      exg_result fr = rc == 0 ? EXG_OK : EXG_ERROR_INTERNAL;
      for (unsigned k = 0; k < frames && fr == EXG_OK; ++k) {
        std::memset(&runs[k], 0, sizeof runs[k]);
        const exg_view turned = k == 0 ? view
                                       : host::make_view(host::orbit_pose(centre, camera[0] + 0.001f * float(k), camera[1],
                                                                          camera[2]),
                                                         width, height, detail);
        fr = exg_headless_render(headless, &turned, &hf, k == 0 ? rgba.data() : nullptr, &runs[k]);
      }
      std::sort(runs.begin(), runs.end(), [](const exg_frame_timings& a, const exg_frame_timings& b) { return a.frame_ms < b.frame_ms; });
      const exg_frame_timings t = runs[runs.size() / 2];
      exg_frame_stats fs;
      std::memset(&fs, 0, sizeof fs);
      fs.struct_size = sizeof fs;
      if (fr == EXG_OK) fr = exg_renderer_frame_stats(renderer, &fs);
      if (fr == EXG_OK && host::write_png_atomic(screenshot, width, height, rgba, error)) {
        std::printf("frame_ms: %.1f (sort %.1f, preprocess %.1f, draw %.1f; %llu splats, %u drawn)%s\n", t.frame_ms,
                    t.sort_ms, t.preprocess_ms, t.draw_ms, static_cast<unsigned long long>(t.splats), t.drawn,
                    frames > 1 ? (" median of " + std::to_string(frames) + " frames").c_str() : "");
        std::printf("detail: lod_pixels %g, budget %u: sets drawn %u (levels %u/%u/%u/%u), culled %u, coarsened %u%s\n",
                    double(detail.lod_pixels), detail.splat_budget, fs.sets_drawn, fs.sets_at_level[0], fs.sets_at_level[1],
                    fs.sets_at_level[2], fs.sets_at_level[3], fs.sets_culled, fs.sets_coarsened,
                    fs.over_budget ? ", over budget" : "");
        std::printf("wrote: %s\n", screenshot.c_str());
      } else {
        std::fprintf(stderr, "sample_host: rendering failed: %s\n", fr != EXG_OK ? exg_result_string(fr) : error.c_str());
        rc = 1;
      }
      if (rc == 0 && walk_steps) {
        if (streams.empty()) {
          std::fprintf(stderr, "sample_host: --walk: the level has no exemplar-scale volume that streams\n");
          rc = 1;
        } else {
          const float walk_camera[3] = {camera[0], camera[1], have_camera ? camera[2] : 2.0f};
          const host::RenderFrame render = [&](const host::CameraPose& pose, double& ms, uint64_t& drawn) {
            const exg_view wv = host::make_view(pose, width, height, detail);
            host::view_projection(wv, frame.vp);
            exg_frame_timings ft;
            std::memset(&ft, 0, sizeof ft);
            const exg_result wr = exg_headless_render(headless, &wv, &hf, nullptr, &ft);
            if (wr != EXG_OK) std::fprintf(stderr, "sample_host: --walk: rendering failed: %s\n", exg_result_string(wr));
            ms = ft.frame_ms, drawn = ft.drawn;
            return wr == EXG_OK;
          };
          if (!host::walk(streams.front(), lvl, walk_steps, walk_metres, tiles_per_step, walk_camera, render, sink, upload_ms))
            rc = 1;
        }
      }
      for (host::LevelStream& s : streams) s.stream->hide_all(sink);
      meshes.destroy();
      exg_headless_destroy(headless);
    }
  } else {
    const std::string save_path = !save_level.empty() ? save_level
                                 : level_path.substr(0, level_path.find_last_of('.')) + ".edited.gltf";
    rc = host::run_window(ctx, lvl, level_path, save_path, generator, results, options, centre, camera, detail, stream_options);
  }
  for (host::VolumeResult& r : results) exg_splats_destroy(r.splats);
  generator_storage.reset();
  exg_context_destroy(ctx);
  return rc;
}
