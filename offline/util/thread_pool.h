// The tools' default implementation of the runtime's parallel_for hook: a fixed
// pool of workers that share the indices of one call through an atomic counter.
// Workers and the caller spin briefly (about 100 us) before sleeping: training
// runs hundreds of short parallel steps an iteration, and waking a sleeping
// thread costs tens of microseconds each time.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "core/parallel.h"

namespace exg {

class ThreadPool {
 public:
  // threads <= 0 picks std::thread::hardware_concurrency().
  explicit ThreadPool(int threads = 0);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // The hook for runtime calls; valid while the pool lives.
  Parallel parallel();
  void run(uint32_t count, ParallelTaskFn task, void* data);

 private:
  void worker_loop();
  void drain(ParallelTaskFn task, void* data, uint32_t count);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  std::atomic<uint64_t> generation_{0};  // written under mutex_, read by spinners
  std::atomic<bool> stop_{false};
  // Current job.
  ParallelTaskFn task_ = nullptr;
  void* data_ = nullptr;
  uint32_t count_ = 0;
  std::atomic<uint32_t> next_{0};
  std::atomic<uint32_t> finished_{0};
  std::atomic<int> active_{0};  // written under mutex_, read by the spinning caller
  std::mutex run_mutex_;  // one job at a time
};

}  // namespace exg
