// GCA sparse layers (runtime/generate/gca/sparse.h, offline/train/layers_backward.h):
// coordinate sets, kernel maps against brute force, convolution against a naive
// loop (bit-exact: same summation order), finite-difference gradient checks of
// every layer, and bit-identical results for 1 and 2 threads and every SIMD path.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <tuple>
#include <vector>

#include "core/random.h"
#include "generate/gca/sparse.h"
#include "train/layers_backward.h"
#include "util/thread_pool.h"
#include "train/dropout.h"

using namespace exg;
using namespace exg::gca;

namespace {

struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(seed) {}
  uint64_t next() { return exg::mix64(s += exg::kGoldenGamma); }  // splitmix64's sequence
  double unit() { return exg::unit_double(next()); }
  float sym() { return static_cast<float>(2.0 * unit() - 1.0); }
  int32_t range(int32_t lo, int32_t hi) {
    const uint64_t span = static_cast<uint64_t>(int64_t{hi} - lo + 1);
    return static_cast<int32_t>(lo + static_cast<int64_t>(next() % span));
  }
};

std::vector<float> random_vec(size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (float& f : v) f = rng.sym();
  return v;
}

// Random coordinates in [lo, hi]^3 for `samples` samples, with duplicates.
std::vector<Coord> random_coords(size_t n, int32_t lo, int32_t hi, int32_t samples, Rng& rng) {
  std::vector<Coord> c(n);
  for (Coord& p : c) p = Coord{rng.range(0, samples - 1), rng.range(lo, hi), rng.range(lo, hi), rng.range(lo, hi)};
  return c;
}

CoordSet make_set(std::vector<Coord> c) {
  CoordSet s;
  s.assign(std::move(c));
  return s;
}

int32_t brute_find(const CoordSet& s, const Coord& c) {
  for (size_t i = 0; i < s.size(); ++i)
    if (s[i] == c) return static_cast<int32_t>(i);
  return -1;
}

int32_t fdiv2(int32_t v) { return static_cast<int32_t>(std::floor(v / 2.0)); }

// The union of s + offsets (the candidate set of the method, for the ball).
CoordSet dilate(const CoordSet& s, const std::vector<Coord>& offsets) {
  std::vector<Coord> c;
  for (const Coord& p : s.coords())
    for (const Coord& o : offsets) c.push_back(Coord{p.b, p.x + o.x, p.y + o.y, p.z + o.z});
  return make_set(std::move(c));
}

void check_gather(const KernelMap& m, const CoordSet& in, const CoordSet& out, const std::vector<Coord>& offsets,
                  int32_t scale) {
  REQUIRE(m.kernel == offsets.size());
  REQUIRE(m.out_count == out.size());
  REQUIRE(m.in_count == in.size());
  size_t bad = 0, valid = 0;
  for (size_t o = 0; o < out.size(); ++o)
    for (size_t k = 0; k < offsets.size(); ++k) {
      const Coord& c = out[o];
      const Coord q{c.b, scale * c.x + offsets[k].x, scale * c.y + offsets[k].y, scale * c.z + offsets[k].z};
      const int32_t want = brute_find(in, q);
      bad += m.idx[o * m.kernel + k] != want;
      valid += want >= 0;
    }
  CHECK(bad == 0);
  CHECK(valid > 0);
}

void check_up(const KernelMap& m, const CoordSet& coarse, const CoordSet& fine) {
  REQUIRE(m.kernel == 8);
  REQUIRE(m.out_count == fine.size());
  size_t bad = 0;
  for (size_t f = 0; f < fine.size(); ++f) {
    const Coord& c = fine[f];
    const Coord p{c.b, fdiv2(c.x), fdiv2(c.y), fdiv2(c.z)};
    const int32_t k = (c.z - 2 * p.z) * 4 + (c.y - 2 * p.y) * 2 + (c.x - 2 * p.x);
    for (int32_t j = 0; j < 8; ++j) bad += m.idx[f * 8 + size_t(j)] != (j == k ? brute_find(coarse, p) : -1);
  }
  CHECK(bad == 0);
}

bool same_map(const KernelMap& a, const KernelMap& b) {
  return a.kernel == b.kernel && a.out_count == b.out_count && a.in_count == b.in_count && a.idx == b.idx;
}

