// Conditioning builders (runtime/grid) against brute-force oracles, their input
// errors, and the glTF mesh loader (offline/io) on the shared meshes and on
// damaged or hand-written files.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <unistd.h>
#include <vector>

#include "grid/conditioning.h"
#include "io/gltf_mesh.h"
#include "util/file.h"

namespace {

using exg::VoxelSet;

double centre(uint32_t i, uint32_t r) { return -1.0 + (2.0 * i + 1.0) / r; }

bool has_text(const exg::Status& s, const std::string& text) {
  return !s.ok() && s.message().find(text) != std::string::npos;
}

std::string temp_path(const std::string& name) {
  return "/tmp/exg_cond_" + std::to_string(static_cast<long>(getpid())) + "_" + name;
}

// Closed cube [lo, hi]^3 as 12 triangles, outward-facing.
void cube_mesh(float lo, float hi, std::vector<float>& p, std::vector<uint32_t>& idx) {
  p.clear();
  for (int i = 0; i < 8; ++i) {
    p.push_back(i & 1 ? hi : lo);
    p.push_back(i & 2 ? hi : lo);
    p.push_back(i & 4 ? hi : lo);
  }
  idx = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
}

// Distance from a point to a closed axis-aligned box.
double point_box_distance(const double p[3], const double lo[3], const double hi[3]) {
  double d2 = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = std::max({lo[a] - p[a], 0.0, p[a] - hi[a]});
    d2 += d * d;
  }
  return std::sqrt(d2);
}

}  // namespace

TEST_CASE("conditioning: box cells equal the brute-force centre test") {
  struct Case {
    float lo[3], hi[3];
    uint32_t r;
  };
  const Case cases[] = {{{-0.3f, -0.7f, 0.05f}, {0.41f, 0.2f, 0.9f}, 16},
                        {{-5.0f, 0.5f, -1.0f}, {0.0f, 7.0f, 1.0f}, 16},  // clipped by the grid
                        {{-0.123f, -0.9f, -0.5f}, {0.777f, 0.1f, 0.33f}, 7},
                        {{-0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, 0.5f}, 1}};
  for (const Case& c : cases) {
    VoxelSet out;
    REQUIRE(exg::conditioning_from_box(c.lo, c.hi, c.r, out).ok());
    std::vector<uint32_t> expect;
    for (uint32_t z = 0; z < c.r; ++z)
      for (uint32_t y = 0; y < c.r; ++y)
        for (uint32_t x = 0; x < c.r; ++x) {
          const uint32_t xyz[3] = {x, y, z};
          bool in = true;
          for (int a = 0; a < 3; ++a) in = in && c.lo[a] <= centre(xyz[a], c.r) && centre(xyz[a], c.r) <= c.hi[a];
          if (in) expect.push_back(VoxelSet::key_of(x, y, z, c.r));
        }
    CHECK(out.resolution == c.r);
    CHECK(out.features.empty());
    CHECK(out.keys == expect);
  }
}

