#include "peptflow/core/ordered_producer.hpp"

#include <atomic>
#include <catch2/catch.hpp>
#include <cstdint>
#include <new>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

using peptflow::OrderedProducer;

namespace {
struct Item {
  std::uint64_t index = 0;
  std::vector<std::uint64_t> values;
};

// Item i: its index and i + 1 values that depend only on i, made with a little work so
// that several workers are busy at once.
void make_item(std::uint64_t i, Item& out) {
  out.index = i;
  out.values.clear();
  std::uint64_t h = i * 0x9E3779B97F4A7C15ull + 1;
  for (std::uint64_t k = 0; k <= i % 64; ++k) {
    for (int r = 0; r < 200; ++r) h ^= (h << 13) ^ (h >> 7);
    out.values.push_back(h);
  }
}

OrderedProducer<Item>::MakeWorker plain() {
  return [] { return OrderedProducer<Item>::Generate(make_item); };
}
}  // namespace

TEST_CASE("ordered producer hands items out in index order for every thread count") {
  constexpr std::uint64_t n = 500;
  std::vector<Item> serial(n);
  for (std::uint64_t i = 0; i < n; ++i) make_item(i, serial[i]);
  for (std::size_t threads : {1u, 2u, 3u, 8u}) {
    OrderedProducer<Item> producer(threads, 2 * threads, n, plain());
    for (std::uint64_t i = 0; i < n; ++i) {
      const Item& item = producer.acquire(i);
      REQUIRE(item.index == i);
      REQUIRE(item.values == serial[i].values);
      producer.release(i);
    }
  }
}

TEST_CASE("ordered producer: a consumer that makes items itself gets them all in order") {
  // The simulator's caller: it makes the next unclaimed item itself when it is the one it
  // needs, or when the one it needs is not made yet; workers never make an item the
  // consumer claimed, and every item is made exactly once.
  constexpr std::uint64_t n = 400;
  std::vector<Item> serial(n);
  for (std::uint64_t i = 0; i < n; ++i) make_item(i, serial[i]);
  for (std::size_t threads : {1u, 2u, 3u}) {
    std::vector<std::atomic<int>> by_workers(n);
    std::atomic<bool> go{false};  // the workers start once the consumer has claimed item 0
    OrderedProducer<Item> producer(threads, 4, n, [&] {
      while (!go.load()) std::this_thread::yield();
      return OrderedProducer<Item>::Generate([&](std::uint64_t i, Item& out) {
        ++by_workers[i];
        make_item(i, out);
      });
    });
    std::vector<char> by_consumer(n, 0);
    Item own;
    bool own_full = false;
    for (std::uint64_t i = 0; i < n; ++i) {
      std::uint64_t j = 0;
      const bool claimed = !own_full && (producer.claim_next(i + 1, j) ||
                                         (!producer.made(i) && producer.claim_next(UINT64_MAX, j)));
      go = true;  // before any REQUIRE: a failure must not leave the workers waiting
      if (claimed) {
        REQUIRE(j >= i);
        REQUIRE(j < i + 4);  // within the window
        make_item(j, own);
        by_consumer[j] = 1;
        own_full = true;
      }
      const Item& item = own_full && own.index == i ? own : producer.acquire(i);
      REQUIRE(item.index == i);
      REQUIRE(item.values == serial[i].values);
      producer.release(i);
      if (own_full && own.index == i) own_full = false;
    }
    REQUIRE(by_consumer[0] == 1);
    for (std::uint64_t i = 0; i < n; ++i) REQUIRE(by_workers[i].load() + by_consumer[i] == 1);
  }
}

TEST_CASE("ordered producer never runs more than window items ahead of the consumer") {
  std::atomic<std::uint64_t> highest{0};
  OrderedProducer<Item> producer(4, 3, 100, [&] {
    return OrderedProducer<Item>::Generate([&](std::uint64_t i, Item& out) {
      std::uint64_t seen = highest.load();
      while (i > seen && !highest.compare_exchange_weak(seen, i)) {
      }
      make_item(i, out);
    });
  });
  for (std::uint64_t i = 0; i < 100; ++i) {
    REQUIRE(producer.acquire(i).index == i);
    // Items up to i + window - 1 may be claimed while i is held (slots i .. i + 2).
    REQUIRE(highest.load() <= i + 2);
    producer.release(i);
  }
}

TEST_CASE("ordered producer carries a worker's exceptions to acquire") {
  // Item 5 throws std::bad_alloc and item 9 std::runtime_error: both reach the consumer
  // as exceptions at acquire (a std::terminate would end the test process), the items
  // before them arrive intact and in order.
  auto failing = [] {
    return OrderedProducer<Item>::Generate([](std::uint64_t i, Item& out) {
      if (i == 5) throw std::bad_alloc();
      if (i == 9) throw std::runtime_error("item 9 failed");
      make_item(i, out);
    });
  };
  for (std::size_t threads : {1u, 4u}) {
    OrderedProducer<Item> producer(threads, 4, 20, failing);
    for (std::uint64_t i = 0; i < 5; ++i) {
      REQUIRE(producer.acquire(i).index == i);
      producer.release(i);
    }
    CHECK_THROWS_AS(producer.acquire(5), std::bad_alloc);
    producer.release(5);
    for (std::uint64_t i = 6; i < 9; ++i) {
      REQUIRE(producer.acquire(i).index == i);
      producer.release(i);
    }
    CHECK_THROWS_WITH(producer.acquire(9), "item 9 failed");
    producer.release(9);
    REQUIRE(producer.acquire(10).index == 10);
    // The destructor stops the workers with items 11.. not yet acquired.
  }
}

TEST_CASE("ordered producer carries a failing worker setup to acquire") {
  OrderedProducer<Item> producer(
      2, 4, 10, []() -> OrderedProducer<Item>::Generate { throw std::bad_alloc(); });
  CHECK_THROWS_AS(producer.acquire(0), std::bad_alloc);
}

TEST_CASE("ordered producer stops its workers when destroyed before the end") {
  for (int run = 0; run < 20; ++run) {
    OrderedProducer<Item> producer(3, 6, 1000000, plain());
    REQUIRE(producer.acquire(0).index == 0);
  }
}