// Naive convolution in the documented order (bias, k ascending, ci ascending),
// one fused multiply-add a term like every SIMD path.
std::vector<float> naive_conv(const KernelMap& m, const std::vector<float>& x, uint32_t cin, const std::vector<float>& W,
                              const float* bias, uint32_t cout) {
  std::vector<float> y(size_t{m.out_count} * cout);
  for (size_t o = 0; o < m.out_count; ++o) {
    float* yr = &y[o * cout];
    for (uint32_t c = 0; c < cout; ++c) yr[c] = bias != nullptr ? bias[c] : 0.0f;
    for (size_t k = 0; k < m.kernel; ++k) {
      const int32_t i = m.idx[o * m.kernel + k];
      if (i < 0) continue;
      for (uint32_t ci = 0; ci < cin; ++ci)
        for (uint32_t c = 0; c < cout; ++c) yr[c] = std::fma(x[size_t(i) * cin + ci], W[(k * cin + ci) * cout + c], yr[c]);
    }
  }
  return y;
}

double dot(const std::vector<float>& a, const std::vector<float>& b) {
  double s = 0.0;
  for (size_t i = 0; i < a.size(); ++i) s += double{a[i]} * b[i];
  return s;
}

// Central-difference check of d/dp L at up to `probes` entries of `param`:
// L = loss() (computed in double), analytic gradient `grad`. Relative error
// |a - n| / max(|a|, |n|, floor) with floor = 1e-2 * max |grad| (entries whose
// gradient is tiny compared with the tensor's are dominated by float rounding).
double fd_check(std::vector<float>& param, const std::vector<float>& grad, const std::function<double()>& loss,
                float h, size_t probes, Rng& rng) {
  double gmax = 0.0;
  for (float g : grad) gmax = std::max(gmax, double{std::fabs(g)});
  const double floor = std::max(1e-2 * gmax, 1e-6);
  double worst = 0.0;
  for (size_t t = 0; t < std::min(probes, param.size()); ++t) {
    const size_t j = probes >= param.size() ? t : static_cast<size_t>(rng.next() % param.size());
    const float saved = param[j];
    param[j] = saved + h;
    const double lp = loss();
    param[j] = saved - h;
    const double lm = loss();
    param[j] = saved;
    const double num = (lp - lm) / (double{saved + h} - double{saved - h});
    const double err = std::fabs(num - grad[j]) / std::max({std::fabs(num), double{std::fabs(grad[j])}, floor});
    worst = std::max(worst, err);
  }
  return worst;
}

// A small random test set with enough neighbours (about 30% of a 7^3 box per sample).
CoordSet small_set(Rng& rng, size_t n = 220) { return make_set(random_coords(n, -3, 3, 2, rng)); }

struct ConvCase {
  KernelMap map;
  CoordSet in, out;
};

enum class MapKind { submanifold, ball, down, up };

ConvCase make_case(MapKind kind, Rng& rng) {
  ConvCase c;
  const CoordSet s = small_set(rng);
  switch (kind) {
    case MapKind::submanifold:
      c.in = s;
      c.map = submanifold_map(c.in);
      break;
    case MapKind::ball:
      c.in = s;
      c.out = dilate(s, offsets_l1_ball2());
      c.map = gather_map(c.in, c.out, offsets_l1_ball2());
      break;
    case MapKind::down:
      c.in = s;
      downsample_coords(c.in, c.out);
      c.map = down_map(c.in, c.out);
      break;
    case MapKind::up:
      c.out = s;
      downsample_coords(c.out, c.in);
      c.map = up_map(c.in, c.out);
      break;
  }
  return c;
}

const char* kind_name(MapKind k) {
  switch (k) {
    case MapKind::submanifold: return "submanifold";
    case MapKind::ball: return "ball";
    case MapKind::down: return "down";
    case MapKind::up: return "up";
  }
  return "";
}

std::vector<int> simd_levels() {
  const int saved = conv_simd_level();
  std::vector<int> levels;
  for (int l = 0; l <= 2; ++l) {
    set_conv_simd_level(l);
    if (conv_simd_level() == l) levels.push_back(l);
  }
  set_conv_simd_level(saved);
  return levels;
}

}  // namespace