TEST_CASE("conditioning: oriented box rotated 90 degrees equals the axis-aligned box with swapped extents") {
  const float centre_pt[3] = {0.25f, -0.125f, 0.0f};
  const float half[3] = {0.3f, 0.55f, 0.7f};
  const float rot_z90[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};  // box x axis -> world y
  VoxelSet oriented, aligned, identity;
  REQUIRE(exg::conditioning_from_oriented_box(centre_pt, half, rot_z90, 16, oriented).ok());
  const float lo[3] = {centre_pt[0] - half[1], centre_pt[1] - half[0], centre_pt[2] - half[2]};
  const float hi[3] = {centre_pt[0] + half[1], centre_pt[1] + half[0], centre_pt[2] + half[2]};
  REQUIRE(exg::conditioning_from_box(lo, hi, 16, aligned).ok());
  CHECK(oriented.keys == aligned.keys);

  const float eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const float lo2[3] = {centre_pt[0] - half[0], centre_pt[1] - half[1], centre_pt[2] - half[2]};
  const float hi2[3] = {centre_pt[0] + half[0], centre_pt[1] + half[1], centre_pt[2] + half[2]};
  REQUIRE(exg::conditioning_from_oriented_box(centre_pt, half, eye, 16, identity).ok());
  REQUIRE(exg::conditioning_from_box(lo2, hi2, 16, aligned).ok());
  CHECK(identity.keys == aligned.keys);

  // 45 degrees about y against the local-frame test over every cell.
  const float c = std::sqrt(0.5f);
  const float rot_y45[9] = {c, 0, c, 0, 1, 0, -c, 0, c};
  VoxelSet tilted;
  REQUIRE(exg::conditioning_from_oriented_box(centre_pt, half, rot_y45, 16, tilted).ok());
  std::vector<uint32_t> expect;
  for (uint32_t z = 0; z < 16; ++z)
    for (uint32_t y = 0; y < 16; ++y)
      for (uint32_t x = 0; x < 16; ++x) {
        const double d[3] = {centre(x, 16) - centre_pt[0], centre(y, 16) - centre_pt[1], centre(z, 16) - centre_pt[2]};
        bool in = true;
        for (int j = 0; j < 3; ++j)
          in = in && std::fabs(double{rot_y45[j]} * d[0] + double{rot_y45[3 + j]} * d[1] + double{rot_y45[6 + j]} * d[2]) <=
                         half[j];
        if (in) expect.push_back(VoxelSet::key_of(x, y, z, 16));
      }
  CHECK(tilted.keys == expect);
  CHECK(tilted.size() > 100);
}

TEST_CASE("conditioning: a triangle's surface cells match dense sampling of the triangle") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.2f, 1.2f);
  const uint32_t r = 16;
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<float> p(9);
    for (float& v : p) v = trial < 30 ? u(rng) * 0.8f : u(rng) * 0.15f;  // large and small triangles
    if (trial == 39) p = {-0.5f, 0.0f, -0.5f, 0.5f, 0.0f, -0.5f, 0.0f, 0.0f, 0.5f};  // on a cell boundary plane
    VoxelSet out;
    const exg::Status s = exg::conditioning_from_mesh(p, {0, 1, 2}, exg::MeshFill::surface, r, out);
    const int steps = 200;
    std::vector<std::array<double, 3>> samples;
    for (int i = 0; i <= steps; ++i)
      for (int j = 0; i + j <= steps; ++j) {
        const double a = double(i) / steps, b = double(j) / steps, w = 1 - a - b;
        samples.push_back({w * p[0] + a * p[3] + b * p[6], w * p[1] + a * p[4] + b * p[7], w * p[2] + a * p[5] + b * p[8]});
      }
    std::vector<uint32_t> sampled;
    for (const auto& q : samples) {
      int64_t c[3];
      bool inside = true;
      for (int a = 0; a < 3; ++a) {
        c[a] = static_cast<int64_t>(std::floor((q[a] + 1.0) * 0.5 * r));
        inside = inside && c[a] >= 0 && c[a] < r;
      }
      if (inside)
        sampled.push_back(VoxelSet::key_of(uint32_t(c[0]), uint32_t(c[1]), uint32_t(c[2]), r));
    }
    if (sampled.empty()) {  // wholly outside the grid
      CHECK(has_text(s, "covers no cell"));
      continue;
    }
    REQUIRE(s.ok());
    size_t unmarked = 0, far = 0;
    for (uint32_t k : sampled) unmarked += out.contains(k) ? 0 : 1;
    CHECK(unmarked == 0);
    double edge = 0;
    for (int e = 0; e < 3; ++e) {
      const int a = e, b = (e + 1) % 3;
      const double dx = double{p[3 * a]} - p[3 * b], dy = double{p[3 * a + 1]} - p[3 * b + 1];
      edge = std::max(edge, std::hypot(dx, dy, double{p[3 * a + 2]} - p[3 * b + 2]));
    }
    // Cells within eps of some sample: the closed boxes near each sample point.
    const double eps = 2.0 * edge / steps + 1e-6;
    std::vector<uint32_t> near;
    for (const auto& q : samples) {
      int64_t lo[3], hi[3];
      for (int a = 0; a < 3; ++a) {
        lo[a] = std::max<int64_t>(0, static_cast<int64_t>(std::ceil((q[a] - eps + 1.0) * 0.5 * r)) - 1);
        hi[a] = std::min<int64_t>(r - 1, static_cast<int64_t>(std::floor((q[a] + eps + 1.0) * 0.5 * r)));
      }
      for (int64_t z = lo[2]; z <= hi[2]; ++z)
        for (int64_t y = lo[1]; y <= hi[1]; ++y)
          for (int64_t x = lo[0]; x <= hi[0]; ++x) {
            const double c[3] = {double(x), double(y), double(z)};
            double blo[3], bhi[3];
            for (int a = 0; a < 3; ++a) blo[a] = -1.0 + 2.0 * c[a] / r, bhi[a] = -1.0 + 2.0 * (c[a] + 1) / r;
            if (point_box_distance(q.data(), blo, bhi) <= eps)
              near.push_back(VoxelSet::key_of(uint32_t(x), uint32_t(y), uint32_t(z), r));
          }
    }
    std::sort(near.begin(), near.end());
    for (uint32_t k : out.keys) far += std::binary_search(near.begin(), near.end(), k) ? 0 : 1;
    CHECK(far == 0);
    if (trial == 39) {  // both layers beside the y = 0 plane, the same cells in each
      size_t below = 0, above = 0;
      for (uint32_t k : out.keys) {
        uint32_t c[3];
        VoxelSet::coords_of(k, r, c);
        below += c[1] == 7, above += c[1] == 8;
      }
      CHECK(below == above);
      CHECK(below + above == out.size());
    }
  }
}

