// exg_generate: the whole runtime generation for one volume, its result copied
// into one block from the host's allocator so the host owns all of its memory.
#include <cmath>
#include <cstring>

#include "api/api_internal.h"
#include "api/sized_struct.h"

namespace {

size_t align64(size_t n) { return (n + 63) / 64 * 64; }

// The one translation from the C descriptor: a zero field means the documented
// default (generate/generation_defaults.h), the same the CLI uses.
exg_result translate_desc(const exg_context* ctx, const exg_generate_desc& d, exg::GenerationConfig& p, const char* fn) {
  auto bad = [&](const std::string& m) {
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT, std::string(fn) + ": " + m);
  };
  namespace defaults = exg::defaults;
  p = exg::GenerationConfig();
  if (d.seed != 0) p.seed = d.seed;
  if (d.gca_steps != 0) p.gca_steps = d.gca_steps;
  if (d.gca_mode_steps != 0) p.gca_mode_steps = d.gca_mode_steps;
  if (p.gca_steps > defaults::kMaxSteps || p.gca_mode_steps > defaults::kMaxSteps)
    return bad("gca_steps and gca_mode_steps must be at most " + std::to_string(defaults::kMaxSteps));
  if (d.patch_iterations != 0) p.patch_iterations = d.patch_iterations;
  p.vote_iterations = d.patch_vote_iterations != 0 ? d.patch_vote_iterations
                                                   : std::min(defaults::kVoteIterations, p.patch_iterations);
  if (d.patch_feature_weight != 0) p.feature_weight = d.patch_feature_weight;
  const uint32_t search = exg::api::enum_bits(d.search);  // any 32-bit value may come from C
  if (search != static_cast<uint32_t>(EXG_SEARCH_EXACT) && search != static_cast<uint32_t>(EXG_SEARCH_FAST))
    return bad("unknown search mode");
  p.search = search == static_cast<uint32_t>(EXG_SEARCH_FAST) ? exg::patch::SearchMode::fast : exg::patch::SearchMode::exact;
  p.memory_budget_bytes = d.memory_budget_bytes;
  if (d.flags & ~(EXG_GENERATE_STRICT_VOTE | EXG_GENERATE_PLAIN_SOURCES | EXG_GENERATE_NO_COARSE_CONTEXT))
    return bad("unknown flag bits in flags");
  p.keep_coverage = (d.flags & EXG_GENERATE_STRICT_VOTE) == 0;
  p.coarse_context = (d.flags & EXG_GENERATE_NO_COARSE_CONTEXT) == 0;
  if (d.flags & EXG_GENERATE_PLAIN_SOURCES) p.source_balance = 0;
  const exg::Status pst = exg::patch::validate_patch_params(exg::patch_stage(p, 1));
  if (!pst.ok()) return bad(pst.message());
  bool zero = true;
  for (float v : d.placement.rotation) zero = zero && v == 0;
  if (!zero) {
    for (int i = 0; i < 9; ++i) {
      if (!std::isfinite(d.placement.rotation[i])) return bad("placement rotation is not finite");
      p.placement.R.m[i] = d.placement.rotation[i];
    }
    const exg::Mat3 rrt = exg::mul(p.placement.R, exg::transpose(p.placement.R));
    for (int i = 0; i < 9; ++i)
      if (std::fabs(rrt.m[i] - (i % 4 == 0 ? 1.0f : 0.0f)) > 1e-3f) return bad("placement rotation is not orthonormal");
    const exg::Mat3& r = p.placement.R;
    const float det = r(0, 0) * (r(1, 1) * r(2, 2) - r(1, 2) * r(2, 1)) - r(0, 1) * (r(1, 0) * r(2, 2) - r(1, 2) * r(2, 0)) +
                      r(0, 2) * (r(1, 0) * r(2, 1) - r(1, 1) * r(2, 0));
    if (det < 0) return bad("placement rotation is a reflection (determinant -1)");
  }
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(d.placement.translation[a])) return bad("placement translation is not finite");
    p.placement.t[a] = d.placement.translation[a];
  }
  p.placement.scale = d.placement.scale != 0 ? d.placement.scale : 1.0f;
  if (!(p.placement.scale > 0) || !std::isfinite(p.placement.scale)) return bad("placement scale must be positive and finite");
  return EXG_OK;
}

}  // namespace

