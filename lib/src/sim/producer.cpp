// The simulator's threaded mode: slices generated ahead of the consumer (producer.hpp).
#include "producer.hpp"

#include <algorithm>

namespace peptflow::sim::detail {

void generate_slice(Generator& g, const Model& model, std::uint64_t seed, std::uint64_t s,
                    SliceRows& out) {
  out.core.clear();
  out.origin.clear();
  out.tried.clear();
  out.true_lors = out.scattered_lors = out.random_lors = 0;
  g.begin_slice(seed, s);
  out.slice_start = static_cast<double>(s) * model.slice_ms;
  const double end = static_cast<double>(s + 1) * model.slice_ms;
  const double inv_rate = 1.0 / model.candidate_rate;
  double time = out.slice_start;
  Row row;
  std::uint32_t tried = 0;
  for (;;) {
    time += g.rng.exponential() * inv_rate;
    if (time >= end) break;
    ++tried;
    if (!g.candidate(time, row)) continue;
    out.core.insert(out.core.end(), row.v, row.v + 7);
    out.origin.push_back(row.origin);
    out.tried.push_back(tried);
    if (row.origin > 0.0)
      ++out.true_lors;
    else if (row.origin < 0.0)
      ++out.scattered_lors;
    else
      ++out.random_lors;
  }
  out.candidates = tried;
}

SliceProducer::SliceProducer(const Model& model, const std::vector<Motor>& motors,
                             std::uint64_t seed, unsigned threads, std::uint64_t end_slice)
    : model_(model),
      motors_(motors),
      seed_(seed),
      end_(end_slice),
      // A few slices a worker: enough to ride out scheduling jitter, few enough that a
      // count limit wastes little work (the slices made beyond it).
      window_(4 * static_cast<std::size_t>(std::max(1u, threads))),
      slots_(window_),
      slot_slice_(window_, 0),
      slot_done_(window_, 0),
      slot_error_(window_) {
  threads_.reserve(threads);
  try {
    for (unsigned w = 0; w < threads; ++w) threads_.emplace_back([this, w] { work(w); });
  } catch (...) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    work_.notify_all();
    for (auto& t : threads_) t.join();
    throw;
  }
}

SliceProducer::~SliceProducer() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  work_.notify_all();
  for (auto& t : threads_) t.join();
}

void SliceProducer::work(std::size_t /*worker*/) {
  Generator gen(model_, motors_);
  for (;;) {
    std::uint64_t s = 0;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      work_.wait(lock, [&] { return stop_ || (claim_ < end_ && claim_ < released_ + window_); });
      if (stop_) return;
      s = claim_++;
    }
    const std::size_t k = static_cast<std::size_t>(s % window_);
    std::exception_ptr error;
    try {
      generate_slice(gen, model_, seed_, s, slots_[k]);
    } catch (...) {
      error = std::current_exception();  // std::bad_alloc: handed to the consumer
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      slot_slice_[k] = s;
      slot_done_[k] = 1;
      slot_error_[k] = error;
    }
    ready_.notify_one();  // the consumer is the only thread waiting on ready_
  }
}

const SliceRows& SliceProducer::acquire(std::uint64_t s) {
  const std::size_t k = static_cast<std::size_t>(s % window_);
  std::unique_lock<std::mutex> lock(mutex_);
  ready_.wait(lock, [&] { return slot_done_[k] && slot_slice_[k] == s; });
  if (slot_error_[k]) std::rethrow_exception(slot_error_[k]);
  return slots_[k];
}

void SliceProducer::release(std::uint64_t s) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    slot_done_[static_cast<std::size_t>(s % window_)] = 0;
    released_ = s + 1;
  }
  work_.notify_one();
}

}  // namespace peptflow::sim::detail
