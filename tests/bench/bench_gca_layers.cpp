// GCA sparse layers benchmark: conv_forward / conv_backward and map builds on a
// synthetic set shaped like a training batch: a thin spherical shell of radius
// 24 voxels in a 64^3 grid (about 7,000 surface voxels, like the shared plant's
// ~6,300) replicated as 8 samples. Best of runs, 1 and 2 threads; GFLOP/s
// count 2 flops per multiply-add over the valid map entries only. Prints
// `name: value` lines. Not part of the test suite.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "generate/gca/sparse.h"
#include "train/layers_backward.h"
#include "support/bench_timer.h"
#include "util/thread_pool.h"

using namespace exg;
using namespace exg::gca;
using exg::test::best_ms;

namespace {


std::vector<Coord> shell(int32_t samples) {
  std::vector<Coord> c;
  for (int32_t b = 0; b < samples; ++b)
    for (int32_t z = 0; z < 64; ++z)
      for (int32_t y = 0; y < 64; ++y)
        for (int32_t x = 0; x < 64; ++x) {
          const double d = std::sqrt((x - 31.5) * (x - 31.5) + (y - 31.5) * (y - 31.5) + (z - 31.5) * (z - 31.5));
          if (std::fabs(d - 24.0) < 0.5) c.push_back(Coord{b, x, y, z});
        }
  return c;
}

CoordSet dilate(const CoordSet& s, const std::vector<Coord>& offsets) {
  std::vector<Coord> c;
  c.reserve(s.size() * offsets.size());
  for (const Coord& p : s.coords())
    for (const Coord& o : offsets) c.push_back(Coord{p.b, p.x + o.x, p.y + o.y, p.z + o.z});
  CoordSet out;
  out.assign(std::move(c));
  return out;
}

size_t valid_entries(const KernelMap& m) {
  return static_cast<size_t>(std::count_if(m.idx.begin(), m.idx.end(), [](int32_t v) { return v >= 0; }));
}

std::vector<float> filled(size_t n, float scale) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = scale * static_cast<float>((i * 2654435761u) % 1000) / 1000.0f - 0.5f * scale;
  return v;
}

void bench_conv(const char* name, const KernelMap& m, uint32_t cin, uint32_t cout, const Parallel& par, int threads) {
  const std::vector<float> x = filled(size_t{m.in_count} * cin, 1.0f);
  const std::vector<float> W = filled(size_t{m.kernel} * cin * cout, 0.1f);
  const std::vector<float> b = filled(cout, 0.1f);
  std::vector<float> y(size_t{m.out_count} * cout), dx(x.size()), dW(W.size()), db(cout);
  const double gflop = 2.0 * static_cast<double>(valid_entries(m)) * cin * cout * 1e-9;
  const double fwd = best_ms(9, [&] { conv_forward(m, x.data(), cin, W.data(), b.data(), cout, y.data(), par); });
  const double bwd = best_ms(9, [&] {
    conv_backward(m, x.data(), cin, W.data(), cout, y.data(), dx.data(), dW.data(), db.data(), par);
  });
  std::printf("conv_forward_ms %s threads=%d: %.3f\n", name, threads, fwd);
  std::printf("conv_forward_gflops %s threads=%d: %.1f\n", name, threads, gflop / (fwd * 1e-3));
  std::printf("conv_backward_ms %s threads=%d (dx + dW + db): %.3f\n", name, threads, bwd);
  std::printf("conv_backward_gflops %s threads=%d: %.1f\n", name, threads, 2.0 * gflop / (bwd * 1e-3));
}

void bench_norm(const CoordSet& s, uint32_t channels, uint32_t groups, const Parallel& par, int threads) {
  const uint32_t n = static_cast<uint32_t>(s.size()), samples = 8;
  std::vector<int32_t> sample_of(n);
  for (uint32_t i = 0; i < n; ++i) sample_of[i] = s[i].b;
  const std::vector<float> x = filled(size_t{n} * channels, 2.0f), g = filled(channels, 1.0f), b = filled(channels, 1.0f);
  std::vector<float> y(x.size()), dx(x.size()), dg(channels), db(channels), mean(samples * groups), rstd(samples * groups);
  const double fwd = best_ms(9, [&] {
    group_norm_forward(x.data(), n, channels, groups, sample_of.data(), samples, g.data(), b.data(), 1e-5f, y.data(),
                       mean.data(), rstd.data(), par);
  });
  const double bwd = best_ms(9, [&] {
    group_norm_backward(x.data(), n, channels, groups, sample_of.data(), samples, g.data(), mean.data(), rstd.data(),
                        y.data(), dx.data(), dg.data(), db.data(), par);
  });
  std::printf("group_norm_forward_ms %ux%u threads=%d: %.3f\n", n, channels, threads, fwd);
  std::printf("group_norm_backward_ms %ux%u threads=%d: %.3f\n", n, channels, threads, bwd);
}

}  // namespace