TEST_CASE("conditioning: a closed cube mesh voxelised solid gives the filled block") {
  std::vector<float> p;
  std::vector<uint32_t> idx;
  cube_mesh(-0.45f, 0.45f, p, idx);
  VoxelSet solid, surface, block;
  REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::solid, 16, solid).ok());
  REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::surface, 16, surface).ok());
  const float lo[3] = {-0.45f, -0.45f, -0.45f}, hi[3] = {0.45f, 0.45f, 0.45f};
  REQUIRE(exg::conditioning_from_box(lo, hi, 16, block).ok());
  CHECK(block.size() == 8 * 8 * 8);  // cells 4..11
  CHECK(solid.keys == block.keys);
  CHECK(surface.size() == 8 * 8 * 8 - 6 * 6 * 6);

  // Faces exactly on cell boundaries mark the cells on both sides (closed cells).
  cube_mesh(-0.5f, 0.5f, p, idx);
  REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::solid, 16, solid).ok());
  CHECK(solid.size() == 10 * 10 * 10);
}

TEST_CASE("conditioning: a solid octahedron holds every centre inside and nothing far outside") {
  // |x| + |y| + |z| <= 0.8: rays through its edges and vertices test the parity.
  const std::vector<float> p = {0.8f, 0, 0, -0.8f, 0, 0, 0, 0.8f, 0, 0, -0.8f, 0, 0, 0, 0.8f, 0, 0, -0.8f};
  const std::vector<uint32_t> idx = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
  for (uint32_t r : {16u, 15u, 32u}) {
    VoxelSet solid, surface;
    REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::solid, r, solid).ok());
    REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::surface, r, surface).ok());
    size_t missed = 0, stray = 0, far = 0;
    for (uint32_t z = 0; z < r; ++z)
      for (uint32_t y = 0; y < r; ++y)
        for (uint32_t x = 0; x < r; ++x) {
          const uint32_t k = VoxelSet::key_of(x, y, z, r);
          const double l1 = std::fabs(centre(x, r)) + std::fabs(centre(y, r)) + std::fabs(centre(z, r));
          const bool marked = solid.contains(k);
          missed += l1 < 0.8 - 1e-9 && !marked;
          stray += l1 > 0.8 + 1e-9 && marked && !surface.contains(k);  // outside yet not on the surface
          far += marked && l1 > 0.8 + 3.0 / r + 1e-9;  // a surface cell's centre is within half a cell (L-inf)
        }
    CHECK(missed == 0);
    CHECK(stray == 0);
    CHECK(far == 0);
  }
}

