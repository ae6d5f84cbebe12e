// The streaming stages stop with peptflow::Cancelled once their cancel flag is set, and
// their output is not committed (what Ctrl-C relies on; the CLI side: kill_test.cpp).
#include "peptflow/core/cancel.hpp"

#include <atomic>
#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/multi.hpp"
#include "peptflow/reconstruct/stream.hpp"
#include "test_util.hpp"

using namespace peptflow;

namespace {

/// LoRs through the point (100, 200, 300) mm: any sample gives a location.
LorBatch lines_through_a_point(std::size_t n) {
  LorBatch b;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.01 * static_cast<double>(i), c = std::cos(a), s = std::sin(a);
    b.push_back({0.1 * static_cast<double>(i), 100 - 300 * c, 200 - 300 * s, 0, 100 + 300 * c,
                 200 + 300 * s, 600});
  }
  return b;
}

}  // namespace

TEST_CASE("reconstruct_stream and multi_tracer_stream throw Cancelled once the flag is set",
          "[robustness][cancel]") {
  const auto dir = test::fresh_dir("cancel");
  const LorBatch lors = lines_through_a_point(20000);
  std::atomic<bool> flag{true};
  SECTION("birmingham") {
    test::MemoryReader<LorBatch> reader(lors);
    auto writer = io::create_location_writer(dir / "loc.csv");
    reconstruct::BirminghamOptions o;
    o.chunk_rows = 1000;
    o.cancel = &flag;
    CHECK_THROWS_AS(reconstruct::reconstruct_stream(reader, *writer, o), Cancelled);
    writer.reset();  // not committed: nothing appears
    CHECK(!std::filesystem::exists(dir / "loc.csv"));
    // Without the flag set the same call runs to the end.
    flag = false;
    test::MemoryReader<LorBatch> again(lors);
    auto w2 = io::create_location_writer(dir / "loc.csv");
    const auto s = reconstruct::reconstruct_stream(again, *w2, o);
    CHECK(s.lors_read == lors.size());
  }
  SECTION("multi") {
    test::MemoryReader<LorBatch> reader(lors);
    auto writer = io::create_location_writer(dir / "multi.csv");
    reconstruct::MultiOptions o;
    o.chunk_rows = 1000;
    o.cancel = &flag;
    CHECK_THROWS_AS(reconstruct::multi_tracer_stream(reader, *writer, o), Cancelled);
  }
  CHECK(std::string(Cancelled().what()) == "interrupted");
}
