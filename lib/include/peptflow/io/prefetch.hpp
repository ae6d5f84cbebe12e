// peptflow/io/prefetch.hpp - read the next chunk on a background thread.
//
// A streaming stage that alternates "read a chunk, process it" leaves one core idle
// while it reads. PrefetchReader wraps any reader and reads one chunk ahead on its own
// thread, so reading and processing overlap.
//
// Thread safety: the wrapped reader is used only from the background thread while the
// PrefetchReader lives; do not touch it meanwhile. Some libraries (Debian's serial HDF5)
// must never be entered from two threads at once: pass a `library_lock` and hold the same
// mutex around every other call into that library (e.g. an HDF5 writer's write()) while
// the PrefetchReader is alive. The background thread is joined by the destructor.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>

#include "peptflow/io/reader.hpp"

namespace peptflow::io {

template <class Batch>
class PrefetchReader final : public BatchReader<Batch> {
 public:
  /// Starts reading `inner` in chunks of `chunk_rows` (>= 1). `inner` must outlive this.
  PrefetchReader(BatchReader<Batch>& inner, std::size_t chunk_rows,
                 std::mutex* library_lock = nullptr)
      : inner_(inner),
        chunk_rows_(chunk_rows ? chunk_rows : 1),
        library_lock_(library_lock),
        counters_(inner.counters()),
        worker_([this] { run(); }) {}

  ~PrefetchReader() override {
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_ = true;
    }
    cv_.notify_all();
    worker_.join();
  }
  PrefetchReader(const PrefetchReader&) = delete;
  PrefetchReader& operator=(const PrefetchReader&) = delete;

  const SourceInfo& info() const noexcept override { return inner_.info(); }

  /// As BatchReader::next; rethrows here whatever the wrapped reader threw.
  bool next(Batch& out, std::size_t max_rows) override {
    if (max_rows == 0) max_rows = 1;
    if (offset_ < current_.size()) return hand_out(out, max_rows);
    if (done_) {
      out.clear();
      return false;
    }
    std::unique_lock<std::mutex> lock(m_);
    cv_.wait(lock, [this] { return ready_ || error_; });
    if (error_) std::rethrow_exception(error_);
    // A consumed chunk's buffer (or `out`'s, whose rows are about to be replaced anyway)
    // goes back to the worker for its next read: a stream then reuses its memory instead
    // of allocating (and faulting in) fresh pages for every chunk.
    if (!spare_.storage().capacity())
      spare_ = current_.storage().capacity() ? std::move(current_) : std::move(out);
    current_ = std::move(slot_);
    slot_ = Batch();
    ready_ = false;
    offset_ = 0;
    const bool ended = ended_;
    lock.unlock();
    cv_.notify_all();
    if (current_.empty() && ended) {
      done_ = true;  // the worker has stopped: never wait for it again
      out.clear();
      return false;
    }
    return hand_out(out, max_rows);
  }

  ReadCounters counters() const override {
    std::lock_guard<std::mutex> lock(m_);
    return counters_;
  }

 private:
  bool hand_out(Batch& out, std::size_t max_rows) {
    const std::size_t n = std::min(max_rows, current_.size() - offset_);
    if (offset_ == 0 && n == current_.size()) {
      std::swap(out, current_);  // the whole chunk: no copy
      current_ = Batch();
      offset_ = 0;
    } else {
      out.clear();
      out.append(current_, offset_, n);
      offset_ += n;
    }
    return true;
  }

  void run() {
    while (true) {
      Batch batch;
      {
        std::unique_lock<std::mutex> lock(m_);
        cv_.wait(lock, [this] { return !ready_ || stop_; });
        if (stop_) return;
        // A buffer used before (its rows are stale; the reader overwrites or clears them).
        batch = std::move(spare_);
        spare_ = Batch();
      }
      bool more = false;
      std::exception_ptr error;
      try {
        if (library_lock_) {
          std::lock_guard<std::mutex> library(*library_lock_);
          more = inner_.next(batch, chunk_rows_);
        } else {
          more = inner_.next(batch, chunk_rows_);
        }
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(m_);
        if (error) {
          error_ = error;
        } else {
          slot_ = std::move(batch);
          ready_ = true;
          ended_ = !more;
          counters_ = inner_.counters();
        }
      }
      cv_.notify_all();
      if (error || !more) return;
    }
  }

  BatchReader<Batch>& inner_;
  std::size_t chunk_rows_;
  std::mutex* library_lock_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  Batch slot_;          // filled by the worker
  Batch spare_;         // a consumed chunk's buffer, for the worker's next read
  bool ready_ = false;  // slot_ holds the next chunk
  bool ended_ = false;  // the wrapped reader is exhausted
  bool stop_ = false;
  std::exception_ptr error_;
  ReadCounters counters_;
  Batch current_;  // the chunk being handed out (main thread only)
  std::size_t offset_ = 0;
  bool done_ = false;   // the end was handed out (main thread only)
  std::thread worker_;  // last: starts after every other member is ready
};

}  // namespace peptflow::io
