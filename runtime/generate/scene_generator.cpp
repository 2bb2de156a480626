#include "generate/scene_generator.h"

#include <chrono>
#include <cmath>

#include "generate/assemble/transform_scene.h"
#include "generate/assemble/voxel_nn.h"
#include "generate/gca/bundle_weights.h"

namespace exg {
namespace {

double ms_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

Status PreparedExemplar::prepare(const Bundle& bundle, const Parallel& par) {
  if (!bundle.loaded()) return Status(StatusCode::invalid_argument, "the bundle is not loaded");
  EXG_RETURN_IF_ERROR(gca::weights_from_bundle(bundle, weights_));
  fine_ = bundle.metadata().fine_resolution;
  coarse_ = bundle.metadata().coarse_resolution;
  VoxelSet fine;
  EXG_RETURN_IF_ERROR(gca::exemplar_level(bundle, fine_, fine));
  // The conditioning cell (fine voxels a side) for the coarse context term.
  EXG_RETURN_IF_ERROR(patches_.build(fine, par, coarse_ > 0 ? fine_ / coarse_ : 0));
  bundle_ = &bundle;
  return Status();
}

size_t scene_bytes(size_t n, int sh_degree) {
  return n * sizeof(float) * (3 + 3 + 4 + 1 + 3 * static_cast<size_t>(sh_coeff_count(sh_degree)));
}

Status check_result_budget(size_t splats, int sh_degree, size_t budget_bytes) {
  const size_t bytes = scene_bytes(splats, sh_degree);
  if (budget_bytes == 0 || bytes <= budget_bytes) return Status();
  return Status(StatusCode::out_of_memory, "the result (" + std::to_string(splats) + " splats, " + std::to_string(bytes) +
                                               " bytes) is over the memory budget of " + std::to_string(budget_bytes) +
                                               " bytes");
}

Status assemble_gaussians(const Bundle& bundle, const VoxelSet& generated, const std::vector<uint32_t>& source,
                          float max_scale_voxels, GaussianScene& out) {
  EXG_RETURN_IF_ERROR(assemble_matched(bundle, generated, source, out));
  const float limit = std::log(max_scale_voxels * 2.0f / static_cast<float>(generated.resolution));
  for (float& s : out.log_scales) s = std::min(s, limit);
  return Status();
}

Status generate_voxels(const PreparedExemplar& ex, const VoxelSet& cond, const GenerationConfig& c, PipelineStage last,
                       const Parallel& par, GeneratedVoxels& out, SceneGenerateStats* stats, SceneWorkspace* workspace) {
  const auto t0 = std::chrono::steady_clock::now();
  if (ex.fine_resolution() == 0) return Status(StatusCode::invalid_argument, "the exemplar is not prepared");
  if (cond.resolution != ex.coarse_resolution())
    return Status(StatusCode::invalid_argument, "conditioning resolution " + std::to_string(cond.resolution) +
                                                    " is not the bundle's coarse resolution " +
                                                    std::to_string(ex.coarse_resolution()));
  if (cond.size() == 0) return Status(StatusCode::invalid_argument, "the conditioning is empty");
  EXG_RETURN_IF_ERROR(validate_generation_config(c));
  SceneWorkspace local;
  SceneWorkspace& ws = workspace ? *workspace : local;
  SceneGenerateStats st;
  st.conditioning_cells = static_cast<uint32_t>(cond.size());
  out = GeneratedVoxels();

  VoxelSet gca_out;
  EXG_RETURN_IF_ERROR(gca::generate(ex.weights(), cond, ex.fine_resolution(), gca_stage(c), par, gca_out, nullptr, &ws.gca));
  const auto t1 = std::chrono::steady_clock::now();
  st.gca_ms = ms_between(t0, t1);
  st.gca_voxels = static_cast<uint32_t>(gca_out.size());
  if (gca_out.size() == 0) return Status(StatusCode::internal, "the network generated no voxels for this conditioning");
  if (last == PipelineStage::gca) {
    out.voxels = std::move(gca_out);
  } else {
    patch::PatchStats ps;
    const patch::PatchParams pp = patch_stage(c, ex.fine_resolution() / ex.coarse_resolution());
    EXG_RETURN_IF_ERROR(patch::patch_consistency(ex.patches(), gca_out, pp, par, out.voxels, out.source, &ps, &ws.patch));
    st.patch_ms = ms_between(t1, std::chrono::steady_clock::now());
    st.coherence = ps.mean_distance;
    st.balance_ms = ps.balance_ms;
  }
  st.voxels = static_cast<uint32_t>(out.voxels.size());
  st.voxel_digest = voxel_digest(out.voxels);
  st.total_ms = ms_between(t0, std::chrono::steady_clock::now());
  if (stats) *stats = st;
  return Status();
}

Status generate_canonical_scene(const PreparedExemplar& ex, const VoxelSet& cond, const GenerationConfig& c,
                                const Parallel& par, GaussianScene& out, SceneGenerateStats* stats,
                                SceneWorkspace* workspace) {
  // Working memory is bounded by the GCA's max_voxels; the result's size is
  // known exactly once the sources are, and checked against the budget before
  // any splat of it is allocated.
  const auto t0 = std::chrono::steady_clock::now();
  GeneratedVoxels g;
  SceneGenerateStats st;
  EXG_RETURN_IF_ERROR(generate_voxels(ex, cond, c, PipelineStage::patch, par, g, &st, workspace));
  const auto t2 = std::chrono::steady_clock::now();
  const GaussianBankView& bank = ex.bundle().bank();
  size_t total = 0;
  for (uint32_t s : g.source) total += bank.cell_offsets[s + 1] - bank.cell_offsets[s];
  EXG_RETURN_IF_ERROR(check_result_budget(total, static_cast<int>(bank.sh_degree), c.memory_budget_bytes));
  EXG_RETURN_IF_ERROR(assemble_gaussians(ex.bundle(), g.voxels, g.source, c.max_scale_voxels, out));
  const auto t3 = std::chrono::steady_clock::now();
  st.splats = out.size();
  st.assemble_ms = ms_between(t2, t3);
  st.total_ms = ms_between(t0, t3);
  if (stats) *stats = st;
  return Status();
}

Status generate_scene(const PreparedExemplar& ex, const VoxelSet& cond, const GenerationConfig& p,
                      const Parallel& par, GaussianScene& out, SceneGenerateStats* stats, SceneWorkspace* workspace) {
  const auto t0 = std::chrono::steady_clock::now();
  SceneGenerateStats st;
  EXG_RETURN_IF_ERROR(generate_canonical_scene(ex, cond, p, par, out, &st, workspace));
  transform_scene(p.placement, out);
  const double placed_ms = ms_between(t0, std::chrono::steady_clock::now()) - st.total_ms;
  st.assemble_ms += placed_ms;
  st.total_ms += placed_ms;
  if (stats) *stats = st;
  return Status();
}

}  // namespace exg