TEST_CASE("conditioning: height field marks the surface cell and thickness below") {
  VoxelSet flat;
  REQUIRE(exg::conditioning_from_height_field(std::vector<float>(4, 0.1f), 2, 2, 0, 16, flat).ok());
  CHECK(flat.size() == 256);
  for (uint32_t k : flat.keys) {
    uint32_t c[3];
    VoxelSet::coords_of(k, 16, c);
    CHECK(c[1] == 8);
  }
  VoxelSet thick;
  REQUIRE(exg::conditioning_from_height_field(std::vector<float>(1, 0.1f), 1, 1, 2, 16, thick).ok());
  CHECK(thick.size() == 3 * 256);

  // A tent h = 0.6 - |x| (3 samples along x) with a z slope, against dense sampling.
  const std::vector<float> h = {-0.4f, 0.6f, -0.4f, -0.1f, 0.9f, -0.1f};
  VoxelSet tent;
  REQUIRE(exg::conditioning_from_height_field(h, 3, 2, 0, 16, tent).ok());
  std::vector<uint32_t> sampled;
  const int n = 800;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k) {
      const double x = -1.0 + 2.0 * (i + 0.5) / n, z = -1.0 + 2.0 * (k + 0.5) / n;
      const double hx0 = 0.6 - std::fabs(x), hz = (z + 1.0) * 0.5 * 0.3;
      const double y = hx0 + hz;
      const auto cell = [](double v) { return uint32_t(std::floor((v + 1.0) * 8.0)); };
      sampled.push_back(VoxelSet::key_of(cell(x), cell(y), cell(z), 16));
    }
  std::sort(sampled.begin(), sampled.end());
  sampled.erase(std::unique(sampled.begin(), sampled.end()), sampled.end());
  size_t unmarked = 0;
  for (uint32_t k : sampled) unmarked += tent.contains(k) ? 0 : 1;
  CHECK(unmarked == 0);
  // Closed column footprints may add a cell where the surface only touches a column edge.
  CHECK(tent.size() <= sampled.size() + sampled.size() / 4);
}

TEST_CASE("conditioning: height field columns span the exact bilinear range, samples inside cells included") {
  // 9 x 7 random samples over a 4^3 grid: sample lines fall inside columns, where
  // the bilinear surface takes its extremes. A 60 x 60 grid over each column's
  // footprint contains those lines (spacings 1/4 and 1/3 divide it), so its
  // min/max are exact.
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-0.8f, 0.8f);
  const uint32_t sx = 9, sz = 7, r = 4, thickness = 1;
  std::vector<float> h(sx * sz);
  for (float& v : h) v = u(rng);
  VoxelSet out;
  REQUIRE(exg::conditioning_from_height_field(h, sx, sz, thickness, r, out).ok());
  const auto at = [&](double x, double z) {
    const double fu = (x + 1.0) * 0.5 * (sx - 1), fv = (z + 1.0) * 0.5 * (sz - 1);
    const uint32_t i = std::min(uint32_t(fu), sx - 2), k = std::min(uint32_t(fv), sz - 2);
    const double a = fu - i, b = fv - k;
    const auto s = [&](uint32_t ii, uint32_t kk) { return double{h[kk * sx + ii]}; };
    return (1 - b) * ((1 - a) * s(i, k) + a * s(i + 1, k)) + b * ((1 - a) * s(i, k + 1) + a * s(i + 1, k + 1));
  };
  std::vector<uint32_t> expect;
  for (uint32_t cz = 0; cz < r; ++cz)
    for (uint32_t cx = 0; cx < r; ++cx) {
      double lo = 1e9, hi = -1e9;
      for (int i = 0; i <= 60; ++i)
        for (int k = 0; k <= 60; ++k) {
          const double v = at(-1.0 + (2.0 * cx + i / 30.0) / r, -1.0 + (2.0 * cz + k / 30.0) / r);
          lo = std::min(lo, v), hi = std::max(hi, v);
        }
      const int64_t top = int64_t(std::floor((hi + 1.0) * 0.5 * r));
      const int64_t bottom = std::max<int64_t>(0, int64_t(std::floor((lo + 1.0) * 0.5 * r)) - thickness);
      for (int64_t y = bottom; y <= std::min<int64_t>(top, r - 1); ++y)
        expect.push_back(VoxelSet::key_of(cx, uint32_t(y), cz, r));
    }
  std::sort(expect.begin(), expect.end());
  CHECK(out.keys == expect);
}

