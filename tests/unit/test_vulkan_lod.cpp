// The renderer's per-frame selection on lavapipe: the level each set draws by
// distance (with hysteresis), the level drawn matching the CPU reference of
// that level, whole sets outside the view culled without changing a byte, and
// the splat budget coarsening the farthest set first.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include "lod/merge_levels.h"
#include "support/lod_cases.h"
#include "support/vulkan_fixture.h"

namespace {

struct Lod {
  exg::VulkanHeadless h;
  bool ok = false;
  Lod() {
    const exg::Status st = exg::test::create_headless(h);
    if (exg::test::no_vulkan_device(st)) {
      MESSAGE("skipped: " << st.message());
      return;
    }
    REQUIRE_MESSAGE(st.ok(), st.message());
    ok = true;
  }
  std::vector<uint8_t> draw(const exg::Camera& cam, float lod_pixels, uint64_t budget = 0) {
    exg::SplatView v;
    v.camera = cam;
    v.lod_pixels = lod_pixels;
    v.splat_budget = budget;
    std::vector<uint8_t> px;
    const exg::Status st = h.render(v, exg::HeadlessFrame{}, &px);
    REQUIRE_MESSAGE(st.ok(), st.message());
    return px;
  }
  const exg::SplatFrameStats& stats() { return h.renderer().stats(); }
};

}  // namespace

TEST_CASE("vulkan lod: levels by distance with hysteresis, each drawn like its CPU reference") {
  Lod t;
  if (!t.ok) return;
  const exg::test::LodCase& c = exg::test::lawn_case();
  std::vector<exg::LodLevel> levels;
  REQUIRE(exg::build_lod_levels(c.scene, c.cell, 3, levels).ok());
  exg::SplatSetDesc d;
  d.lod_cell = c.cell;
  exg::SplatSetId id = 0;
  // Bad LOD parameters are refused by name, and nothing is added.
  for (float cell : {-1.0f, NAN, INFINITY}) {
    exg::SplatSetDesc bad = d;
    bad.lod_cell = cell;
    const exg::Status st = t.h.renderer().add_set(c.scene, bad, &id);
    CHECK(st.code() == exg::StatusCode::invalid_argument);
    CHECK(st.message().find("lod_cell") != std::string::npos);
  }
  {
    exg::SplatSetDesc bad = d;
    bad.lod_pixels = 0.0f;
    const exg::Status st = t.h.renderer().add_set(c.scene, bad, &id);
    CHECK(st.code() == exg::StatusCode::invalid_argument);
    CHECK(st.message().find("lod_pixels") != std::string::npos);
  }
  CHECK(t.h.renderer().set_count() == 0);
  REQUIRE(t.h.renderer().add_set(c.scene, d, &id).ok());
  const float T = exg::kSuggestedLodPixels;
  auto at = [&](float cell, float pixels) { return exg::test::camera_where_cell_spans(c, cell, pixels, 320, 180); };

  // Near: full detail; LOD off draws full detail anywhere.
  t.draw(at(c.cell, 4 * T), T);
  CHECK(t.stats().sets_at_level[0] == 1);
  const uint64_t full = t.stats().selected;
  t.draw(at(levels.back().cell, 0.1f * T), 0.0f);
  CHECK(t.stats().sets_at_level[0] == 1);
  CHECK(t.stats().selected == full);
  uint64_t previous = full;
  for (size_t k = 0; k < levels.size(); ++k) {
    // Just inside the hysteresis band: the level is taken.
    const exg::Camera cam = at(levels[k].cell, 0.7f * T);
    const std::vector<uint8_t> gpu = t.draw(cam, T);
    const uint32_t want = uint32_t(k + 1);
    CHECK(t.stats().sets_at_level[std::min<uint32_t>(want, 3)] == 1);
    CHECK(t.stats().selected == levels[k].scene.size());
    CHECK(t.stats().selected < previous);
    previous = t.stats().selected;
    const double db = exg::test::psnr_rgba8(gpu, exg::test::to_rgba8(exg::test::render(levels[k].scene, cam)));
    MESSAGE("level " << want << ": " << levels[k].scene.size() << " splats, PSNR vs the CPU reference of that level " << db << " dB");
    CHECK(db >= 40.0);
  }
  // Hysteresis: between limit / 1.25 and limit the level drawn is the one the camera came with.
  const float band = 0.9f * T;
  t.draw(at(c.cell, 4 * T), T);  // full detail
  t.draw(at(levels[0].cell, band), T);
  CHECK(t.stats().sets_at_level[0] == 1);  // coming from near: stays finer
  t.draw(at(levels[0].cell, 0.5f * T), T);  // level 1
  t.draw(at(levels[0].cell, band), T);
  CHECK(t.stats().sets_at_level[1] == 1);  // coming from far: stays coarser
  t.draw(at(levels[0].cell, 1.1f * T), T);
  CHECK(t.stats().sets_at_level[0] == 1);  // over the limit: finer at once
}

