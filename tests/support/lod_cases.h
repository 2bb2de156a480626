// Scenes the level-of-detail tests and benchmark judge: a set generated from
// the tiny plant bundle (cells: its fine voxel) and a constructed lawn of thin
// upright blades (cells: its extent / 64), each with its bounding sphere, and
// the camera at the distance where a cell spans a given number of pixels.
#pragma once

#include <doctest/doctest.h>

#include <excellgen/excellgen.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>

#include "reference/raster/cpu_rasterizer.h"
#include "lod/merge_levels.h"
#include "render/camera.h"
#include "support/trained_bundle.h"
#include "util/thread_pool.h"

namespace exg::test {

constexpr float kLodPixels = kSuggestedLodPixels;

struct LodCase {
  std::string name;
  GaussianScene scene;
  float cell = 0;  // finest merge cell
  float centre[3] = {0, 0, 0};
  float radius = 0;  // around every splat's 3 sigma
};

inline void bound(LodCase& c) {
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  const GaussianScene& s = c.scene;
  for (size_t i = 0; i < s.size(); ++i)
    for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], s.positions[3 * i + a]), hi[a] = std::max(hi[a], s.positions[3 * i + a]);
  for (int a = 0; a < 3; ++a) c.centre[a] = 0.5f * (lo[a] + hi[a]);
  double r = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) d2 += double(s.positions[3 * i + a] - c.centre[a]) * (s.positions[3 * i + a] - c.centre[a]);
    const float* l = &s.log_scales[3 * i];
    r = std::max(r, std::sqrt(d2) + 3.0 * std::exp(double(std::max({l[0], l[1], l[2]}))));
  }
  c.radius = float(r);
}

inline LodCase generated_plant_case() {
  static const LodCase made = [] {
    LodCase c;
    c.name = "generated plant";
    exg_context_desc cd;
    std::memset(&cd, 0, sizeof cd);
    cd.struct_size = sizeof cd;
    cd.api_version = EXG_API_VERSION;
    exg_context* ctx = nullptr;
    REQUIRE(exg_context_create(&cd, &ctx) == EXG_OK);
    exg_bundle* b = nullptr;
    REQUIRE(exg_bundle_load_file(ctx, tiny_trained_bundle().c_str(), &b) == EXG_OK);
    exg_bundle_info info;
    std::memset(&info, 0, sizeof info);
    info.struct_size = sizeof info;
    REQUIRE(exg_bundle_get_info(b, &info) == EXG_OK);
    exg_conditioning* cond = nullptr;
    const float centre[3] = {0, 0, 0}, half[3] = {0.5f, 0.7f, 0.5f};
    REQUIRE(exg_conditioning_from_box(ctx, b, centre, half, nullptr, &cond) == EXG_OK);
    exg_generate_desc g;
    std::memset(&g, 0, sizeof g);
    g.struct_size = sizeof g;
    g.conditioning = cond;
    g.seed = 3;
    g.search = EXG_SEARCH_FAST;
    exg_splats* out = nullptr;
    REQUIRE(exg_generate(ctx, b, &g, &out) == EXG_OK);
    exg_splats_data d;
    REQUIRE(exg_splats_view(out, &d) == EXG_OK);
    GaussianScene& s = c.scene;
    s.sh_degree = int(d.sh_degree);
    s.resize(d.count);
    std::memcpy(s.positions.data(), d.positions, s.positions.size() * sizeof(float));
    std::memcpy(s.log_scales.data(), d.log_scales, s.log_scales.size() * sizeof(float));
    std::memcpy(s.rotations.data(), d.rotations, s.rotations.size() * sizeof(float));
    std::memcpy(s.opacity_logits.data(), d.opacity_logits, s.opacity_logits.size() * sizeof(float));
    std::memcpy(s.sh.data(), d.sh, s.sh.size() * sizeof(float));
    s.axes = AxisConvention::rub;
    c.cell = 2.0f / float(info.fine_resolution);  // canonical space spans [-1, 1]
    exg_splats_destroy(out);
    exg_conditioning_destroy(cond);
    exg_bundle_destroy(b);
    exg_context_destroy(ctx);
    bound(c);
    return c;
  }();
  return made;
}