TEST_CASE("gca layers: CoordSet sorts, dedupes and finds, with negative coordinates and samples") {
  std::vector<Coord> c = {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, -1, 0, 0}, {0, 0, 0, 0}, {0, 5, -7, -2},
                          {1, 0, 0, 0}, {0, 0, -1, 0}, {0, 0, 0, -1}, {1, -3, 2, 1}};
  const CoordSet s = make_set(c);
  REQUIRE(s.size() == 7);  // two duplicates removed
  for (size_t i = 1; i < s.size(); ++i) {
    const Coord& a = s[i - 1];
    const Coord& b = s[i];
    const bool less = a.b != b.b ? a.b < b.b : a.z != b.z ? a.z < b.z : a.y != b.y ? a.y < b.y : a.x < b.x;
    CHECK(less);
  }
  for (const Coord& p : c) {
    const int32_t i = s.find(p);
    REQUIRE(i >= 0);
    CHECK(s[size_t(i)] == p);
  }
  // Same xyz, different sample: distinct entries.
  CHECK(s.find({0, 0, 0, 0}) != s.find({1, 0, 0, 0}));
  CHECK(s.find({2, 0, 0, 0}) == -1);
  CHECK(s.find({0, 1, 0, 0}) == -1);
  CHECK(s.find({0, 0, 0, 1}) == -1);
  CoordSet empty;
  CHECK(empty.find({0, 0, 0, 0}) == -1);
  empty.assign({});
  CHECK(empty.size() == 0);
  CHECK(empty.find({0, 0, 0, 0}) == -1);

  // Random sets, including wide ranges (the std::sort fallback) and already sorted input.
  Rng rng(7);
  for (int32_t span : {3, 50, 1 << 30}) {
    std::vector<Coord> r = random_coords(3000, -span, span, 3, rng);
    std::vector<Coord> want = r;
    std::sort(want.begin(), want.end(), [](const Coord& a, const Coord& b) {
      return std::tie(a.b, a.z, a.y, a.x) < std::tie(b.b, b.z, b.y, b.x);
    });
    want.erase(std::unique(want.begin(), want.end()), want.end());
    const CoordSet rs = make_set(r);
    CHECK(rs.coords() == want);
    const CoordSet again = make_set(rs.coords());
    CHECK(again.coords() == want);
    size_t bad = 0;
    for (size_t i = 0; i < want.size(); ++i) bad += rs.find(want[i]) != static_cast<int32_t>(i);
    CHECK(bad == 0);
  }
}

TEST_CASE("gca layers: offsets tables") {
  const auto& o3 = offsets_3x3x3();
  REQUIRE(o3.size() == 27);
  CHECK(o3[0] == Coord{0, -1, -1, -1});
  CHECK(o3[1] == Coord{0, 0, -1, -1});   // x fastest
  CHECK(o3[3] == Coord{0, -1, 0, -1});   // then y
  CHECK(o3[13] == Coord{0, 0, 0, 0});
  const auto& ball = offsets_l1_ball2();
  REQUIRE(ball.size() == 25);
  CHECK(ball[0] == Coord{0, 0, 0, -2});
  CHECK(ball[12] == Coord{0, 0, 0, 0});
  for (size_t k = 0; k < 25; ++k) {
    CHECK(std::abs(ball[k].x) + std::abs(ball[k].y) + std::abs(ball[k].z) <= 2);
    CHECK(ball[24 - k] == Coord{0, -ball[k].x, -ball[k].y, -ball[k].z});
  }
}