namespace exg::api {

exg_result translate_generate_desc(const exg_context* ctx, const exg_generate_desc& d, GenerationConfig& out, const char* fn) {
  return translate_desc(ctx, d, out, fn);
}

exg_result make_splats(exg_context* ctx, const GaussianScene& scene, const char* fn, exg_splats** out) {
  *out = nullptr;
  const size_t n = scene.size();
  const size_t sizes[5] = {scene.positions.size(), scene.log_scales.size(), scene.rotations.size(),
                           scene.opacity_logits.size(), scene.sh.size()};
  size_t total = 0;
  for (size_t s : sizes) total += align64(s * sizeof(float));
  exg_splats* splats = ctx->make<exg_splats>();
  void* block = splats ? ctx->allocate(total ? total : 64, 64) : nullptr;
  if (!block) {
    ctx->destroy(splats);
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, std::string(fn) + ": the host allocator returned NULL");
  }
  splats->ctx = ctx;
  splats->block = block;
  const std::vector<float>* arrays[5] = {&scene.positions, &scene.log_scales, &scene.rotations, &scene.opacity_logits, &scene.sh};
  const float* views[5];
  char* at = static_cast<char*>(block);
  for (int i = 0; i < 5; ++i) {
    if (sizes[i]) std::memcpy(at, arrays[i]->data(), sizes[i] * sizeof(float));
    views[i] = reinterpret_cast<const float*>(at);
    at += align64(sizes[i] * sizeof(float));
  }
  splats->data = exg_splats_data{n, static_cast<uint32_t>(scene.sh_degree), views[0], views[1], views[2], views[3], views[4]};
  splats->stats.struct_size = sizeof(exg_generate_stats);
  splats->stats.splats = n;
  *out = splats;
  return EXG_OK;
}

}  // namespace exg::api

