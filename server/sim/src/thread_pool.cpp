#include "thread_pool.hpp"

#include <algorithm>
#include <chrono>
#include <thread>
#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace throng::sim {

namespace {
// A tick hands work to the pool 6-8 times within a few milliseconds. Sleeping on a
// condition variable between hand-offs costs tens of microseconds per wake-up on a VM, so
// each side spins this long first, then sleeps.
constexpr auto kSpin = std::chrono::microseconds(50);

template <typename Done>
void spin_until(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + kSpin;
  for (unsigned k = 0; !done(); ++k) {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#else
    std::this_thread::yield();
#endif
    if ((k & 63) == 63 && std::chrono::steady_clock::now() > deadline) return;
  }
}
}  // namespace

ThreadPool::ThreadPool(unsigned threads) {
  const unsigned n = std::max(1u, threads);
  workers_.reserve(n - 1);
  for (unsigned i = 1; i < n; ++i) workers_.emplace_back([this] { worker_loop(); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& w : workers_) w.join();
}

void ThreadPool::drain(const std::function<void(size_t)>& fn) {
  for (;;) {
    const size_t t = next_task_.fetch_add(1, std::memory_order_relaxed);
    if (t >= job_tasks_) break;
    // A task that throws (bad_alloc, say) must not leave run() early while workers still
    // call fn, nor terminate a worker: keep the first exception, rethrow it from run().
    try {
      fn(t);
    } catch (...) {
      std::lock_guard lock(error_mutex_);
      if (!error_) error_ = std::current_exception();
    }
    finished_.fetch_add(1, std::memory_order_acq_rel);
  }
}

void ThreadPool::worker_loop() {
  uint64_t seen = 0;
  for (;;) {
    const std::function<void(size_t)>* fn = nullptr;
    spin_until([&] { return published_.load(std::memory_order_acquire) != seen; });
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
      if (stop_) return;
      seen = generation_;
      // A worker that wakes after the caller finished the job alone finds no job: skip.
      fn = job_;
      if (fn == nullptr) continue;
      busy_workers_.fetch_add(1, std::memory_order_relaxed);
    }
    drain(*fn);
    {
      std::lock_guard lock(mutex_);
      busy_workers_.fetch_sub(1, std::memory_order_release);
    }
    done_.notify_one();
  }
}

void ThreadPool::run(size_t tasks, const std::function<void(size_t)>& fn) {
  if (tasks == 0) return;
  if (workers_.empty() || tasks == 1) {
    for (size_t t = 0; t < tasks; ++t) fn(t);
    return;
  }
  {
    std::lock_guard lock(mutex_);
    job_ = &fn;
    job_tasks_ = tasks;
    next_task_.store(0, std::memory_order_relaxed);
    finished_.store(0, std::memory_order_relaxed);
    ++generation_;
    published_.store(generation_, std::memory_order_release);
  }
  wake_.notify_all();
  drain(fn);
  // Wait until every task has finished and no worker still holds a reference to fn.
  const auto all_done = [&] {
    return finished_.load(std::memory_order_acquire) == tasks &&
           busy_workers_.load(std::memory_order_acquire) == 0;
  };
  spin_until(all_done);
  std::unique_lock lock(mutex_);
  done_.wait(lock, all_done);
  job_ = nullptr;
  std::exception_ptr error;
  {
    std::lock_guard elock(error_mutex_);
    std::swap(error, error_);
  }
  if (error) std::rethrow_exception(error);
}

void ThreadPool::parallel_for(size_t n, const std::function<void(size_t, size_t)>& fn,
                              size_t min_chunk) {
  if (n == 0) return;
  const size_t max_chunks = size_t{size()} * 4;
  const size_t chunks = std::clamp<size_t>(n / std::max<size_t>(min_chunk, 1), 1, max_chunks);
  const size_t per = (n + chunks - 1) / chunks;
  run(chunks, [&](size_t c) {
    const size_t b = c * per;
    const size_t e = std::min(n, b + per);
    if (b < e) fn(b, e);
  });
}

}  // namespace throng::sim