int main() {
  const std::vector<Coord> coords = shell(8);
  CoordSet fine;
  fine.assign(coords);
  CoordSet coarse;
  downsample_coords(fine, coarse);
  const CoordSet cand = dilate(fine, offsets_l1_ball2());
  std::printf("fine_voxels (8 samples): %zu\n", fine.size());
  std::printf("coarse_voxels: %zu\n", coarse.size());
  std::printf("candidate_voxels: %zu\n", cand.size());
  std::printf("conv_simd_level: %d\n", conv_simd_level());

  std::printf("coordset_assign_ms (fine, unsorted input): %.3f\n", best_ms(9, [&] {
                std::vector<Coord> c(coords.rbegin(), coords.rend());
                CoordSet s;
                s.assign(std::move(c));
              }));
  std::printf("candidate_set_sort_ms (all s + offsets, assign sorts): %.3f\n",
              best_ms(5, [&] { (void)dilate(fine, offsets_l1_ball2()); }));
  std::printf("candidate_set_dilate_coords_ms: %.3f\n", best_ms(9, [&] {
                CoordSet c;
                dilate_coords(fine, offsets_l1_ball2(), c);
              }));
  std::printf("downsample_coords_ms: %.3f\n", best_ms(9, [&] {
                CoordSet c;
                downsample_coords(fine, c);
              }));

  for (int threads : {1, 2}) {
    ThreadPool pool(threads);
    const Parallel par = pool.parallel();
    KernelMap sub, csub, ball, down, up;
    std::printf("map_submanifold_ms threads=%d: %.3f\n", threads, best_ms(9, [&] { submanifold_map(fine, sub, par); }));
    std::printf("map_submanifold_coarse_ms threads=%d: %.3f\n", threads,
                best_ms(9, [&] { submanifold_map(coarse, csub, par); }));
    std::printf("map_ball_ms threads=%d: %.3f\n", threads,
                best_ms(9, [&] { gather_map(fine, cand, offsets_l1_ball2(), ball, par); }));
    std::printf("map_down_ms threads=%d: %.3f\n", threads, best_ms(9, [&] { down_map(fine, coarse, down, par); }));
    std::printf("map_up_ms threads=%d: %.3f\n", threads, best_ms(9, [&] { up_map(coarse, fine, up, par); }));
    if (threads == 1) {
      KernelMap t = ball;
      std::printf("map_ball_transpose_ms: %.3f\n", best_ms(5, [&] { t.build_transpose(); }));
      std::printf("valid_per_row submanifold: %.2f\n", double(valid_entries(sub)) / double(sub.out_count));
      std::printf("valid_per_row ball: %.2f\n", double(valid_entries(ball)) / double(ball.out_count));
    }
    bench_conv("16->16 submanifold fine", sub, 16, 16, par, threads);
    bench_conv("32->32 submanifold coarse", csub, 32, 32, par, threads);
    bench_conv("16->32 down", down, 16, 32, par, threads);
    bench_conv("32->16 up", up, 32, 16, par, threads);
    bench_conv("16->9 ball onto candidates", ball, 16, 9, par, threads);
    bench_conv("10->16 submanifold fine", sub, 10, 16, par, threads);
    bench_norm(fine, 16, 4, par, threads);
    bench_norm(coarse, 32, 4, par, threads);
    if (threads == 1) {
      const int saved = conv_simd_level();
      for (int level = 0; level <= 2; ++level) {
        set_conv_simd_level(level);
        if (conv_simd_level() != level) continue;
        char name[64];
        std::snprintf(name, sizeof name, "16->16 submanifold fine simd=%d", level);
        bench_conv(name, sub, 16, 16, par, threads);
        std::snprintf(name, sizeof name, "32->32 submanifold coarse simd=%d", level);
        bench_conv(name, csub, 32, 32, par, threads);
      }
      set_conv_simd_level(saved);
    }
  }
  return 0;
}
