// The host's own worker threads (a game engine has its job system; this is the
// sample's), exposed to the SDK through the exg_parallel hook.
#pragma once

#include <excellgen/excellgen.h>

#include <atomic>
#include <thread>
#include <vector>

namespace host {

// True on a thread that is already running a task of run_parallel: nested
// parallel loops (a volume's generation inside the loop over volumes) then run
// inline instead of oversubscribing the cores.
inline thread_local bool inside_parallel_task = false;

// Runs task(data, i) for i in [0, count) on up to `threads` threads and waits.
inline void run_parallel(unsigned threads, uint32_t count, exg_task_fn task, void* data) {
  if (inside_parallel_task) threads = 1;
  std::atomic<uint32_t> next{0};
  auto worker = [&] {
    const bool was = inside_parallel_task;
    inside_parallel_task = true;
    for (uint32_t i = next++; i < count; i = next++) task(data, i);
    inside_parallel_task = was;
  };
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < threads && t < count; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

// The exg_parallel hook the host registers with the SDK; user points at the thread count.
inline void parallel_for_hook(void* user, uint32_t count, exg_task_fn task, void* data) {
  run_parallel(*static_cast<const unsigned*>(user), count, task, data);
}

}  // namespace host