TEST_CASE("vulkan lod: sets outside the view are culled without changing a byte; the budget coarsens the farthest first") {
  Lod t;
  if (!t.ok) return;
  const exg::test::LodCase& c = exg::test::lawn_case();
  exg::SplatSetDesc d;
  d.lod_cell = c.cell;
  exg::SplatSetId near_id = 0, far_id = 0, behind_id = 0;
  REQUIRE(t.h.renderer().add_set(c.scene, d, &near_id).ok());
  const exg::Camera cam = exg::test::camera_where_cell_spans(c, c.cell, 2.0f, 320, 180);
  const std::vector<uint8_t> alone = t.draw(cam, exg::kSuggestedLodPixels);
  // A copy behind the camera and one beside the frustum: culled.
  float eye[3];
  cam.position(eye);
  const float behind[16] = {1, 0, 0, 2 * eye[0], 0, 1, 0, 2 * eye[1], 0, 0, 1, 2 * eye[2], 0, 0, 0, 1};
  REQUIRE(t.h.renderer().add_set(c.scene, d, &behind_id).ok());
  REQUIRE(t.h.renderer().set_placement(behind_id, behind).ok());
  const std::vector<uint8_t> with_hidden = t.draw(cam, exg::kSuggestedLodPixels);
  CHECK(t.stats().sets_culled == 1);
  CHECK(t.stats().sets_drawn == 1);
  CHECK(with_hidden == alone);
  REQUIRE(t.h.renderer().remove_set(behind_id).ok());

  // A far copy behind the first along the view: the budget takes detail from it first
  // (a small lod_pixels, so the pixel rule alone leaves the far copy finer than its coarsest).
  const float fine = 0.25f;
  float fwd[3] = {cam.R[6], cam.R[7], cam.R[8]};  // camera z axis in world space
  const float far[16] = {1, 0, 0, 30 * fwd[0], 0, 1, 0, 30 * fwd[1], 0, 0, 1, 30 * fwd[2], 0, 0, 0, 1};
  REQUIRE(t.h.renderer().add_set(c.scene, d, &far_id).ok());
  REQUIRE(t.h.renderer().set_placement(far_id, far).ok());
  t.draw(cam, fine);
  CHECK(t.stats().sets_drawn == 2);
  const uint64_t unbounded = t.stats().selected;
  CHECK(t.stats().sets_at_level[0] == 1);  // the near set in full
  std::vector<exg::LodLevel> levels;
  REQUIRE(exg::build_lod_levels(c.scene, c.cell, 3, levels).ok());
  const uint64_t budget = c.scene.size() + levels.back().scene.size();  // the near set in full, the far at its coarsest
  t.draw(cam, fine, budget);
  CHECK(t.stats().selected <= budget);
  CHECK(t.stats().selected < unbounded);
  CHECK(t.stats().sets_at_level[0] == 1);  // the near set kept full detail
  CHECK(!t.stats().over_budget);
  CHECK(t.stats().sets_coarsened == 1);
  t.draw(cam, fine, 10);
  CHECK(t.stats().over_budget);  // both at their coarsest and still above
}