TEST_CASE("conditioning: an explicit cell list is sorted and merged") {
  VoxelSet out;
  REQUIRE(exg::conditioning_from_cells({3, 2, 1, 0, 0, 0, 3, 2, 1, 15, 15, 15}, 16, out).ok());
  CHECK(out.keys == std::vector<uint32_t>{0, VoxelSet::key_of(3, 2, 1, 16), VoxelSet::key_of(15, 15, 15, 16)});
  CHECK(out.features.empty());
}

TEST_CASE("conditioning: point cells equal a brute-force search of the cells containing them") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.3f, 1.3f);
  for (uint32_t r : {1u, 7u, 16u}) {
    std::vector<float> p;
    for (int i = 0; i < 3 * 400; ++i) p.push_back(u(rng));
    VoxelSet out;
    REQUIRE(exg::conditioning_from_points(p, r, out).ok());
    // Oracle: every cell tested against every point with the half-open cell bounds in double.
    std::vector<uint32_t> expected;
    for (uint32_t z = 0; z < r; ++z)
      for (uint32_t y = 0; y < r; ++y)
        for (uint32_t x = 0; x < r; ++x) {
          const uint32_t c[3] = {x, y, z};
          for (size_t i = 0; i < p.size(); i += 3) {
            bool in = true;
            for (int a = 0; a < 3; ++a) {
              const double lo = -1.0 + 2.0 * c[a] / r, hi = -1.0 + 2.0 * (c[a] + 1) / r;
              in = in && p[i + a] >= lo && p[i + a] < hi;
            }
            if (in) {
              expected.push_back(VoxelSet::key_of(x, y, z, r));
              break;
            }
          }
        }
    std::sort(expected.begin(), expected.end());
    CHECK(out.keys == expected);
    CHECK(out.resolution == r);
  }
  // The cube's edges: -1 is in the first cell, just below 1 in the last, 1 itself outside.
  VoxelSet out;
  REQUIRE(exg::conditioning_from_points({-1.0f, std::nextafter(1.0f, 0.0f), 0.0f, 1.0f, 0.0f, 0.0f}, 16, out).ok());
  CHECK(out.keys == std::vector<uint32_t>{VoxelSet::key_of(0, 15, 8, 16)});
  // Bad input is named; points all outside cover no cell.
  exg::Status s = exg::conditioning_from_points({0.0f, 0.0f}, 16, out);
  CHECK(has_text(s, "3 coordinates each (2 values given)"));
  s = exg::conditioning_from_points({0.0f, 0.0f, 0.0f, 0.5f, std::nanf(""), 0.0f}, 16, out);
  CHECK(has_text(s, "point 1 y is NaN"));
  s = exg::conditioning_from_points({0.0f, 0.0f, 5000.0f}, 16, out);
  CHECK(has_text(s, "point 0 z = 5000 is outside +-1000"));
  s = exg::conditioning_from_points({2.0f, 0.0f, 0.0f}, 16, out);
  CHECK(has_text(s, "covers no cell"));
  s = exg::conditioning_from_points({0.0f, 0.0f, 0.0f}, 0, out);
  CHECK(has_text(s, "coarse resolution 0"));
}

