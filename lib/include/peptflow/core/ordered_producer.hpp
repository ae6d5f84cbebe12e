// peptflow/core/ordered_producer.hpp - worker threads that make items ahead of one consumer.
//
// The streaming companion of ThreadPool (parallel.hpp): where ThreadPool::run processes a
// whole index range and returns, an OrderedProducer<Slot> keeps `threads` workers making
// items 0, 1, ... below `end` while a consumer takes them one by one, in index order.
// Generation and consumption overlap; the simulator's threaded mode uses it.
//
// Guarantees:
// - Ordered results: acquire(i) returns item i; the consumer sees items in index order
//   whatever worker made them, so the output is the same for every thread count as long as
//   an item depends only on its index.
// - Bounded memory: at most `window` items are made ahead of the consumer (items acquired
//   and not yet released count); the slots are reused, so their buffers are too.
// - Errors: an exception thrown while making item i (any type, std::bad_alloc included) is
//   caught on the worker and rethrown by acquire(i); so is one thrown by the per-worker
//   setup (make_worker), at the next acquire. Nothing reaches std::terminate.
// - Cancellation: the destructor stops the workers (each finishes the item it is making)
//   and joins them; items made and not acquired are discarded.
// - One consumer thread calls acquire/release, in order: acquire(i), release(i), acquire(i+1)...
// - The consumer may make items itself (claim_next): an item it claimed is never made by a
//   worker, and it releases it in order like the others (without acquiring it).
#pragma once

#include <algorithm>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace peptflow {

/// Items made ahead of an in-order consumer by worker threads; see the file comment.
template <class Slot>
class OrderedProducer {
 public:
  /// Makes item `index` into `slot` (a reused slot: clear what it holds first).
  using Generate = std::function<void(std::uint64_t index, Slot& slot)>;
  /// Called once on each worker thread, before its first item: the worker's own generator
  /// (per-worker state lives in what it captures, so it needs no lock).
  using MakeWorker = std::function<Generate()>;

  /// Starts `threads` workers (at least 1) making items [0, end), at most `window` (at
  /// least 1) ahead of the consumer.
  OrderedProducer(std::size_t threads, std::size_t window, std::uint64_t end,
                  MakeWorker make_worker)
      : end_(end),
        window_(std::max<std::size_t>(1, window)),
        make_worker_(std::move(make_worker)),
        slots_(window_),
        slot_index_(window_, 0),
        slot_done_(window_, 0),
        slot_error_(window_) {
    const std::size_t n = std::max<std::size_t>(1, threads);
    threads_.reserve(n);
    try {
      for (std::size_t w = 0; w < n; ++w) threads_.emplace_back([this] { work(); });
    } catch (...) {
      stop();
      throw;
    }
  }
  ~OrderedProducer() { stop(); }
  OrderedProducer(const OrderedProducer&) = delete;
  OrderedProducer& operator=(const OrderedProducer&) = delete;

  /// Item `index` (< end), the next one not yet released: waits for it and rethrows the
  /// exception its worker met. Valid until release(index).
  const Slot& acquire(std::uint64_t index) {
    const std::size_t k = static_cast<std::size_t>(index % window_);
    std::unique_lock<std::mutex> lock(mutex_);
    waiting_for_ = index;  // workers wake the consumer only for this item
    ready_.wait(lock, [&] { return (slot_done_[k] && slot_index_[k] == index) || setup_error_; });
    if (slot_done_[k] && slot_index_[k] == index) {
      if (slot_error_[k]) std::rethrow_exception(slot_error_[k]);
      return slots_[k].slot;
    }
    std::rethrow_exception(setup_error_);
  }

  /// For a consumer that also makes items itself: claims the next item no worker has
  /// claimed yet if it is below `limit` (and the end, and within the window), sets `index`
  /// to it and returns true. The consumer makes that item itself (no slot is used) and
  /// calls release(index) for it in order, as for any other item.
  bool claim_next(std::uint64_t limit, std::uint64_t& index) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (claim_ >= end_ || claim_ >= limit || claim_ >= released_ + window_) return false;
    index = claim_++;
    return true;
  }

  /// Whether a worker has made item `index` (acquire(index) would not wait for it).
  bool made(std::uint64_t index) {
    const std::size_t k = static_cast<std::size_t>(index % window_);
    std::lock_guard<std::mutex> lock(mutex_);
    return slot_done_[k] && slot_index_[k] == index;
  }

  /// Item `index` has been used; its slot goes back to the workers.
  void release(std::uint64_t index) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      slot_done_[static_cast<std::size_t>(index % window_)] = 0;
      released_ = index + 1;
    }
    work_.notify_one();
  }

 private:
  void stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    work_.notify_all();
    for (auto& t : threads_) t.join();
  }

  void work() {
    Generate generate;
    try {
      generate = make_worker_();
    } catch (...) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!setup_error_) setup_error_ = std::current_exception();
      }
      ready_.notify_all();
      return;
    }
    for (;;) {
      std::uint64_t index = 0;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        work_.wait(lock, [&] { return stop_ || (claim_ < end_ && claim_ < released_ + window_); });
        if (stop_) return;
        index = claim_++;
      }
      const std::size_t k = static_cast<std::size_t>(index % window_);
      std::exception_ptr error;
      try {
        generate(index, slots_[k].slot);
      } catch (...) {
        error = std::current_exception();  // std::bad_alloc too: handed to the consumer
      }
      bool wanted = false;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        slot_index_[k] = index;
        slot_done_[k] = 1;
        slot_error_[k] = error;
        wanted = index == waiting_for_;
      }
      // Only the consumer waits on ready_, and only for item waiting_for_: waking it for
      // a later item would cost it (and the core it preempts) a switch for nothing.
      if (wanted) ready_.notify_one();
    }
  }

  /// A slot on cache lines of its own: workers fill neighbouring slots at the same time,
  /// and a slot's own members (a vector's end pointer, a counter) may change with every
  /// value written; sharing a line would bounce it between the cores on every write.
  struct alignas(128) PaddedSlot {
    Slot slot;
  };

  std::uint64_t end_;
  std::size_t window_;
  MakeWorker make_worker_;
  std::vector<PaddedSlot> slots_;
  std::vector<std::uint64_t> slot_index_;  // the item a slot holds, once done
  std::vector<char> slot_done_;
  std::vector<std::exception_ptr> slot_error_;
  std::exception_ptr setup_error_;
  std::mutex mutex_;
  std::condition_variable work_, ready_;
  std::uint64_t claim_ = 0, released_ = 0;
  std::uint64_t waiting_for_ = 0;  // the item the consumer acquires (or acquired) last
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace peptflow
