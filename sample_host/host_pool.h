// The host's own worker threads (a game engine has its job system; this is the
// sample's), exposed to the SDK through the exg_parallel hook.
#pragma once

#include <excellgen/excellgen.h>

#include <atomic>
#include <thread>
#include <vector>

namespace host {

// Runs task(data, i) for i in [0, count) on up to `threads` threads and waits.
inline void run_parallel(unsigned threads, uint32_t count, exg_task_fn task, void* data) {
  std::atomic<uint32_t> next{0};
  auto worker = [&] {
    for (uint32_t i = next++; i < count; i = next++) task(data, i);
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads && t < count; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

}  // namespace host