TEST_CASE("conditioning: bad inputs give messages that name the problem") {
  VoxelSet out;
  out.resolution = 99;
  const float lo[3] = {-0.5f, 0.2f, -0.5f}, hi[3] = {0.5f, 0.2f, 0.5f};
  exg::Status s = exg::conditioning_from_box(lo, hi, 16, out);
  CHECK(s.code() == exg::StatusCode::invalid_argument);
  CHECK(has_text(s, "box is empty (lo >= hi on axis y)"));
  CHECK(out.resolution == 99);  // untouched on error

  const float ok_lo[3] = {-0.5f, -0.5f, -0.5f}, ok_hi[3] = {0.5f, 0.5f, 0.5f};
  CHECK(has_text(exg::conditioning_from_box(ok_lo, ok_hi, 0, out), "resolution 0"));
  CHECK(has_text(exg::conditioning_from_box(ok_lo, ok_hi, 1025, out), "resolution 1025"));
  const float nan_hi[3] = {0.5f, std::numeric_limits<float>::quiet_NaN(), 0.5f};
  CHECK(has_text(exg::conditioning_from_box(ok_lo, nan_hi, 16, out), "box corner hi y is NaN"));
  const float far_hi[3] = {0.5f, 0.5f, 5000.0f};
  CHECK(has_text(exg::conditioning_from_box(ok_lo, far_hi, 16, out), "outside +-1000"));
  const float out_lo[3] = {1.5f, 1.5f, 1.5f}, out_hi[3] = {2.0f, 2.0f, 2.0f};
  CHECK(has_text(exg::conditioning_from_box(out_lo, out_hi, 16, out), "the volume covers no cell of the 16^3 grid"));

  std::vector<float> p;
  std::vector<uint32_t> idx;
  cube_mesh(-0.5f, 0.5f, p, idx);
  p.resize(12 * 3, 0.0f);  // 12 vertices
  CHECK(has_text(exg::conditioning_from_mesh(p, {}, exg::MeshFill::surface, 16, out), "mesh has no triangles"));
  idx[5 * 3 + 1] = 17;
  CHECK(has_text(exg::conditioning_from_mesh(p, idx, exg::MeshFill::surface, 16, out),
                 "index 17 of triangle 5 is out of range (12 vertices)"));
  CHECK(has_text(exg::conditioning_from_mesh(p, {0, 1}, exg::MeshFill::surface, 16, out), "not a multiple of 3"));
  CHECK(has_text(exg::conditioning_from_mesh(p, {0, 0, 1, 3, 3, 3}, exg::MeshFill::solid, 16, out),
                 "all 2 triangles of the mesh are degenerate"));
  p[7] = std::numeric_limits<float>::infinity();
  CHECK(has_text(exg::conditioning_from_mesh(p, {0, 1, 2}, exg::MeshFill::surface, 16, out), "mesh vertex 2 y is infinite"));

  const float c[3] = {0, 0, 0}, half[3] = {0.5f, 0.0f, 0.5f}, half_ok[3] = {0.5f, 0.5f, 0.5f};
  const float eye[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, skew[9] = {1, 0.5f, 0, 0, 1, 0, 0, 0, 1};
  CHECK(has_text(exg::conditioning_from_oriented_box(c, half, eye, 16, out), "box is empty (half extent <= 0 on axis y)"));
  CHECK(has_text(exg::conditioning_from_oriented_box(c, half_ok, skew, 16, out), "not orthonormal"));

  CHECK(has_text(exg::conditioning_from_cells({1, 2, 16}, 16, out), "cell 0 (1, 2, 16) is outside the 16^3 grid"));
  CHECK(has_text(exg::conditioning_from_cells({1, 2}, 16, out), "not a multiple of 3"));
  CHECK(has_text(exg::conditioning_from_cells({}, 16, out), "covers no cell"));

  CHECK(has_text(exg::conditioning_from_height_field(std::vector<float>(5, 0.0f), 2, 3, 0, 16, out),
                 "5 values, expected 2 x 3 = 6"));
  std::vector<float> hf(6, 0.0f);
  hf[4] = std::numeric_limits<float>::quiet_NaN();
  CHECK(has_text(exg::conditioning_from_height_field(hf, 2, 3, 0, 16, out), "height sample (0, 2) is NaN"));
  CHECK(has_text(exg::conditioning_from_height_field(std::vector<float>(6, -3.0f), 2, 3, 1, 16, out), "covers no cell"));
}

TEST_CASE("conditioning: fit_positions_to_canonical keeps the aspect and centres the box") {
  std::vector<float> p = {10, 20, 30, 14, 21, 32};
  exg::fit_positions_to_canonical(p, 0.1f);
  CHECK(p[0] == doctest::Approx(-0.9));
  CHECK(p[3] == doctest::Approx(0.9));
  CHECK(p[1] == doctest::Approx(-0.225));
  CHECK(p[4] == doctest::Approx(0.225));
  CHECK(p[2] == doctest::Approx(-0.45));
  CHECK(p[5] == doctest::Approx(0.45));
}

TEST_CASE("conditioning: the shared low-poly tree and terrains load and voxelise") {
  const std::string dir = std::string(EXG_SHARED_DATA) + "/meshes/";
  std::vector<float> p;
  std::vector<uint32_t> idx;
  REQUIRE(exg::load_gltf_triangles(dir + "low-poly-tree.glb", p, idx).ok());
  CHECK(p.size() / 3 == 3032);
  CHECK(idx.size() % 3 == 0);
  CHECK(idx.size() / 3 > 100);
  for (float v : p) REQUIRE(std::isfinite(v));
  exg::fit_positions_to_canonical(p, 0.05f);
  VoxelSet surface, solid;
  REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::surface, 16, surface).ok());
  REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::solid, 16, solid).ok());
  MESSAGE("low-poly tree: " << p.size() / 3 << " vertices, " << idx.size() / 3 << " triangles, " << surface.size()
                            << " surface / " << solid.size() << " solid cells at 16^3");
  CHECK(surface.size() > 50);
  CHECK(surface.size() < 2000);
  CHECK(solid.size() >= surface.size());
  CHECK(std::includes(solid.keys.begin(), solid.keys.end(), surface.keys.begin(), surface.keys.end()));

  for (const char* name : {"terrain.glb", "mountain.glb"}) {
    REQUIRE(exg::load_gltf_triangles(dir + name, p, idx).ok());
    exg::fit_positions_to_canonical(p, 0.05f);
    REQUIRE(exg::conditioning_from_mesh(p, idx, exg::MeshFill::surface, 16, surface).ok());
    MESSAGE(std::string(name) << ": " << p.size() / 3 << " vertices, " << idx.size() / 3 << " triangles, " << surface.size()
                 << " surface cells at 16^3");
    CHECK(surface.size() > 50);
  }
}

