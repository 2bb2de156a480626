// Soak: many generations through the C API as a long game session makes them,
// with resident memory sampled after each. Random conditionings (boxes,
// meshes, cell lists), seeds, search modes and thread counts (contexts over
// pools of 1, 2 and 4 threads); a bundle loaded and destroyed beside them every
// 50 generations; every 100th generation asks for more than its memory budget
// and must be refused naming the size it needed. RSS after the last generation
// must stay within 5% of RSS after the 100th. Two samples a generation: RSS as
// the game sees it (it moves with the size of the last result, whose freed
// pages glibc keeps or returns), and RSS after malloc_trim(0) (free pages
// returned: what stays is live or fragmented memory, where a leak shows); the
// verdict is on the second, and on the median of the first over the first and
// the last 100 generations (its peaks are printed: they follow the largest
// result in the window).
//   bench_soak [BUNDLE (default out/plant.exgb)] [GENERATIONS (default 2000)]
// Writes out/bench_soak.csv (generation, rss_mb, trimmed_rss_mb) and out/bench_soak.png.
#include <excellgen/excellgen.h>
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <unistd.h>
#include <vector>

#include "core/random.h"
#include "image/plot.h"
#include "util/thread_pool.h"

namespace {

double rss_mb() {
  long pages_total = 0, pages_resident = 0;
  FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f) return 0;
  const int got = std::fscanf(f, "%ld %ld", &pages_total, &pages_resident);
  std::fclose(f);
  return got == 2 ? static_cast<double>(pages_resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1 << 20) : 0;
}

std::string last_message;
void remember(void*, exg_log_level level, uint32_t, const char* message) {
  if (level >= EXG_LOG_ERROR) last_message = message;
}
void pool_for(void* user, uint32_t count, exg_task_fn task, void* data) {
  static_cast<exg::ThreadPool*>(user)->run(count, task, data);
}

// The soak's random choices: a counter through splitmix64 (core/random.h).
struct Draws {
  uint64_t seed, counter = 0;
  uint64_t next() { return exg::splitmix64(seed ^ (exg::kGoldenGamma * ++counter)); }
  double next_double() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
};

struct Host {
  std::unique_ptr<exg::ThreadPool> pool;
  exg_context* ctx = nullptr;
};

// A random closed surface: an octahedron with jittered vertices around a centre.
void random_mesh(Draws& rng, std::vector<float>& positions, std::vector<uint32_t>& indices) {
  auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * static_cast<float>(rng.next_double()); };
  const float c[3] = {uniform(-0.4f, 0.4f), uniform(-0.4f, 0.4f), uniform(-0.4f, 0.4f)};
  const float axes[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
  positions.clear();
  for (const auto& a : axes) {
    const float r = uniform(0.15f, 0.5f);
    for (int k = 0; k < 3; ++k) positions.push_back(c[k] + r * a[k]);
  }
  indices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
}

}  // namespace

