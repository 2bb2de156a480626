// The host's streaming thread for the interactive window: it generates the
// tile the render thread asks for (a tiled volume is only touched here once it
// is open) and hands it back; the render thread shows it and plans the next.
#pragma once

#include <excellgen/excellgen.h>

#include <condition_variable>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "generation.h"
#include "level_streams.h"

namespace host {

class StreamWorker {
 public:
  explicit StreamWorker(std::vector<LevelStream>& streams) : streams_(streams), thread_([this] { run(); }) {}
  ~StreamWorker() {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
    if (has_result_) exg_splats_destroy(result_);
  }
  bool idle() {
    std::lock_guard<std::mutex> lock(m_);
    return !has_job_ && !has_result_;
  }
  void post(size_t stream, const TileKey& key, std::vector<TileKey> keep) {
    {
      std::lock_guard<std::mutex> lock(m_);
      stream_ = stream, key_ = key, keep_ = std::move(keep), has_job_ = true;
    }
    cv_.notify_all();
  }
  // Blocks until the tile in progress (if any) is done: then the render thread
  // may use the tiled volumes itself (a brush edit), until it posts again.
  void wait_idle() {
    std::unique_lock<std::mutex> lock(m_);
    done_.wait(lock, [&] { return !has_job_; });
  }
  // The finished tile, if any: (stream, key, splats or nullptr with error, ms).
  bool take(size_t& stream, TileKey& key, exg_splats*& splats, std::string& error, double& ms) {
    std::lock_guard<std::mutex> lock(m_);
    if (!has_result_) return false;
    stream = stream_, key = key_, splats = result_, error = error_, ms = ms_;
    has_result_ = false, result_ = nullptr;
    return true;
  }

 private:
  void run() {
    std::unique_lock<std::mutex> lock(m_);
    for (;;) {
      cv_.wait(lock, [&] { return stop_ || has_job_; });
      if (stop_) return;
      const size_t s = stream_;
      const TileKey key = key_;
      const std::vector<TileKey> keep = keep_;
      lock.unlock();
      TileStream& t = *streams_[s].stream;
      t.release_far(keep);
      exg_splats* out = nullptr;
      double ms = 0;
      const exg_result r = t.generate(key, &out, ms);
      const std::string error = r == EXG_OK ? "" : std::string(exg_result_string(r)) + " (" + last_sdk_message + ")";
      lock.lock();
      result_ = out, error_ = error, ms_ = ms, has_job_ = false, has_result_ = true;
      done_.notify_all();
    }
  }
  std::vector<LevelStream>& streams_;
  std::mutex m_;
  std::condition_variable cv_, done_;
  bool stop_ = false, has_job_ = false, has_result_ = false;
  size_t stream_ = 0;
  TileKey key_{};
  std::vector<TileKey> keep_;
  exg_splats* result_ = nullptr;
  std::string error_;
  double ms_ = 0;
  std::thread thread_;  // last: it starts once the rest is constructed
};

}  // namespace host
