#include "peptflow/core/parallel.hpp"

#include <atomic>
#include <catch2/catch.hpp>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>

#if defined(__linux__)
#include <sched.h>
#endif

using peptflow::ThreadPool;

namespace {
// A little work per index, so that indices overlap on several threads.
std::size_t busy(std::size_t i) {
  std::size_t h = i;
  for (int k = 0; k < 200 + static_cast<int>(i % 7) * 100; ++k) h = h * 6364136223846793005u + 1;
  return h;
}
}  // namespace

TEST_CASE("parallel_map returns results in index order for every thread count",
          "[core][parallel]") {
  std::vector<std::size_t> serial(5000);
  for (std::size_t i = 0; i < serial.size(); ++i) serial[i] = busy(i);
  for (std::size_t threads : {1u, 2u, 3u, 8u}) {
    ThreadPool pool(threads);
    REQUIRE(pool.size() == threads);
    for (std::size_t grain : {1u, 7u, 64u}) {
      auto out = peptflow::parallel_map<std::size_t>(
          pool, serial.size(), [](std::size_t i, std::size_t) { return busy(i); }, nullptr, grain);
      CHECK(out == serial);
    }
  }
}

TEST_CASE("every index runs once, on a worker numbered below the pool size", "[core][parallel]") {
  ThreadPool pool(4);
  std::vector<std::atomic<int>> hits(3000);
  std::atomic<bool> bad_worker{false};
  for (int round = 0; round < 3; ++round)  // the same pool, reused
    pool.run(hits.size(), [&](std::size_t i, std::size_t w) {
      if (w >= 4) bad_worker = true;
      hits[i].fetch_add(1);
      (void)busy(i);
    });
  for (auto& h : hits) CHECK(h.load() == 3);
  CHECK_FALSE(bad_worker.load());
}

TEST_CASE("std::bad_alloc thrown on a worker thread reaches the caller", "[core][parallel]") {
  const auto caller = std::this_thread::get_id();
  ThreadPool pool(3);
  std::atomic<bool> thrown_off_caller{false};
  // Every index not on the caller's thread throws; with 3 threads and slow tasks the
  // helpers take some indices. If none did (a starved machine), the caller throws at the end.
  auto task = [&](std::size_t i, std::size_t) {
    (void)busy(i);
    if (std::this_thread::get_id() != caller) {
      thrown_off_caller = true;
      throw std::bad_alloc();
    }
    if (i == 1999) throw std::bad_alloc();
  };
  CHECK_THROWS_AS(pool.run(2000, task), std::bad_alloc);
  // The pool survives the failure and runs the next job.
  std::atomic<std::size_t> sum{0};
  pool.run(100, [&](std::size_t i, std::size_t) { sum += i; });
  CHECK(sum.load() == 4950);
}

TEST_CASE("the exception rethrown is the lowest failing index's, as in a serial run",
          "[core][parallel]") {
  for (std::size_t threads : {1u, 2u, 4u}) {
    ThreadPool pool(threads);
    std::atomic<std::size_t> after{0};
    auto task = [&](std::size_t i, std::size_t) {
      (void)busy(i);
      if (i == 300 || i == 301 || i == 900) throw std::runtime_error("index " + std::to_string(i));
      if (i > 1500) ++after;
    };
    CHECK_THROWS_WITH(pool.run(2000, task, nullptr, 5), "index 300");
    // On one thread nothing runs after the failure (with more, blocks taken before the
    // failure was seen may still run, so no count is asserted there).
    if (threads == 1) CHECK(after.load() == 0);
  }
}

TEST_CASE("a set cancellation flag stops the run with Cancelled", "[core][parallel]") {
  ThreadPool pool(2);
  std::atomic<bool> flag{false};
  std::atomic<std::size_t> ran{0};
  auto task = [&](std::size_t i, std::size_t) {
    ++ran;
    if (i == 10) flag = true;
    (void)busy(i);
  };
  CHECK_THROWS_AS(pool.run(100000, task, &flag), peptflow::Cancelled);
  CHECK(ran.load() < 100000);
  // A cleared flag: the same pool runs a whole job.
  flag = false;
  ran = 0;
  pool.run(
      50, [&](std::size_t, std::size_t) { ++ran; }, &flag);
  CHECK(ran.load() == 50);
}

TEST_CASE("parallel_for runs a one-shot job and carries errors", "[core][parallel]") {
  std::vector<int> v(100, 0);
  peptflow::parallel_for(3, v.size(),
                         [&](std::size_t i, std::size_t) { v[i] = static_cast<int>(i); });
  for (std::size_t i = 0; i < v.size(); ++i) CHECK(v[i] == static_cast<int>(i));
  CHECK_THROWS_AS(peptflow::parallel_for(2, 10,
                                         [](std::size_t i, std::size_t) {
                                           if (i == 7) throw peptflow::Error("seven");
                                         }),
                  peptflow::Error);
  CHECK(peptflow::resolve_threads(5) == 5);
  CHECK(peptflow::resolve_threads(0) >= 1);
}

#if defined(__linux__)
TEST_CASE("threads 0 means the CPUs of the affinity mask, not the machine's", "[core][parallel]") {
  // As under `taskset -c K`: this thread may run on one CPU only (the mask is per thread,
  // and sched_getaffinity(0) reads the calling thread's).
  cpu_set_t saved;
  CPU_ZERO(&saved);
  REQUIRE(sched_getaffinity(0, sizeof saved, &saved) == 0);
  const int allowed = CPU_COUNT(&saved);
  CHECK(peptflow::available_cores() == static_cast<std::size_t>(allowed));
  int first = 0;
  while (!CPU_ISSET(first, &saved)) ++first;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(first, &one);
  REQUIRE(sched_setaffinity(0, sizeof one, &one) == 0);
  const std::size_t cores = peptflow::available_cores();
  const std::size_t threads = peptflow::resolve_threads(0);
  const std::size_t pool = ThreadPool(0).size();
  REQUIRE(sched_setaffinity(0, sizeof saved, &saved) == 0);
  CHECK(cores == 1);
  CHECK(threads == 1);
  CHECK(pool == 1);
  CHECK(peptflow::resolve_threads(3) == 3);  // an explicit count is kept
}
#endif