int main(int argc, char** argv) {
  const std::string bundle_path = argc > 1 ? argv[1] : "out/plant.exgb";
  const int generations = argc > 2 ? std::atoi(argv[2]) : 2000;
  if (generations < 100) return std::fprintf(stderr, "bench_soak: GENERATIONS must be at least 100\n"), 2;
  Host hosts[3];
  const int threads[3] = {1, 2, 4};
  for (int h = 0; h < 3; ++h) {
    hosts[h].pool = std::make_unique<exg::ThreadPool>(threads[h]);
    exg_context_desc d;
    std::memset(&d, 0, sizeof d);
    d.struct_size = sizeof d;
    d.api_version = EXG_API_VERSION;
    d.logger = {remember, nullptr};
    d.parallel = {pool_for, hosts[h].pool.get(), static_cast<uint32_t>(threads[h])};
    if (exg_context_create(&d, &hosts[h].ctx) != EXG_OK) return std::fprintf(stderr, "bench_soak: no context\n"), 1;
  }
  exg_bundle* bundle = nullptr;
  if (exg_bundle_load_file(hosts[0].ctx, bundle_path.c_str(), &bundle) != EXG_OK)
    return std::fprintf(stderr, "bench_soak: cannot load %s: %s\n", bundle_path.c_str(), last_message.c_str()), 1;
  exg_bundle_info info;
  std::memset(&info, 0, sizeof info);
  info.struct_size = sizeof info;
  exg_bundle_get_info(bundle, &info);

  Draws rng{2026};
  std::vector<float> rss(static_cast<size_t>(generations)), trimmed(rss.size()), xs(rss.size());
  std::vector<float> positions;
  std::vector<uint32_t> indices, cells;
  size_t splats_total = 0, refused_as_expected = 0;
  int failures = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < generations; ++i) {
    Host& host = hosts[rng.next() % 3];
    exg_conditioning* cond = nullptr;
    exg_result r;
    const uint64_t kind = rng.next() % 3;
    if (kind == 0) {
      float c[3], h[3];
      for (int a = 0; a < 3; ++a) {
        c[a] = static_cast<float>(rng.next_double() * 1.2 - 0.6);
        h[a] = static_cast<float>(0.1 + rng.next_double() * 0.4);
      }
      r = exg_conditioning_from_box(host.ctx, bundle, c, h, nullptr, &cond);
    } else if (kind == 1) {
      random_mesh(rng, positions, indices);
      r = exg_conditioning_from_mesh(host.ctx, bundle, positions.data(), positions.size() / 3, indices.data(),
                                     indices.size(), rng.next() % 2 ? EXG_MESH_SOLID : EXG_MESH_SURFACE, &cond);
    } else {
      const uint32_t n = 1 + static_cast<uint32_t>(rng.next() % 300), R = info.coarse_resolution;
      cells.clear();
      int p[3] = {static_cast<int>(rng.next() % R), static_cast<int>(rng.next() % R), static_cast<int>(rng.next() % R)};
      for (uint32_t k = 0; k < n; ++k)  // a random walk: a connected blob (repeats allowed)
        for (int a = 0; a < 3; ++a) {
          p[a] = std::min(static_cast<int>(R) - 1, std::max(0, p[a] + static_cast<int>(rng.next() % 3) - 1));
          cells.push_back(static_cast<uint32_t>(p[a]));
        }
      r = exg_conditioning_from_cells(host.ctx, bundle, cells.data(), n, &cond);
    }
    if (r == EXG_OK) {
      exg_generate_desc g;
      std::memset(&g, 0, sizeof g);
      g.struct_size = sizeof g;
      g.conditioning = cond;
      g.seed = rng.next();
      g.search = rng.next() % 4 == 0 ? EXG_SEARCH_EXACT : EXG_SEARCH_FAST;
      const bool over = i % 100 == 99;
      if (over) g.memory_budget_bytes = 4096;  // far below any result
      exg_splats* s = nullptr;
      r = exg_generate(host.ctx, bundle, &g, &s);
      if (over) {
        const bool named = last_message.find("bytes) is over the memory budget of 4096 bytes") != std::string::npos;
        if (r == EXG_ERROR_OVER_BUDGET && named) ++refused_as_expected;
        else std::fprintf(stderr, "generation %d: expected an over-budget refusal naming the size, got %s (%s)\n", i,
                          exg_result_string(r), last_message.c_str()), ++failures;
      } else if (r == EXG_OK) {
        exg_splats_data d;
        exg_splats_view(s, &d);
        splats_total += d.count;
      } else if (r != EXG_ERROR_EMPTY_CONDITIONING) {
        std::fprintf(stderr, "generation %d: %s (%s)\n", i, exg_result_string(r), last_message.c_str());
        ++failures;
      }
      exg_splats_destroy(s);
    } else if (r != EXG_ERROR_EMPTY_CONDITIONING && r != EXG_ERROR_OUTSIDE_GRID) {
      std::fprintf(stderr, "conditioning %d: %s (%s)\n", i, exg_result_string(r), last_message.c_str());
      ++failures;
    }
    exg_conditioning_destroy(cond);
    if (i % 50 == 49) {  // a level streaming another bundle in and out
      exg_bundle* extra = nullptr;
      if (exg_bundle_load_file(host.ctx, bundle_path.c_str(), &extra) != EXG_OK) ++failures;
      exg_bundle_destroy(extra);
    }
    rss[static_cast<size_t>(i)] = static_cast<float>(rss_mb());
    malloc_trim(0);
    trimmed[static_cast<size_t>(i)] = static_cast<float>(rss_mb());
    xs[static_cast<size_t>(i)] = static_cast<float>(i + 1);
    if ((i + 1) % 100 == 0) {
      const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double rate = (i + 1) / sec;
      std::fprintf(stderr, "soak: %d/%d generations, %.1f/s, %.0f s left, rss %.1f MB (trimmed %.1f MB)\n", i + 1,
                   generations, rate, (generations - i - 1) / rate, rss[static_cast<size_t>(i)],
                   trimmed[static_cast<size_t>(i)]);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  exg_bundle_destroy(bundle);
  for (Host& h : hosts) exg_context_destroy(h.ctx);

  const float at100 = trimmed[99], at_end = trimmed.back();
  auto window = [&](size_t from, bool peak) {
    std::vector<float> w(rss.begin() + static_cast<long>(from), rss.begin() + static_cast<long>(from + 100));
    std::sort(w.begin(), w.end());
    return peak ? w.back() : w[50];
  };
  const size_t last = rss.size() - 100;
  const double growth = (at_end - at100) / at100, median_growth = (window(last, false) - window(0, false)) / window(0, false);
  std::printf("bundle: %s\n", bundle_path.c_str());
  std::printf("generations: %d in %.1f s (%.1f/s), %zu splats in all, %zu over-budget refusals as expected, %d failures\n",
              generations, seconds, generations / seconds, splats_total, refused_as_expected, failures);
  std::printf("trimmed_rss_mb: after 1 %.1f, after 100 %.1f, after %d %.1f; change after the 100th %+.2f%%\n", trimmed[0],
              at100, generations, at_end, 100 * growth);
  std::printf("rss_mb: median over generations 1-100 %.1f, over the last 100 %.1f (change %+.2f%%); peaks %.1f and %.1f\n",
              window(0, false), window(last, false), 100 * median_growth, window(0, true), window(last, true));
  if (FILE* csv = std::fopen("out/bench_soak.csv", "w")) {
    std::fprintf(csv, "generation,rss_mb,trimmed_rss_mb\n");
    for (size_t i = 0; i < rss.size(); ++i) std::fprintf(csv, "%zu,%.2f,%.2f\n", i + 1, rss[i], trimmed[i]);
    std::fclose(csv);
  }
  const exg::Status st = exg::write_line_plot("out/bench_soak.png", {{rss, {200, 40, 40}, 1, xs}, {trimmed, {40, 80, 200}, 1, xs}}, 640, 360);
  std::printf("plot: out/bench_soak.png (x: generation; y: resident MB, log; red as sampled, blue after malloc_trim)%s\n", st.ok() ? "" : " not written");
  const bool flat = growth <= 0.05 && median_growth <= 0.05;
  std::printf("verdict: %s\n", flat && failures == 0 ? "no growth (within 5%), no failures" : "FAILED");
  return flat && failures == 0 ? 0 : 1;
}
