#include "generation.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>

#include "host_pool.h"

namespace host {

void placement_of(const level::Mat4& w, exg_placement& p, float axis[3], bool& mirrored) {
  std::memset(&p, 0, sizeof p);
  float s[3], R[9];
  for (int c = 0; c < 3; ++c) {
    s[c] = std::sqrt(w.m[c] * w.m[c] + w.m[4 + c] * w.m[4 + c] + w.m[8 + c] * w.m[8 + c]);
    for (int r = 0; r < 3; ++r) R[3 * r + c] = s[c] > 0 ? w.m[4 * r + c] / s[c] : 0;
  }
  const float det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) + R[2] * (R[3] * R[7] - R[4] * R[6]);
  mirrored = det < 0;
  const float scale = std::fmax(s[0], std::fmax(s[1], s[2]));
  std::memcpy(p.rotation, R, sizeof R);
  for (int r = 0; r < 3; ++r) p.translation[r] = w.m[4 * r + 3];
  p.scale = scale;
  for (int a = 0; a < 3; ++a) axis[a] = scale > 0 ? s[a] / scale : 0;
}

Generator::~Generator() {
  for (auto& [path, b] : bundles_) exg_bundle_destroy(b);
}

exg_bundle* Generator::bundle(const std::string& path, std::string& error) {
  auto it = bundles_.find(path);
  if (it != bundles_.end()) return it->second;
  auto bad = bundle_errors_.find(path);
  if (bad != bundle_errors_.end()) return error = bad->second, nullptr;
  exg_bundle* b = nullptr;
  const exg_result r = exg_bundle_load_file(ctx_, path.c_str(), &b);
  if (r != EXG_OK) {
    error = "bundle " + path + ": " + exg_result_string(r);
    if (!last_sdk_message.empty()) error += " (" + last_sdk_message + ")";
    bundle_errors_[path] = error;
    return nullptr;
  }
  bundles_[path] = b;
  return b;
}

