// The streaming stages stop with peptflow::Cancelled once their cancel flag is set, and
// their output is not committed (what Ctrl-C relies on; the CLI side: kill_test.cpp).
#include "peptflow/core/cancel.hpp"

#include <Eigen/Geometry>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <thread>

#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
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

TEST_CASE("Cancel stops a run inside one huge sample within a second", "[robustness][cancel]") {
  // One sample of 100,000 LoRs (the most allowed): the classic iteration may take minutes
  // on it, so the flag is polled inside the sample, not only between chunks.
  LorBatch lors;
  std::uint64_t state = 12345;
  auto uniform = [&] {  // deterministic, no library generator needed
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(state >> 11) * 0x1.0p-53;
  };
  // Every line 5 mm from the point (100, 200, 300): no line is ever beyond 1.5 x the RMS
  // distance, so the iteration drops one line per pass (pept's rule), 50,000 passes.
  for (std::size_t i = 0; i < 100000; ++i) {
    const double a = 6.283185307179586 * uniform(), b = 0.3 + 0.9 * uniform();
    const Eigen::Vector3d d(std::cos(a) * std::sin(b), std::sin(a) * std::sin(b), std::cos(b));
    const Eigen::Vector3d u =
        d.cross(Eigen::Vector3d(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5)).normalized();
    const Eigen::Vector3d p = Eigen::Vector3d(100, 200, 300) + 5.0 * u;
    const Eigen::Vector3d p1 = p - p.z() / d.z() * d, p2 = p + (600 - p.z()) / d.z() * d;
    lors.push_back({0.01 * static_cast<double>(i), p1.x(), p1.y(), 0, p2.x(), p2.y(), 600});
  }
  std::atomic<bool> flag{false};
  reconstruct::BirminghamOptions o;
  o.sample_size = lors.size();
  o.threads = 1;
  o.cancel = &flag;
  std::chrono::steady_clock::time_point set_at;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    set_at = std::chrono::steady_clock::now();
    flag = true;
  });
  bool cancelled = false;
  try {
    (void)reconstruct::birmingham(lors, o);
  } catch (const Cancelled&) {
    cancelled = true;
  }
  const auto end = std::chrono::steady_clock::now();
  stopper.join();
  REQUIRE(cancelled);  // the sample takes far longer than 300 ms
  CHECK(std::chrono::duration<double>(end - set_at).count() < 1.0);
}