TEST_CASE("conditioning: damaged glTF files fail with an error, never a crash") {
  const std::string src = std::string(EXG_SHARED_DATA) + "/meshes/low-poly-tree.glb";
  std::vector<uint8_t> bytes;
  REQUIRE(exg::read_file_bytes(src, bytes).ok());
  const std::string path = temp_path("truncated.glb");
  for (size_t len : {size_t{0}, size_t{3}, size_t{12}, size_t{20}, size_t{100}, bytes.size() / 2, bytes.size() - 1}) {
    REQUIRE(exg::write_file_atomic(path, bytes.data(), len).ok());
    std::vector<float> p = {1};
    std::vector<uint32_t> idx = {1};
    const exg::Status s = exg::load_gltf_triangles(path, p, idx);
    CHECK_FALSE(s.ok());
    CHECK(s.message().find(path) != std::string::npos);
    CHECK(p.empty());
    CHECK(idx.empty());
  }
  std::remove(path.c_str());
  std::vector<float> p;
  std::vector<uint32_t> idx;
  CHECK(exg::load_gltf_triangles("/nonexistent/tree.glb", p, idx).code() == exg::StatusCode::io_error);
}

namespace {

std::string base64(const std::vector<uint8_t>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = (uint32_t(in[i]) << 16) | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0u) |
                       (i + 2 < in.size() ? uint32_t(in[i + 2]) : 0u);
    out += t[(n >> 18) & 63];
    out += t[(n >> 12) & 63];
    out += i + 1 < in.size() ? t[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? t[n & 63] : '=';
  }
  return out;
}

