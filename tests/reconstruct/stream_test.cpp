// The streaming driver: identical to the in-memory run for every chunk size.
#include "peptflow/reconstruct/stream.hpp"

#include <catch2/catch.hpp>
#include <map>

#include "reconstruct/scene.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;

namespace {

using VectorLorReader = test::MemoryReader<LorBatch>;

/// A LocationWriter collecting rows and attributes in memory.
class VectorLocationWriter : public io::LocationWriter {
 public:
  void write(const LocationBatch& b) override {
    REQUIRE_FALSE(b.empty());
    rows.append(b);
  }
  void set_attribute(const std::string& name, const std::string& value) override {
    attributes[name] = value;
  }
  void commit() override { committed = true; }
  LocationBatch rows;
  std::map<std::string, std::string> attributes;
  bool committed = false;
};

}  // namespace

TEST_CASE("stream = in memory, for every chunk size and thread count", "[reconstruct]") {
  auto scene = test::make_scene(test::Camera{}, test::standard_circle, 20000, 20.0, 0.2, 31);
  scene.lors(4321, 2) = std::numeric_limits<double>::quiet_NaN();  // one rejected sample
  std::vector<BirminghamOptions> variants(4);
  variants[1].overlap = 120;
  variants[1].sample_size = 170;
  variants[2].time_window_ms = 7.5;
  variants[3].time_window_ms = 9.0;
  variants[3].time_overlap_ms = 4.0;
  variants[3].method = Method::robust;
  for (std::size_t v = 0; v < variants.size(); ++v) {
    BirminghamOptions o = variants[v];
    if (o.time_window_ms > 0) {  // time windows need finite times; the NaN is in x
    }
    ReconstructSummary mem_sum;
    o.threads = 1;
    const LocationBatch expected = birmingham(scene.lors, o, &mem_sum);
    REQUIRE(expected.size() > 50);
    for (std::size_t chunk : {std::size_t{1}, std::size_t{7}, std::size_t{199}, std::size_t{200},
                              std::size_t{201}, std::size_t{4096}, std::size_t{1} << 16}) {
      for (std::size_t threads : {std::size_t{1}, std::size_t{2}}) {
        if (chunk == 1 && threads == 2) continue;  // slow and adds nothing
        o.chunk_rows = chunk;
        o.threads = threads;
        VectorLorReader reader(scene.lors);
        VectorLocationWriter writer;
        const ReconstructSummary s = reconstruct_stream(reader, writer, o);
        INFO("variant " << v << " chunk " << chunk << " threads " << threads);
        CHECK(writer.rows == expected);
        CHECK(s.samples == mem_sum.samples);
        CHECK(s.locations == mem_sum.locations);
        CHECK(s.rejected == mem_sum.rejected);
        CHECK(s.lors_read == 20000);
        CHECK(s.unsampled_lors == mem_sum.unsampled_lors);
        CHECK_FALSE(writer.committed);
        CHECK(writer.attributes.at("reconstruct_locations") == std::to_string(expected.size()));
        CHECK(writer.attributes.at("reconstruct_rejected_non_finite_input") ==
              std::to_string(mem_sum.rejected_for(RejectReason::non_finite_input)));
      }
    }
    CHECK(mem_sum.rejected_for(RejectReason::non_finite_input) >= 1);
  }
}

TEST_CASE("stream: empty input, and input shorter than a sample", "[reconstruct]") {
  LorBatch empty;
  VectorLorReader r0(empty);
  VectorLocationWriter w0;
  const auto s0 = reconstruct_stream(r0, w0, {});
  CHECK(s0.samples == 0);
  CHECK(w0.rows.empty());
  const auto scene = test::make_scene(test::Camera{}, test::standard_circle, 150, 20.0, 0.2, 3);
  VectorLorReader r1(scene.lors);
  VectorLocationWriter w1;
  const auto s1 = reconstruct_stream(r1, w1, {});
  CHECK(s1.samples == 0);
  CHECK(s1.unsampled_lors == 150);
}