extern "C" {

exg_result exg_generate(exg_context* ctx, const exg_bundle* bundle, const exg_generate_desc* desc, exg_splats** out) {
  if (!ctx) return EXG_ERROR_NULL_POINTER;
  if (!bundle || !desc || !out)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_generate: bundle, desc and out must not be NULL");
  *out = nullptr;
  if (!exg::api::accepted_size<exg_generate_desc>(desc->struct_size))
    return ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                     exg::api::size_message<exg_generate_desc>("exg_generate", "desc", "exg_generate_desc", desc->struct_size));
  const exg_generate_desc host = exg::api::widen(*desc);
  desc = &host;
  if (!desc->conditioning)
    return ctx->fail(EXG_ERROR_NULL_POINTER, EXG_MSG_NULL_POINTER, "exg_generate: desc->conditioning is NULL");
  if (!bundle->trained)
    return ctx->fail(EXG_ERROR_UNTRAINED_BUNDLE, EXG_MSG_BUNDLE_UNTRAINED,
                     "exg_generate: the bundle holds no trained network weights (bake it with training)");
  const exg::VoxelSet& cells = desc->conditioning->cells;
  if (cells.size() == 0)
    return ctx->fail(EXG_ERROR_EMPTY_CONDITIONING, EXG_MSG_CONDITIONING_EMPTY, "exg_generate: the conditioning is empty");
  if (cells.resolution != bundle->prepared.coarse_resolution())
    return ctx->fail(EXG_ERROR_INVALID_ARGUMENT, EXG_MSG_INVALID_ARGUMENT,
                     "exg_generate: the conditioning was built for another bundle's grid");
  exg::GenerationConfig params;
  const exg_result r = translate_desc(ctx, *desc, params, "exg_generate");
  if (r != EXG_OK) return r;
  try {
    exg::GaussianScene scene;
    exg::SceneGenerateStats st;
    exg::CacheOutcome cached;
    const exg::Status gs =
        ctx->cache ? exg::generate_scene_cached(
                         bundle->bundle,
                         [&](const exg::PreparedExemplar*& p) {
                           p = &bundle->prepared;
                           return exg::Status();
                         },
                         cells, params, ctx->parallel, *ctx->cache, scene, &st, cached)
                   : exg::generate_scene(bundle->prepared, cells, params, ctx->parallel, scene, &st);
    if (!cached.problem.empty()) ctx->log(EXG_LOG_WARNING, EXG_MSG_CACHE_PROBLEM, "exg_generate: " + cached.problem);
    if (!gs.ok()) {
      if (gs.code() == exg::StatusCode::out_of_memory)
        return ctx->fail(EXG_ERROR_OVER_BUDGET, EXG_MSG_OVER_BUDGET, "exg_generate: " + gs.message());
      return ctx->fail(exg::api::result_of(gs.code()), EXG_MSG_GENERATION_FAILED, "exg_generate: " + gs.message());
    }
    const size_t n = scene.size();
    exg_splats* splats = nullptr;
    const exg_result made = exg::api::make_splats(ctx, scene, "exg_generate", &splats);
    if (made != EXG_OK) return made;
    splats->stats.struct_size = sizeof(exg_generate_stats);
    splats->stats.gca_ms = st.gca_ms;
    splats->stats.patch_ms = st.patch_ms;
    splats->stats.assemble_ms = st.assemble_ms;
    splats->stats.total_ms = st.total_ms;
    splats->stats.conditioning_cells = st.conditioning_cells;
    splats->stats.gca_voxels = st.gca_voxels;
    splats->stats.voxels = st.voxels;
    splats->stats.splats = st.splats;
    splats->stats.from_cache = cached.hit ? 1u : 0u;
    // Canonical space spans [-1, 1]: a fine voxel is 2 / resolution, times the placement's scale.
    splats->voxel_size = 2.0f / static_cast<float>(bundle->prepared.fine_resolution()) * params.placement.scale;
    if (cached.hit)
      ctx->log(EXG_LOG_INFO, EXG_MSG_CACHE_HIT,
               "exg_generate: " + std::to_string(n) + " splats from the generation cache in " +
                   std::to_string(static_cast<int>(st.total_ms + 0.5)) + " ms");
    else
      ctx->log(EXG_LOG_INFO, EXG_MSG_GENERATED,
               "exg_generate: " + std::to_string(n) + " splats from " + std::to_string(st.voxels) + " voxels in " +
                   std::to_string(static_cast<int>(st.total_ms + 0.5)) + " ms");
    *out = splats;
    return EXG_OK;
  } catch (const std::bad_alloc&) {
    return ctx->fail(EXG_ERROR_OUT_OF_MEMORY, EXG_MSG_ALLOCATION_FAILED, "exg_generate: out of memory");
  } catch (...) {
    return ctx->fail(EXG_ERROR_INTERNAL, EXG_MSG_GENERATION_FAILED, "exg_generate: internal error");
  }
}

exg_result exg_splats_view(const exg_splats* s, exg_splats_data* out) {
  if (!s || !out) return EXG_ERROR_NULL_POINTER;
  *out = s->data;
  return EXG_OK;
}

exg_result exg_splats_stats(const exg_splats* s, exg_generate_stats* out) {
  if (!s || !out) return EXG_ERROR_NULL_POINTER;
  if (!exg::api::accepted_size<exg_generate_stats>(out->struct_size))
    return s->ctx->fail(EXG_ERROR_STRUCT_SIZE, EXG_MSG_STRUCT_SIZE,
                        exg::api::size_message<exg_generate_stats>("exg_splats_stats", "out", "exg_generate_stats",
                                                                   out->struct_size));
  exg::api::narrow_into(out, s->stats);
  return EXG_OK;
}

void exg_splats_destroy(exg_splats* s) {
  if (!s) return;
  const exg_context* ctx = s->ctx;
  ctx->release(s->block);
  ctx->destroy(s);
}

}  // extern "C"