TEST_CASE("gca layers: kernel maps match brute force (dense index and hash paths)") {
  Rng rng(11);
  ThreadPool pool(2);
  // Compact sets take the dense index; a set spread over a huge box takes the hash.
  for (int32_t spread : {0, 1}) {
    std::vector<Coord> c = random_coords(400, -4, 4, 2, rng);
    if (spread != 0)
      for (size_t i = 0; i < c.size(); i += 7) c[i].x += 4000000 * (c[i].b == 0 ? 1 : -1);
    const CoordSet s = make_set(c);
    const KernelMap sub = submanifold_map(s);
    check_gather(sub, s, s, offsets_3x3x3(), 1);
    CHECK(sub.self_transpose);

    // Ball map onto the dilation plus a few far points with no neighbours.
    std::vector<Coord> cand = dilate(s, offsets_l1_ball2()).coords();
    cand.push_back(Coord{0, 100, 100, 100});
    cand.push_back(Coord{5, 0, 0, 0});
    const CoordSet out = make_set(cand);
    CoordSet dil;
    dilate_coords(s, offsets_l1_ball2(), dil);
    CHECK(dil.coords() == dilate(s, offsets_l1_ball2()).coords());
    const KernelMap ball = gather_map(s, out, offsets_l1_ball2());
    check_gather(ball, s, out, offsets_l1_ball2(), 1);
    CHECK_FALSE(ball.self_transpose);

    CoordSet coarse;
    downsample_coords(s, coarse);
    std::vector<Coord> want;
    for (const Coord& p : s.coords()) want.push_back(Coord{p.b, fdiv2(p.x), fdiv2(p.y), fdiv2(p.z)});
    CHECK(coarse.coords() == make_set(want).coords());
    const KernelMap down = down_map(s, coarse);
    std::vector<Coord> off2;
    for (int32_t z = 0; z < 2; ++z)
      for (int32_t y = 0; y < 2; ++y)
        for (int32_t x = 0; x < 2; ++x) off2.push_back(Coord{0, x, y, z});
    check_gather(down, s, coarse, off2, 2);
    const KernelMap up = up_map(coarse, s);
    check_up(up, coarse, s);

    // The parallel, buffer-reusing overloads give the same maps.
    KernelMap m;
    submanifold_map(s, m, pool.parallel());
    CHECK(same_map(m, sub));
    gather_map(s, out, offsets_l1_ball2(), m, pool.parallel());
    CHECK(same_map(m, ball));
    down_map(s, coarse, m, pool.parallel());
    CHECK(same_map(m, down));
    up_map(coarse, s, m, pool.parallel());
    CHECK(same_map(m, up));

    // Transpose: every (o, k) with idx >= 0 listed under its input, ascending.
    KernelMap t = ball;
    t.build_transpose();
    REQUIRE(t.t_offsets.size() == s.size() + 1);
    std::vector<std::vector<uint32_t>> lists(s.size());
    for (uint32_t e = 0; e < t.idx.size(); ++e)
      if (t.idx[e] >= 0) lists[size_t(t.idx[e])].push_back(e);
    size_t bad = 0;
    for (size_t i = 0; i < s.size(); ++i)
      bad += !std::equal(lists[i].begin(), lists[i].end(), t.t_pairs.begin() + t.t_offsets[i],
                         t.t_pairs.begin() + t.t_offsets[i + 1]) ||
             lists[i].size() != t.t_offsets[i + 1] - t.t_offsets[i];
    CHECK(bad == 0);
  }
  // Empty sets.
  const CoordSet empty;
  const CoordSet one = make_set({{0, 0, 0, 0}});
  CHECK(submanifold_map(empty).idx.empty());
  const KernelMap m = gather_map(empty, one, offsets_3x3x3());
  CHECK(std::all_of(m.idx.begin(), m.idx.end(), [](int32_t v) { return v == -1; }));
}

