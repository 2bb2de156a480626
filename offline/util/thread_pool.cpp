#include "util/thread_pool.h"

#include <chrono>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace exg {
namespace {

void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#else
  std::this_thread::yield();
#endif
}

// Spins until done() or about 100 us have passed; true when done.
template <class Done>
bool spin_until(Done&& done) {
  const auto limit = std::chrono::steady_clock::now() + std::chrono::microseconds(100);
  for (int i = 0;; ++i) {
    if (done()) return true;
    cpu_relax();
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > limit) return done();
  }
}

}  // namespace

ThreadPool::ThreadPool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::thread::hardware_concurrency());
  if (threads <= 0) threads = 1;
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

Parallel ThreadPool::parallel() {
  Parallel p;
  p.user = this;
  p.workers = static_cast<uint32_t>(threads());
  p.fn = [](void* user, uint32_t count, ParallelTaskFn task, void* data) {
    static_cast<ThreadPool*>(user)->run(count, task, data);
  };
  return p;
}

void ThreadPool::drain(ParallelTaskFn task, void* data, uint32_t count) {
  for (;;) {
    const uint32_t i = next_.fetch_add(1, std::memory_order_relaxed);
    if (i >= count) break;
    task(data, i);
    finished_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void ThreadPool::run(uint32_t count, ParallelTaskFn task, void* data) {
  if (count == 0) return;
  if (workers_.empty() || count == 1) {
    for (uint32_t i = 0; i < count; ++i) task(data, i);
    return;
  }
  std::lock_guard<std::mutex> job(run_mutex_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    task_ = task;
    data_ = data;
    count_ = count;
    next_.store(0);
    finished_.store(0);
    ++generation_;
  }
  wake_.notify_all();
  drain(task, data, count);
  // Wait for the stragglers, then for every worker to leave the job.
  spin_until([&] { return finished_.load() == count && active_.load() == 0; });
  std::unique_lock<std::mutex> lock(mutex_);
  done_.wait(lock, [&] { return finished_.load() == count_ && active_ == 0; });
  task_ = nullptr;
}

void ThreadPool::worker_loop() {
  uint64_t seen = 0;
  ParallelTaskFn task = nullptr;
  void* data = nullptr;
  uint32_t count = 0;
  for (;;) {
    spin_until([&] { return stop_.load() || generation_.load() != seen; });
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      // A job that already completed (this worker woke late) is skipped; while
      // active_ > 0 the job cannot complete, so the copies below stay valid.
      if (task_ == nullptr) continue;
      task = task_;
      data = data_;
      count = count_;
      ++active_;
    }
    drain(task, data, count);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      --active_;
    }
    done_.notify_all();
  }
}

}  // namespace exg