namespace {

struct Job {
  const level::Volume* volume;
  exg_bundle* bundle;
  exg_context* ctx;
  GenerationOptions options;
  VolumeResult* result;
  exg_conditioning* conditioning;  // owned: the job destroys it
  uint32_t cells;
};

std::string describe(exg_result r) {
  return std::string(exg_result_string(r)) + (last_sdk_message.empty() ? "" : " (" + last_sdk_message + ")");
}

// The volume's conditioning in its node frame (box or mesh, scaled by the
// node's aspect); nullptr with the reason when the node cannot be a volume.
exg_conditioning* make_conditioning(exg_context* ctx, const exg_bundle* bundle, const level::Volume& volume,
                                    std::string& error) {
  exg_placement placement;
  float axis[3];
  bool mirrored = false;
  placement_of(volume.world, placement, axis, mirrored);
  if (mirrored) return error = "the node's transform mirrors (negative determinant)", nullptr;
  if (!(placement.scale > 0) || axis[0] <= 0 || axis[1] <= 0 || axis[2] <= 0)
    return error = "the node's transform is degenerate (zero scale)", nullptr;
  exg_conditioning* cond = nullptr;
  exg_result r;
  if (volume.has_cells) {
    r = exg_conditioning_from_cells(ctx, bundle, volume.cells.data(), volume.cells.size() / 3, &cond);
  } else if (volume.is_mesh) {
    std::vector<float> p = volume.local_positions;
    float reach = 0;
    for (size_t i = 0; i < p.size(); ++i) {
      p[i] *= axis[i % 3];
      reach = std::fmax(reach, std::fabs(p[i]));
    }
    if (reach > 1.001f)
      return error = "the volume is too large for the grid: its mesh reaches " + std::to_string(reach) +
                     " (node-local units, after its aspect), the grid is [-1, 1]^3",
             nullptr;
    r = exg_conditioning_from_mesh(ctx, bundle, p.data(), p.size() / 3, volume.indices.data(), volume.indices.size(),
                                   EXG_MESH_SURFACE, &cond);
  } else {
    const float centre[3] = {0, 0, 0};
    r = exg_conditioning_from_box(ctx, bundle, centre, axis, nullptr, &cond);
  }
  if (r != EXG_OK) return error = "conditioning: " + describe(r), nullptr;
  return cond;
}

void run_job(Job& j) {
  const auto t0 = std::chrono::steady_clock::now();
  VolumeResult& out = *j.result;
  exg_placement placement;
  float axis[3];
  bool mirrored = false;
  placement_of(j.volume->world, placement, axis, mirrored);
  exg_conditioning* cond = j.conditioning;
  out.conditioning_cells = j.cells;
  exg_result r;
  exg_generate_desc g;
  std::memset(&g, 0, sizeof g);
  g.struct_size = sizeof g;
  g.conditioning = cond;
  g.seed = j.volume->seed + j.options.seed_offset;
  g.placement = placement;
  g.search = j.options.exact ? EXG_SEARCH_EXACT : EXG_SEARCH_FAST;
  g.memory_budget_bytes = size_t(512) << 20;
  r = exg_generate(j.ctx, j.bundle, &g, &out.splats);
  exg_conditioning_destroy(cond);
  if (r != EXG_OK) return void(out.error = "generation: " + describe(r));
  exg_splats_data d;
  exg_splats_view(out.splats, &d);
  out.count = d.count;
  // Back into the node frame: R^T (p - t) / scale, per axis / aspect; inside the
  // unit cube dilated by one coarse cell (1/8 of the canonical half size).
  size_t inside = 0;
  for (size_t i = 0; i < d.count; ++i) {
    float q[3];
    for (int a = 0; a < 3; ++a) q[a] = d.positions[3 * i + a] - placement.translation[a];
    bool in = true;
    for (int a = 0; a < 3; ++a) {
      const float c = (placement.rotation[a] * q[0] + placement.rotation[3 + a] * q[1] + placement.rotation[6 + a] * q[2]) /
                      placement.scale;
      in = in && std::fabs(c) <= axis[a] + 0.125f;
    }
    inside += in;
  }
  out.inside = d.count ? static_cast<double>(inside) / static_cast<double>(d.count) : 0;
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

void Generator::load_bundles(const level::Level& level) {
  std::string error;
  for (const level::Volume& v : level.volumes) bundle(v.bundle, error);
}

void Generator::generate(const level::Level& level, const GenerationOptions& options, std::vector<VolumeResult>& results) {
  if (results.size() != level.volumes.size()) results.resize(level.volumes.size());
  std::vector<Job> jobs;
  size_t total_cells = 0;
  for (size_t i = 0; i < level.volumes.size(); ++i) {
    if (options.only >= 0 && static_cast<size_t>(options.only) != i) continue;
    exg_splats_destroy(results[i].splats);
    results[i] = VolumeResult();
    results[i].name = level.volumes[i].name;
    if (level.volumes[i].exemplar_scale) continue;
    std::string error;
    exg_bundle* b = bundle(level.volumes[i].bundle, error);
    if (!b) {
      results[i].error = error;
      continue;
    }
    // Conditioning first, in node order, so the level's cell total is capped
    // the same way whatever the thread count.
    exg_conditioning* cond = make_conditioning(ctx_, b, level.volumes[i], error);
    if (!cond) {
      results[i].error = error;
      continue;
    }
    const uint32_t* cells = nullptr;
    size_t count = 0;
    exg_conditioning_cells(cond, &cells, &count);
    if (total_cells + count > options.max_level_cells) {
      results[i].error = "refused: its " + std::to_string(count) + " coarse cells would take the level past " +
                         std::to_string(options.max_level_cells) + " (the host's limit, --max-level-cells)";
      exg_conditioning_destroy(cond);
      continue;
    }
    total_cells += count;
    jobs.push_back({&level.volumes[i], b, ctx_, options, &results[i], cond, static_cast<uint32_t>(count)});
  }
  struct Shared {
    std::vector<Job>* jobs;
    std::mutex mutex;
    size_t done = 0;
    std::chrono::steady_clock::time_point start;
  } shared{&jobs, {}, 0, std::chrono::steady_clock::now()};
  // The loop over volumes goes through the same parallel_for hook the SDK was
  // given (main registers host::parallel_for_hook); the SDK's own loops inside
  // each volume then run inline on that worker.
  const unsigned threads = options.threads;
  parallel_for_hook(const_cast<unsigned*>(&threads), static_cast<uint32_t>(jobs.size()),
               [](void* data, uint32_t i) {
                 Shared& s = *static_cast<Shared*>(data);
                 run_job((*s.jobs)[i]);
                 std::lock_guard<std::mutex> lock(s.mutex);
                 ++s.done;
                 const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - s.start).count();
                 std::fprintf(stderr, "generating: %zu/%zu volumes, %.1f s elapsed, %.1f s left (est.)\n", s.done,
                              s.jobs->size(), sec, sec / static_cast<double>(s.done) * static_cast<double>(s.jobs->size() - s.done));
               },
               &shared);
}

bool Generator::conditioning_cells(const level::Volume& volume, std::vector<uint32_t>& cells, uint32_t& resolution,
                                   std::string& error) {
  exg_bundle* b = bundle(volume.bundle, error);
  if (!b) return false;
  exg_bundle_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  exg_bundle_get_info(b, &info);
  resolution = info.coarse_resolution;
  exg_conditioning* c = make_conditioning(ctx_, b, volume, error);
  if (!c) return false;
  const uint32_t* xyz = nullptr;
  size_t n = 0;
  exg_conditioning_cells(c, &xyz, &n);
  cells.assign(xyz, xyz + 3 * n);
  exg_conditioning_destroy(c);
  return true;
}

std::vector<float> Generator::conditioning_centres(const level::Volume& volume, float& cell_size) {
  std::vector<float> out;
  cell_size = 0;
  if (volume.exemplar_scale) return out;  // its cells are the streamed tiles
  std::string error;
  std::vector<uint32_t> cells;
  uint32_t resolution = 0;
  if (!conditioning_cells(volume, cells, resolution, error)) return out;
  exg_placement p;
  float axis[3];
  bool mirrored;
  placement_of(volume.world, p, axis, mirrored);
  const float R = static_cast<float>(resolution);
  cell_size = 2.0f / R * p.scale;
  for (size_t i = 0; i + 2 < cells.size(); i += 3) {
    float local[3], w[3];
    for (int a = 0; a < 3; ++a) local[a] = (-1.0f + (static_cast<float>(cells[i + a]) + 0.5f) * 2.0f / R) * p.scale;
    for (int r = 0; r < 3; ++r)
      w[r] = p.rotation[3 * r] * local[0] + p.rotation[3 * r + 1] * local[1] + p.rotation[3 * r + 2] * local[2] + p.translation[r];
    out.insert(out.end(), w, w + 3);
  }
  return out;
}

}  // namespace host