TEST_CASE("gca layers: conv_forward equals a naive loop bit for bit, on every SIMD path") {
  Rng rng(21);
  const CoordSet s = small_set(rng, 500);
  const KernelMap sub = submanifold_map(s);
  const CoordSet cand = dilate(s, offsets_l1_ball2());
  const KernelMap ball = gather_map(s, cand, offsets_l1_ball2());
  // A 5x5x5 window: longer than the list path's limit (the scalar path).
  std::vector<Coord> big;
  for (int32_t z = -2; z <= 2; ++z)
    for (int32_t y = -2; y <= 2; ++y)
      for (int32_t x = -2; x <= 2; ++x) big.push_back(Coord{0, x, y, z});
  const KernelMap wide = gather_map(s, s, big);
  KernelMap ball_csr = ball;  // the transposed application through the CSR transpose
  ball_csr.build_transpose();
  CoordSet coarse;
  downsample_coords(s, coarse);
  const KernelMap down = down_map(s, coarse), up = up_map(coarse, s);
  const int saved = conv_simd_level();
  struct Shape {
    uint32_t cin, cout;
  };
  for (const KernelMap* m : std::vector<const KernelMap*>{&sub, &ball, &wide, &ball_csr, &down, &up})
    for (Shape sh : {Shape{10, 16}, Shape{16, 16}, Shape{16, 32}, Shape{32, 16}, Shape{32, 32}, Shape{16, 9},
                     Shape{48, 16}, Shape{3, 70}, Shape{1, 1}}) {
      CAPTURE(sh.cin);
      CAPTURE(sh.cout);
      CAPTURE(m->kernel);
      const std::vector<float> x = random_vec(size_t{m->in_count} * sh.cin, rng);
      const std::vector<float> W = random_vec(size_t{m->kernel} * sh.cin * sh.cout, rng);
      const std::vector<float> b = random_vec(sh.cout, rng);
      const std::vector<float> want = naive_conv(*m, x, sh.cin, W, b.data(), sh.cout);
      const std::vector<float> want_nb = naive_conv(*m, x, sh.cin, W, nullptr, sh.cout);
      for (int level : simd_levels()) {
        CAPTURE(level);
        set_conv_simd_level(level);
        std::vector<float> y(want.size(), 99.0f);
        conv_forward(*m, x.data(), sh.cin, W.data(), b.data(), sh.cout, y.data(), Parallel());
        CHECK(std::memcmp(y.data(), want.data(), y.size() * sizeof(float)) == 0);
        conv_forward(*m, x.data(), sh.cin, W.data(), nullptr, sh.cout, y.data(), Parallel());
        CHECK(std::memcmp(y.data(), want_nb.data(), y.size() * sizeof(float)) == 0);
        // Transposed application against its own naive loop (tolerance: order differs).
        std::vector<float> dy = random_vec(size_t{m->out_count} * sh.cout, rng);
        std::vector<float> dx(size_t{m->in_count} * sh.cin, 0.5f), ref(dx);
        for (size_t o = 0; o < m->out_count; ++o)
          for (size_t k = 0; k < m->kernel; ++k) {
            const int32_t i = m->idx[o * m->kernel + k];
            if (i < 0) continue;
            for (uint32_t ci = 0; ci < sh.cin; ++ci) {
              double acc = 0.0;
              for (uint32_t co = 0; co < sh.cout; ++co)
                acc += double{W[(k * sh.cin + ci) * sh.cout + co]} * dy[o * sh.cout + co];
              ref[size_t(i) * sh.cin + ci] += static_cast<float>(acc);
            }
          }
        conv_transpose_accumulate(*m, dy.data(), sh.cout, W.data(), sh.cin, dx.data(), Parallel());
        double worst = 0.0;
        for (size_t j = 0; j < dx.size(); ++j) worst = std::max(worst, double{std::fabs(dx[j] - ref[j])});
        CHECK(worst < 1e-4 * std::sqrt(static_cast<double>(sh.cout * m->kernel)) + 1e-5);
      }
    }
  set_conv_simd_level(saved);
}

TEST_CASE("gca layers: a given mirrored transpose and a sorted-only set give the same results") {
  Rng rng(23);
  const CoordSet s = small_set(rng, 400);
  const CoordSet cand = dilate(s, offsets_l1_ball2());
  // Sorted-only sets find by binary search: the same answers as the hash.
  CoordSet cand_sorted;
  cand_sorted.assign(cand.coords(), CoordIndex::sorted_only);
  for (size_t i = 0; i < cand.size(); ++i) CHECK(cand_sorted.find(cand[i]) == static_cast<int32_t>(i));
  for (const Coord& c : s.coords()) {
    const Coord far{c.b, c.x + 1000, c.y, c.z};
    CHECK(cand_sorted.find(far) == -1);
    CHECK(cand.find(far) == -1);
  }
  KernelMap ball = gather_map(s, cand, offsets_l1_ball2());
  ThreadPool pool(2);
  for (int threads : {1, 2}) {
    const Parallel par = threads == 1 ? Parallel{} : pool.parallel();
    for (uint32_t cout : {9u, 16u}) {
      const uint32_t cin = 16;
      const std::vector<float> W = random_vec(size_t{ball.kernel} * cin * cout, rng);
      const std::vector<float> dy = random_vec(size_t{ball.out_count} * cout, rng);
      std::vector<float> built(size_t{ball.in_count} * cin, 0.25f), given(built);
      ball.transpose_idx.clear();
      conv_transpose_accumulate(ball, dy.data(), cout, W.data(), cin, built.data(), par);
      // The trainer's route: the reverse gather (candidates -> inputs), mirrored.
      KernelMap reverse;
      gather_map(cand_sorted, s, offsets_l1_ball2(), reverse, par);
      ball.transpose_idx = reverse.idx;
      ball.transpose_mirrored = true;
      conv_transpose_accumulate(ball, dy.data(), cout, W.data(), cin, given.data(), par);
      CHECK(std::memcmp(built.data(), given.data(), built.size() * sizeof(float)) == 0);
      // Overwrite mode equals accumulating onto zeros.
      std::vector<float> zero(built.size(), 0.0f), fresh(built.size(), 7.0f);
      conv_transpose_accumulate(ball, dy.data(), cout, W.data(), cin, zero.data(), par);
      conv_transpose_accumulate(ball, dy.data(), cout, W.data(), cin, fresh.data(), par, false);
      CHECK(std::memcmp(zero.data(), fresh.data(), zero.size() * sizeof(float)) == 0);
    }
  }
}

