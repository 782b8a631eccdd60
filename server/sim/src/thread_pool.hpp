#pragma once
// A small fixed pool, created once with the world and reused by every phase of every tick.
// run(tasks, fn) calls fn(task) for task in [0, tasks) across the workers and the calling
// thread, and returns when all are done. Which thread runs which task is not fixed, so
// callers make each task write only its own outputs: results never depend on scheduling.
// An exception thrown by a task is rethrown by run() once every task has finished.

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace throng::sim {

class ThreadPool {
public:
  explicit ThreadPool(unsigned threads);  // total threads including the caller; >= 1
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  [[nodiscard]] unsigned size() const { return static_cast<unsigned>(workers_.size()) + 1; }

  void run(size_t tasks, const std::function<void(size_t)>& fn);

  // Splits [0, n) into about size() * 4 contiguous ranges and calls fn(begin, end).
  void parallel_for(size_t n, const std::function<void(size_t, size_t)>& fn,
                    size_t min_chunk = 256);

private:
  void worker_loop();
  void drain(const std::function<void(size_t)>& fn);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(size_t)>* job_ = nullptr;
  size_t job_tasks_ = 0;
  std::atomic<size_t> next_task_{0};
  std::atomic<size_t> finished_{0};
  uint64_t generation_ = 0;                // guarded by mutex_
  std::atomic<uint64_t> published_{0};     // generation_, readable without the lock
  std::atomic<unsigned> busy_workers_{0};  // written under mutex_, read by spinners
  bool stop_ = false;
  std::mutex error_mutex_;
  std::exception_ptr error_;  // first exception a task threw in the current run()
};

}  // namespace throng::sim
