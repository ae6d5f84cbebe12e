#include "peptflow/io/prefetch.hpp"

#include <catch2/catch.hpp>

#include "peptflow/core/error.hpp"

using namespace peptflow;

namespace {
/// A reader over `rows` numbered LoRs that throws InputError when asked past `fail_at`.
class CountingReader final : public io::LorReader {
 public:
  CountingReader(std::size_t rows, std::size_t fail_at) : rows_(rows), fail_at_(fail_at) {
    info_.columns = {"t", "x1", "y1", "z1", "x2", "y2", "z2"};
  }
  const io::SourceInfo& info() const noexcept override { return info_; }
  bool next(LorBatch& out, std::size_t max_rows) override {
    out.clear();
    if (pos_ >= fail_at_) throw InputError::at_line("fake.csv", pos_ + 1, "broken here");
    while (out.size() < max_rows && pos_ < rows_) {
      const double t = static_cast<double>(pos_++);
      out.push_back({t, t, 1, 0, 2, 2, 600});
    }
    ++calls_;
    return !out.empty();
  }
  io::ReadCounters counters() const override { return {{"calls", calls_}}; }

 private:
  io::SourceInfo info_;
  std::size_t rows_, fail_at_, pos_ = 0;
  std::uint64_t calls_ = 0;
};
}  // namespace

TEST_CASE("prefetching gives the same rows in the same order, for any chunk sizes",
          "[io][prefetch]") {
  for (std::size_t inner_chunk : {1u, 7u, 1000u}) {
    for (std::size_t asked : {1u, 3u, 7u, 5000u}) {
      CountingReader inner(2500, 1u << 30);
      std::size_t expected = 0;
      {
        io::PrefetchReader<LorBatch> p(inner, inner_chunk);
        LorBatch b;
        while (p.next(b, asked)) {
          REQUIRE(b.size() <= asked);
          for (std::size_t i = 0; i < b.size(); ++i)
            REQUIRE(b(i, LorBatch::t) == static_cast<double>(expected++));
        }
        CHECK_FALSE(p.next(b, asked));  // stays at the end
        CHECK(p.counters().at("calls") >= 1);
      }
      INFO("inner chunk " << inner_chunk << ", asked " << asked);
      CHECK(expected == 2500);
    }
  }
}

TEST_CASE("an error of the wrapped reader reaches the caller, in order", "[io][prefetch]") {
  CountingReader inner(100000, 300);
  io::PrefetchReader<LorBatch> p(inner, 100);
  LorBatch b;
  std::size_t rows = 0;
  CHECK_THROWS_WITH(
      [&] {
        while (p.next(b, 100)) rows += b.size();
      }(),
      Catch::Contains("fake.csv:301: broken here"));
  CHECK(rows == 300);  // every row read before the error was delivered first
}

TEST_CASE("destroying a prefetcher mid-stream stops its thread", "[io][prefetch]") {
  CountingReader inner(1u << 20, 1u << 30);
  {
    io::PrefetchReader<LorBatch> p(inner, 64);
    LorBatch b;
    REQUIRE(p.next(b, 64));
  }  // must join promptly, not read the rest
  CHECK(inner.counters().at("calls") < 10);
}