TEST_CASE("gca layers: conv gradients match finite differences for every map kind") {
  // Tolerance: relative error < 1e-2 (see fd_check), loss L = sum(y * r) in double.
  Rng rng(31);
  for (MapKind kind : {MapKind::submanifold, MapKind::ball, MapKind::down, MapKind::up}) {
    CAPTURE(kind_name(kind));
    ConvCase c = make_case(kind, rng);
    const KernelMap& m = c.map;
    struct Shape {
      uint32_t cin, cout;
    };
    for (Shape sh : {Shape{16, 16}, Shape{10, 16}, Shape{16, 9}, Shape{5, 7}}) {
      CAPTURE(sh.cin);
      CAPTURE(sh.cout);
      std::vector<float> x = random_vec(size_t{m.in_count} * sh.cin, rng);
      std::vector<float> W = random_vec(size_t{m.kernel} * sh.cin * sh.cout, rng);
      std::vector<float> b = random_vec(sh.cout, rng);
      const std::vector<float> r = random_vec(size_t{m.out_count} * sh.cout, rng);
      std::vector<float> y(r.size());
      auto loss = [&] {
        conv_forward(m, x.data(), sh.cin, W.data(), b.data(), sh.cout, y.data(), Parallel());
        return dot(y, r);
      };
      // Accumulation: gradients start non-zero and must be added to.
      std::vector<float> dx(x.size(), 1.0f), dW(W.size(), 1.0f), db(b.size(), 1.0f);
      conv_backward(m, x.data(), sh.cin, W.data(), sh.cout, r.data(), dx.data(), dW.data(), db.data(), Parallel());
      for (auto* v : {&dx, &dW, &db})
        for (float& f : *v) f -= 1.0f;
      CHECK(fd_check(x, dx, loss, 1e-2f, 40, rng) < 1e-2);
      CHECK(fd_check(W, dW, loss, 1e-2f, 40, rng) < 1e-2);
      CHECK(fd_check(b, db, loss, 1e-2f, 40, rng) < 1e-2);
    }
  }
}

