// Parallel work goes through a hook the host provides (no hidden threads in the
// runtime). The hook runs task(data, i) for every i in [0, count) and returns when
// all are done; the default runs them serially on the calling thread. Work must be
// split so that results do not depend on how the hook schedules the indices.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>

namespace exg {

using ParallelTaskFn = void (*)(void* task_data, uint32_t index);
using ParallelForFn = void (*)(void* user, uint32_t count, ParallelTaskFn task, void* task_data);

struct Parallel {
  ParallelForFn fn = nullptr;
  void* user = nullptr;
  uint32_t workers = 1;  // how many threads the hook may use; a hint for splitting work

  template <class F>
  void for_each(uint32_t count, F&& f) const {
    auto trampoline = [](void* data, uint32_t i) { (*static_cast<F*>(data))(i); };
    if (fn == nullptr || count <= 1) {
      for (uint32_t i = 0; i < count; ++i) f(i);
    } else {
      fn(user, count, trampoline, &f);
    }
  }

  // f(begin, end) over [0, count) in chunks of `chunk`: for elementwise work,
  // whose results cannot depend on the split.
  template <class F>
  void for_ranges(size_t count, size_t chunk, F&& f) const {
    chunk = std::max<size_t>(chunk, 1);
    const uint32_t tasks = static_cast<uint32_t>((count + chunk - 1) / chunk);
    for_each(tasks, [&](uint32_t t) {
      const size_t begin = size_t{t} * chunk;
      f(begin, std::min(count, begin + chunk));
    });
  }
};

}  // namespace exg