// A one-triangle .gltf with an embedded buffer: 3 float positions then 3 u16
// indices; `position_count` and `index_value` let a test break it.
std::string triangle_gltf(int position_count, int index_value, const std::string& node_extra) {
  const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 2, 0};
  const uint16_t ind[4] = {0, 1, static_cast<uint16_t>(index_value), 0};
  std::vector<uint8_t> buf(44);
  std::memcpy(buf.data(), pos, 36);
  std::memcpy(buf.data() + 36, ind, 8);
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],)"
         R"("nodes":[{"children":[1],"scale":[2,2,2]},{"mesh":0)" +
         node_extra + R"(}],"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)" +
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":)" + std::to_string(position_count) +
         R"(,"type":"VEC3"},{"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
         R"("buffers":[{"byteLength":44,"uri":"data:application/octet-stream;base64,)" +
         base64(buf) + R"("}]})";
}

exg::Status load_text(const std::string& name, const std::string& text, std::vector<float>& p,
                      std::vector<uint32_t>& idx) {
  const std::string path = temp_path(name);
  REQUIRE(exg::write_file_atomic(path, text.data(), text.size()).ok());
  const exg::Status s = exg::load_gltf_triangles(path, p, idx);
  std::remove(path.c_str());
  return s;
}

}  // namespace

TEST_CASE("conditioning: glTF node transforms apply and bad accessors are named") {
  std::vector<float> p;
  std::vector<uint32_t> idx;
  // Parent scale 2, child translation (1, 0, 0): vertex (1, 0, 0) -> (4, 0, 0).
  REQUIRE(load_text("ok.gltf", triangle_gltf(3, 2, R"(,"translation":[1,0,0])"), p, idx).ok());
  REQUIRE(p.size() == 9);
  CHECK(idx == std::vector<uint32_t>{0, 1, 2});
  CHECK(p[3] == doctest::Approx(4.0));
  CHECK(p[7] == doctest::Approx(4.0));
  // A 90-degree rotation about z (quaternion x, y, z, w): (1, 0, 0) -> (0, 1, 0), scaled by 2.
  REQUIRE(load_text("rot.gltf", triangle_gltf(3, 2, R"(,"rotation":[0,0,0.70710678,0.70710678])"), p, idx).ok());
  CHECK(p[3] == doctest::Approx(0.0).epsilon(1e-6));
  CHECK(p[4] == doctest::Approx(2.0));

  exg::Status s = load_text("count.gltf", triangle_gltf(4, 2, ""), p, idx);
  CHECK(has_text(s, "accessor 0 (POSITION of mesh 0 primitive 0)"));
  CHECK(p.empty());
  s = load_text("index.gltf", triangle_gltf(3, 7, ""), p, idx);
  CHECK(has_text(s, "accessor 1 (indices of mesh 0 primitive 0): index 7"));
  s = load_text("cycle.gltf", triangle_gltf(3, 2, R"(,"children":[0])"), p, idx);
  CHECK(has_text(s, "reached twice"));
  s = load_text("junk.gltf", "{\"asset\": [", p, idx);
  CHECK(has_text(s, "not a readable glTF file"));
}