TEST_CASE("gca layers: group norm forward normalises per (sample, group) and its gradient matches") {
  Rng rng(41);
  const uint32_t n = 60, channels = 8;
  std::vector<int32_t> sample_of(n);
  for (uint32_t i = 0; i < n; ++i) sample_of[i] = i < 25 ? 0 : 1;  // 2 samples of different sizes
  for (uint32_t groups : {2u, 4u}) {
    CAPTURE(groups);
    std::vector<float> x = random_vec(size_t{n} * channels, rng);
    for (uint32_t i = 25; i < n; ++i)
      for (uint32_t c = 0; c < channels; ++c) x[i * channels + c] = 3.0f * x[i * channels + c] + 2.0f;
    std::vector<float> gamma = random_vec(channels, rng), beta = random_vec(channels, rng);
    std::vector<float> y(x.size()), mean(2 * groups), rstd(2 * groups);
    // With gamma = 1, beta = 0: mean 0 and variance 1 per (sample, group).
    const std::vector<float> ones(channels, 1.0f), zeros(channels, 0.0f);
    group_norm_forward(x.data(), n, channels, groups, sample_of.data(), 2, ones.data(), zeros.data(), 1e-5f, y.data(),
                       mean.data(), rstd.data(), Parallel());
    const uint32_t cpg = channels / groups;
    for (int32_t s = 0; s < 2; ++s)
      for (uint32_t g = 0; g < groups; ++g) {
        double m = 0, q = 0, xm = 0;
        size_t cnt = 0;
        for (uint32_t i = 0; i < n; ++i) {
          if (sample_of[i] != s) continue;
          for (uint32_t c = g * cpg; c < (g + 1) * cpg; ++c) {
            m += y[i * channels + c];
            q += double{y[i * channels + c]} * y[i * channels + c];
            xm += x[i * channels + c];
            ++cnt;
          }
        }
        CHECK(std::fabs(m / double(cnt)) < 1e-5);
        CHECK(std::fabs(q / double(cnt) - 1.0) < 1e-3);
        CHECK(std::fabs(mean[size_t(s) * groups + g] - xm / double(cnt)) < 1e-5);
      }
    const std::vector<float> r = random_vec(x.size(), rng);
    auto loss = [&] {
      group_norm_forward(x.data(), n, channels, groups, sample_of.data(), 2, gamma.data(), beta.data(), 1e-5f,
                         y.data(), nullptr, nullptr, Parallel());
      return dot(y, r);
    };
    group_norm_forward(x.data(), n, channels, groups, sample_of.data(), 2, gamma.data(), beta.data(), 1e-5f, y.data(),
                       mean.data(), rstd.data(), Parallel());
    std::vector<float> dx(x.size(), 0.0f), dg(channels, 0.0f), dbeta(channels, 0.0f);
    group_norm_backward(x.data(), n, channels, groups, sample_of.data(), 2, gamma.data(), mean.data(), rstd.data(),
                        r.data(), dx.data(), dg.data(), dbeta.data(), Parallel());
    CHECK(fd_check(x, dx, loss, 1e-2f, 80, rng) < 1e-2);
    CHECK(fd_check(gamma, dg, loss, 1e-2f, channels, rng) < 1e-2);
    CHECK(fd_check(beta, dbeta, loss, 1e-2f, channels, rng) < 1e-2);
  }
}

TEST_CASE("gca layers: relu and dropout gradients match finite differences") {
  Rng rng(51);
  // ReLU away from the kink: |x| >= 0.1 so that x +- h keeps its side.
  std::vector<float> x = random_vec(300, rng);
  for (float& v : x) v = v < 0 ? v - 0.1f : v + 0.1f;
  const std::vector<float> r = random_vec(x.size(), rng);
  std::vector<float> y(x.size());
  auto relu_loss = [&] {
    relu_forward(x.data(), x.size(), y.data());
    return dot(y, r);
  };
  std::vector<float> dx(x.size(), 0.0f);
  relu_backward(x.data(), r.data(), x.size(), dx.data());
  CHECK(fd_check(x, dx, relu_loss, 1e-3f, 300, rng) < 1e-2);
  relu_forward(x.data(), x.size(), y.data());
  for (size_t i = 0; i < x.size(); ++i) CHECK(y[i] == (x[i] > 0 ? x[i] : 0.0f));

  // Dropout with a fixed seed.
  const float p = 0.3f;
  const uint64_t seed = 0xABCDEF12345ULL;
  auto drop_loss = [&] {
    dropout_forward(x.data(), x.size(), p, seed, y.data());
    return dot(y, r);
  };
  std::fill(dx.begin(), dx.end(), 0.0f);
  dropout_backward(r.data(), x.size(), p, seed, dx.data());
  CHECK(fd_check(x, dx, drop_loss, 1e-3f, 300, rng) < 1e-2);
}

TEST_CASE("gca layers: dropout mask is a pure function of (seed, index) with the right rate") {
  const size_t n = 200000;
  std::vector<float> x(n, 1.0f), y(n), y2(n);
  dropout_forward(x.data(), n, 0.1f, 5, y.data());
  dropout_forward(x.data(), n, 0.1f, 5, y2.data());
  CHECK(y == y2);
  size_t kept = 0;
  for (size_t i = 0; i < n; ++i) {
    CHECK((y[i] == 0.0f) == !dropout_keep(5, i, 0.1f));
    kept += y[i] != 0.0f;
    if (y[i] != 0.0f) CHECK(y[i] == 1.0f / 0.9f);
  }
  CHECK(std::fabs(double(kept) / double(n) - 0.9) < 0.005);
  dropout_forward(x.data(), n, 0.1f, 6, y2.data());
  CHECK(y != y2);
  dropout_forward(x.data(), n, 0.0f, 5, y2.data());
  CHECK(y2 == x);
}

