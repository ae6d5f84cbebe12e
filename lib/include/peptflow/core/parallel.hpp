// peptflow/core/parallel.hpp - the parallel-execution helper for index ranges (ThreadPool).
// Its streaming companion, OrderedProducer (ordered_producer.hpp), feeds an in-order consumer.
//
// A ThreadPool is owned and sized by its caller (no global pool): a stage that runs many
// parallel steps (a reconstruction over chunks, the simulator's rounds) keeps one pool and
// pays for starting threads once. ThreadPool::run(count, task) calls task(index, worker)
// for every index in [0, count) on the pool's threads, the calling thread included (it is
// worker 0), and returns when all are done.
//
// Guarantees:
// - Ordered results: indices are handed out in increasing order; parallel_map writes the
//   result of index i to slot i, so the output never depends on the thread count or on
//   the order in which tasks finish.
// - Errors: an exception thrown by a task (any type, std::bad_alloc included) is caught on
//   the worker and rethrown to the caller of run() once every worker has stopped; it never
//   reaches std::terminate. After a failure no index above the failing one is started;
//   every index below it was already started and finishes, so the exception rethrown is the
//   one of the lowest failing index: the one a serial run would have thrown.
// - Cancellation: with a CancelFlag, the flag is polled before each block of indices; once
//   it is set no new block starts and run() throws peptflow::Cancelled.
// - A pool is used by one caller at a time (run() is not re-entrant and not thread-safe).
//   With one thread no thread is started: tasks run on the caller.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>
#include <vector>

#include "peptflow/core/cancel.hpp"

namespace peptflow {

/// The CPUs this process may run on (at least 1): the count of its CPU affinity mask on
/// Linux, so that a run under `taskset -c 0` or in a container limited by cpusets counts
/// one, not every CPU of the machine (std::thread::hardware_concurrency() counts all of
/// them); elsewhere, or if the mask cannot be read, hardware_concurrency().
std::size_t available_cores() noexcept;

/// The threads a stage uses for an option value: `requested`, or available_cores() when
/// `requested` is 0.
inline std::size_t resolve_threads(std::size_t requested) {
  return requested ? requested : available_cores();
}

/// A fixed set of worker threads that runs index ranges; see the file comment.
class ThreadPool {
 public:
  /// The task: (index in [0, count), worker in [0, size())). A worker runs one task at a
  /// time, so per-worker scratch space indexed by `worker` needs no lock.
  using Task = std::function<void(std::size_t index, std::size_t worker)>;

  /// A pool of `threads` workers in all, the caller counted (threads - 1 are started);
  /// 0: available_cores().
  explicit ThreadPool(std::size_t threads = 0) : size_(resolve_threads(threads)) {
    errors_.resize(size_);
    error_index_.resize(size_);
    workers_.reserve(size_ - 1);
    try {
      for (std::size_t w = 1; w < size_; ++w) workers_.emplace_back([this, w] { loop(w); });
    } catch (...) {
      stop_workers();
      throw;
    }
  }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;
  ~ThreadPool() { stop_workers(); }

  /// Workers in all (the caller counted).
  std::size_t size() const noexcept { return size_; }

