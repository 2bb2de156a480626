// Timing for the benchmarks: the median and the best of repeated runs, in ms.
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace exg::test {

template <class F>
std::vector<double> time_runs_ms(int runs, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t;
}

template <class F>
double median_ms(int runs, F&& f) {
  const std::vector<double> t = time_runs_ms(runs, f);
  return t[t.size() / 2];
}

template <class F>
double best_ms(int runs, F&& f) {
  return time_runs_ms(runs, f).front();
}

}  // namespace exg::test