TEST_CASE("gca layers: outputs and gradients are bit-identical with 1 and 2 threads") {
  Rng rng(61);
  // Big enough for many parallel blocks: 3 samples of a dense-ish 18^3 box.
  const CoordSet s = make_set(random_coords(9000, -9, 8, 3, rng));
  const CoordSet cand = dilate(s, offsets_l1_ball2());
  CoordSet coarse;
  downsample_coords(s, coarse);
  std::vector<int32_t> sample_of(s.size());
  for (size_t i = 0; i < s.size(); ++i) sample_of[i] = s[i].b;
  struct Result {
    std::vector<KernelMap> maps;
    std::vector<std::vector<float>> out;
  };
  auto run = [&](int threads) {
    ThreadPool pool(threads);
    const Parallel par = pool.parallel();
    Result res;
    res.maps.resize(4);
    submanifold_map(s, res.maps[0], par);
    gather_map(s, cand, offsets_l1_ball2(), res.maps[1], par);
    down_map(s, coarse, res.maps[2], par);
    up_map(coarse, s, res.maps[3], par);
    res.maps[1].build_transpose();
    Rng r(99);
    const uint32_t cins[4] = {16, 16, 16, 32}, couts[4] = {16, 9, 32, 16};
    for (size_t m = 0; m < 4; ++m) {
      const KernelMap& map = res.maps[m];
      const std::vector<float> x = random_vec(size_t{map.in_count} * cins[m], r);
      const std::vector<float> W = random_vec(size_t{map.kernel} * cins[m] * couts[m], r);
      const std::vector<float> b = random_vec(couts[m], r);
      std::vector<float> y(size_t{map.out_count} * couts[m]);
      conv_forward(map, x.data(), cins[m], W.data(), b.data(), couts[m], y.data(), par);
      std::vector<float> dx(x.size(), 0.0f), dW(W.size(), 0.0f), db(b.size(), 0.0f);
      conv_backward(map, x.data(), cins[m], W.data(), couts[m], y.data(), dx.data(), dW.data(), db.data(), par);
      res.out.push_back(y);
      res.out.push_back(dx);
      res.out.push_back(dW);
      res.out.push_back(db);
    }
    const uint32_t ch = 16, groups = 4;
    const std::vector<float> x = random_vec(s.size() * ch, r), g = random_vec(ch, r), be = random_vec(ch, r);
    std::vector<float> y(x.size()), mean(3 * groups), rstd(3 * groups);
    group_norm_forward(x.data(), static_cast<uint32_t>(s.size()), ch, groups, sample_of.data(), 3, g.data(),
                       be.data(), 1e-5f, y.data(), mean.data(), rstd.data(), par);
    std::vector<float> dx(x.size(), 0.0f), dg(ch, 0.0f), db(ch, 0.0f);
    group_norm_backward(x.data(), static_cast<uint32_t>(s.size()), ch, groups, sample_of.data(), 3, g.data(),
                        mean.data(), rstd.data(), y.data(), dx.data(), dg.data(), db.data(), par);
    for (auto* v : {&y, &mean, &rstd, &dx, &dg, &db}) res.out.push_back(*v);
    return res;
  };
  const Result a = run(1), b = run(2);
  for (size_t m = 0; m < a.maps.size(); ++m) {
    CHECK(same_map(a.maps[m], b.maps[m]));
    CHECK(a.maps[m].t_pairs == b.maps[m].t_pairs);
  }
  REQUIRE(a.out.size() == b.out.size());
  for (size_t i = 0; i < a.out.size(); ++i) {
    CAPTURE(i);
    REQUIRE(a.out[i].size() == b.out[i].size());
    CHECK(std::memcmp(a.out[i].data(), b.out[i].data(), a.out[i].size() * sizeof(float)) == 0);
  }
  // And the same gradients on every SIMD path.
  const int saved = conv_simd_level();
  for (int level : simd_levels()) {
    set_conv_simd_level(level);
    const Result c = run(2);
    for (size_t i = 0; i < a.out.size(); ++i) {
      CAPTURE(level);
      CAPTURE(i);
      CHECK(std::memcmp(a.out[i].data(), c.out[i].data(), a.out[i].size() * sizeof(float)) == 0);
    }
  }
  set_conv_simd_level(saved);
}