  /// Calls task(i, worker) for every i in [0, count), handing out blocks of `grain`
  /// consecutive indices; rethrows a task's exception, throws Cancelled if `cancel` is set.
  void run(std::size_t count, const Task& task, CancelFlag cancel = nullptr,
           std::size_t grain = 1) {
    if (count == 0) return;
    task_ = &task;
    cancel_ = cancel;
    count_ = count;
    grain_ = std::max<std::size_t>(1, grain);
    next_.store(0, std::memory_order_relaxed);
    failed_.store(kNone, std::memory_order_relaxed);
    cancelled_.store(false, std::memory_order_relaxed);
    std::fill(errors_.begin(), errors_.end(), nullptr);
    // Start only as many workers as there are blocks beyond the caller's.
    const std::size_t blocks = (count + grain_ - 1) / grain_;
    const std::size_t helpers = std::min(size_, blocks) - 1;
    if (helpers > 0) {
      std::lock_guard<std::mutex> lock(mutex_);
      active_ = helpers;
      helpers_ = helpers;
      ++generation_;
      wake_.notify_all();
    }
    work(0);
    if (helpers > 0) {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [this] { return active_ == 0; });
    }
    task_ = nullptr;
    const std::size_t failed = failed_.load(std::memory_order_relaxed);
    if (failed != kNone) {
      for (std::size_t w = 0; w < size_; ++w)
        if (errors_[w] && error_index_[w] == failed) std::rethrow_exception(errors_[w]);
    }
    if (cancelled_.load(std::memory_order_relaxed)) throw Cancelled();
  }

 private:
  static constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();

  void loop(std::size_t w) {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (w > helpers_) continue;  // not needed for this run
      }
      work(w);
      std::lock_guard<std::mutex> lock(mutex_);
      if (--active_ == 0) done_.notify_one();
    }
  }

  /// Takes blocks until none is left, a task failed below them, or the run is cancelled.
  void work(std::size_t w) noexcept {
    for (;;) {
      if (cancel_ && cancel_->load(std::memory_order_relaxed)) {
        cancelled_.store(true, std::memory_order_relaxed);
        return;
      }
      const std::size_t begin = next_.fetch_add(grain_, std::memory_order_relaxed);
      if (begin >= count_) return;
      const std::size_t end = std::min(count_, begin + grain_);
      for (std::size_t i = begin; i < end; ++i) {
        if (i > failed_.load(std::memory_order_relaxed)) return;
        try {
          (*task_)(i, w);
        } catch (...) {
          // std::current_exception refers to the thrown object (no copy, no allocation in
          // libstdc++), so even std::bad_alloc is carried.
          errors_[w] = std::current_exception();
          error_index_[w] = i;
          std::size_t f = failed_.load(std::memory_order_relaxed);
          while (i < f && !failed_.compare_exchange_weak(f, i, std::memory_order_relaxed)) {
          }
          return;
        }
      }
    }
  }

  void stop_workers() noexcept {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      wake_.notify_all();
    }
    for (auto& t : workers_) t.join();
    workers_.clear();
  }

  std::size_t size_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::uint64_t generation_ = 0;
  std::size_t active_ = 0, helpers_ = 0;
  bool stop_ = false;
  // The current run (written by the caller before workers are woken, under mutex_).
  const Task* task_ = nullptr;
  CancelFlag cancel_ = nullptr;
  std::size_t count_ = 0, grain_ = 1;
  std::atomic<std::size_t> next_{0};
  std::atomic<std::size_t> failed_{kNone};
  std::atomic<bool> cancelled_{false};
  std::vector<std::exception_ptr> errors_;  // one slot a worker: no allocation on failure
  std::vector<std::size_t> error_index_;
};

/// Runs f(i, worker) for i in [0, count) on `pool` and returns the results in index order
/// (result i is f(i, ...) whatever the thread count). T must be default-constructible.
template <class T, class F>
std::vector<T> parallel_map(ThreadPool& pool, std::size_t count, F&& f, CancelFlag cancel = nullptr,
                            std::size_t grain = 1) {
  std::vector<T> out(count);
  pool.run(
      count, [&](std::size_t i, std::size_t w) { out[i] = f(i, w); }, cancel, grain);
  return out;
}

/// One-shot form: a pool of `threads` (0: hardware) for a single run.
inline void parallel_for(std::size_t threads, std::size_t count, const ThreadPool::Task& task,
                         CancelFlag cancel = nullptr, std::size_t grain = 1) {
  ThreadPool pool(std::min(resolve_threads(threads), std::max<std::size_t>(1, count)));
  pool.run(count, task, cancel, grain);
}

}  // namespace peptflow