// 6,000 blades over a 2 x 2 patch (+y up): each a column of 6 thin splats
// leaning a little, greens varying per blade, some bare soil between.
inline LodCase lawn_case() {
  static const LodCase made = [] {
    LodCase c;
    c.name = "constructed lawn";
    GaussianScene& s = c.scene;
    s.sh_degree = 0;
    s.axes = AxisConvention::rub;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    auto push = [&](float x, float y, float z, float sx, float sy, float sz, float lean, float alpha, const float rgb[3]) {
      const size_t i = s.size();
      s.resize(i + 1);
      const float p[3] = {x, y, z}, l[3] = {std::log(sx), std::log(sy), std::log(sz)};
      for (int a = 0; a < 3; ++a) {
        s.positions[3 * i + a] = p[a];
        s.log_scales[3 * i + a] = l[a];
        s.sh[3 * i + a] = (rgb[a] - 0.5f) / kShC0;
      }
      s.rotations[4 * i] = std::cos(0.5f * lean), s.rotations[4 * i + 1] = 0;
      s.rotations[4 * i + 2] = 0, s.rotations[4 * i + 3] = std::sin(0.5f * lean);
      s.opacity_logits[i] = std::log(alpha / (1 - alpha));
    };
    for (int b = 0; b < 6000; ++b) {
      const float x = 2 * u(rng) - 1, z = 2 * u(rng) - 1, h = 0.08f + 0.12f * u(rng), lean = 0.4f * (u(rng) - 0.5f);
      const float rgb[3] = {0.15f + 0.2f * u(rng), 0.45f + 0.35f * u(rng), 0.1f + 0.15f * u(rng)};
      for (int k = 0; k < 6; ++k) {
        const float t = (float(k) + 0.5f) / 6.0f;
        push(x - std::sin(lean) * h * t, h * t, z, 0.003f, 0.5f * h / 6.0f, 0.003f, lean, 0.85f, rgb);
      }
    }
    for (int k = 0; k < 3000; ++k) {
      const float rgb[3] = {0.35f + 0.1f * u(rng), 0.25f + 0.08f * u(rng), 0.15f};
      push(2 * u(rng) - 1, 0.0f, 2 * u(rng) - 1, 0.02f, 0.004f, 0.02f, 0.0f, 0.9f, rgb);
    }
    c.cell = 2.0f / 64.0f;
    bound(c);
    return c;
  }();
  return made;
}

// Looking at the case's centre from above and to the side, at the distance
// where `cell` spans `pixels` at the sphere's nearest depth (the renderer's rule).
inline Camera camera_where_cell_spans(const LodCase& c, float cell, float pixels, int width, int height) {
  Camera cam = Camera::with_fov(width, height, 0.8f);
  const float z = std::max(cam.fx, cam.fy) * cell / pixels;
  const float dir[3] = {0.35f, 0.45f, 1.0f};
  const float n = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  // The nearest point along the view axis is at depth (distance - radius).
  const float distance = z + c.radius;
  const float eye[3] = {c.centre[0] + distance * dir[0] / n, c.centre[1] + distance * dir[1] / n,
                        c.centre[2] + distance * dir[2] / n};
  const float up[3] = {0, 1, 0};
  cam.look_at(eye, c.centre, up);
  return cam;
}

inline Image render(const GaussianScene& s, const Camera& cam) {
  ThreadPool pool(2);
  Image img;
  const Status st = render_reference(s, cam, RasterSettings{}, pool.parallel(), img);
  REQUIRE_MESSAGE(st.ok(), st.message());
  return img;
}

}  // namespace exg::test
