// GATE coincidences: the bundled real GATE output of the ADAC Forte model (a static source at
// the origin), and small files in the full column order.
#include "peptflow/io/gate.hpp"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {

fs::path sample() { return test::data_dir() / "gate-forte" / "test_Coincidences.dat"; }

fs::path write(const std::string& name, const std::string& text) {
  const fs::path path = test::fresh_dir("gate_" + name) / name;
  test::write_file(path, text);
  return path;
}

/// One single in GATE's full column order (cylindricalPET: six volume-id levels).
std::string single(int event, double t_s, double x, double y, double z) {
  return fmt::format(" 0 {} 0 0.0 0.0 0.0 {:.23e} 5.11e-01 {} {} {} 0 1 2 0 7 0 0 0 0 0 0.0 0.0",
                     event, t_s, x, y, z);
}

}  // namespace

TEST_CASE("the bundled GATE Forte file reads as 1,179 LoRs in ms", "[io][gate]") {
  CHECK(io::detect_format(sample()) == io::Format::gate);
  const LorBatch lors = io::read_all_lors({sample()});
  REQUIRE(lors.size() == 1179);
  // First row: t1 = 1.8236...e-06 s; endpoints as written (identity axes by default).
  CHECK(lors(0, LorBatch::t) == Approx(1.82364756141548813e-3).epsilon(1e-12));
  CHECK(lors(0, LorBatch::x1) == -250.3);
  CHECK(lors(0, LorBatch::z2) == -148.2);
  // tof_dt = t2 - t1 in ms: the second single of row 1 is at 1.82686984519...e-06 s.
  REQUIRE(lors.find_extra("tof_dt") != nullptr);
  CHECK(lors.extras().size() == 1);
  CHECK(lors.find_extra("tof_dt")->values[0] ==
        Approx((1.82686984519363619e-6 - 1.82364756141548813e-6) * 1e3).epsilon(1e-9));
  // Within the model's 15 ns coincidence window (1.5e-5 ms; the file's largest is 14.95 ns):
  // ns, never the rows' ms time scale.
  for (const double dt : lors.find_extra("tof_dt")->values) CHECK(std::abs(dt) < 1.5e-5);
  // 10 ms of simulated time.
  CHECK(lors(lors.size() - 1, LorBatch::t) < 10.0);
  CHECK(lors(lors.size() - 1, LorBatch::t) > 9.0);
}

TEST_CASE("the GATE Forte source reconstructs to the origin", "[io][gate][reconstruct]") {
  // The heads face each other along GATE's x; mapped as "yzx" the camera's z is GATE's x,
  // the face normal of the Birmingham and ADAC frames.
  io::ReadOptions ro;
  ro.gate_axes = io::gate_axes_from_string("yzx");
  const LorBatch lors = io::read_all_lors({sample()}, ro);
  REQUIRE(lors.size() == 1179);
  CHECK(std::abs(std::abs(lors(0, LorBatch::z1)) - 250.0) < 15.0);  // a crystal at |x| ~ 250
  for (const auto method : {reconstruct::Method::birmingham, reconstruct::Method::robust}) {
    reconstruct::BirminghamOptions o;
    o.method = method;
    o.sample_size = lors.size();  // one location from all lines
    o.overlap = 0;
    o.fopt = 0.5;
    const LocationBatch loc = reconstruct::birmingham(lors, o);
    REQUIRE(loc.size() == 1);
    const double d =
        std::hypot(loc(0, LocationBatch::x), loc(0, LocationBatch::y), loc(0, LocationBatch::z));
    INFO(reconstruct::to_string(method)
         << ": distance " << d << " mm, error " << loc(0, LocationBatch::error) << " mm, n_used "
         << loc(0, LocationBatch::n_used));
    // Expected spread per axis ~ error / sqrt(n_used): about 0.1 mm (and the depth axis
    // about twice that); 0.6 mm is several of those, and well below the 4 mm-ish blur.
    CHECK(d < 0.6);
    CHECK(loc(0, LocationBatch::error) / std::sqrt(loc(0, LocationBatch::n_used)) < 0.2);
  }
}

TEST_CASE("GATE's full column order is read by halves", "[io][gate]") {
  const std::string r1 = single(1, 1.0e-3, -250.0, 1.0, 2.0) + single(1, 1.0e-3, 250.0, -1, -2);
  const std::string r2 = single(2, 2.5e-3, 10.0, -250, 3.0) + single(2, 2.5e-3, -10, 250, 4);
  const fs::path path = write("full.dat", r1 + "\n" + r2 + "\n" + " 0 3 0 0.0\n");
  CHECK(io::detect_format(path) == io::Format::gate);
  auto reader = io::open_lors({path});
  CHECK(reader->info().attributes.at("gate_columns") == "46");
  LorBatch all, chunk;
  while (reader->next(chunk, 1)) all.append(chunk);
  REQUIRE(all.size() == 2);
  CHECK(all(0, LorBatch::t) == Approx(1.0));
  CHECK(all(1, LorBatch::t) == Approx(2.5));
  CHECK(all(0, LorBatch::x1) == -250.0);
  CHECK(all(0, LorBatch::z2) == -2.0);
  CHECK(all(1, LorBatch::y2) == 250.0);
  REQUIRE(all.find_extra("tof_dt") != nullptr);
  CHECK(all.find_extra("tof_dt")->values == std::vector<double>{0.0, 0.0});  // t1 == t2 here
  CHECK(reader->counters().at("rows: truncated last row dropped") == 1);
}

TEST_CASE("GATE axes map onto the camera frame", "[io][gate]") {
  const fs::path path = write("m.dat", "1e-3 1 2 3 1e-3 4 5 6\n2e-3 1 2 3 2e-3 4 5 6\n");
  io::ReadOptions ro;
  ro.format = io::Format::gate;
  ro.gate_axes = io::gate_axes_from_string("-zxy");
  const LorBatch b = io::read_all_lors({path}, ro);
  REQUIRE(b.size() == 2);
  CHECK(b(0, LorBatch::x1) == -3.0);
  CHECK(b(0, LorBatch::y1) == 1.0);
  CHECK(b(0, LorBatch::z1) == 2.0);
  CHECK(b(0, LorBatch::x2) == -6.0);
  // Point 1 stays point 1 under any axes: tof_dt keeps its sign. A batch that held another
  // reader's extra columns comes back with tof_dt alone.
  const fs::path later = write("later.dat", "1e-3 1 2 3 1.000002e-3 4 5 6\n");
  auto reader = io::open_lors({later}, ro);
  LorBatch reused;
  reused.add_extra("tracer");
  REQUIRE(reader->next(reused, 16));
  REQUIRE(reused.extras().size() == 1);
  CHECK(reused.extras()[0].name == "tof_dt");
  CHECK(reused.extras()[0].values[0] == Approx(2e-6).epsilon(1e-9));  // 2 ns in ms
  CHECK(io::to_string(ro.gate_axes) == "-zxy");
  CHECK_THROWS_AS(io::gate_axes_from_string("xxz"), OptionError);
  CHECK_THROWS_AS(io::gate_axes_from_string("xy"), OptionError);
  CHECK_THROWS_WITH(io::gate_axes_from_string("xyw"), Catch::Contains("--gate-axes"));
}

TEST_CASE("bad GATE rows are errors naming the line", "[io][gate]") {
  auto error_of = [](const std::string& text) {
    try {
      io::ReadOptions ro;
      ro.format = io::Format::gate;
      io::read_all_lors({write("bad.dat", text)}, ro);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string good = "1e-3 1 2 3 1e-3 4 5 6\n";
  CHECK_THAT(error_of(good + "2e-3 1 2 3 4 5 6\n" + good),
             Catch::Contains("bad.dat:2:") && Catch::Contains("7 columns"));
  CHECK_THAT(error_of(good + "0.5e-3 1 2 3 1e-3 4 5 6\n"),
             Catch::Contains(":2:") && Catch::Contains("backwards"));
  CHECK_THAT(error_of(good + "2e-3 1 nan 3 1e-3 4 5 6\n"), Catch::Contains(":2:"));
  CHECK_THAT(error_of("1 2 3 4 5\n"), Catch::Contains("5 columns"));
  // Both times finite, but t2 - t1 in ms is not: refused, never an infinite tof_dt.
  CHECK_THAT(error_of("1e-3 1 2 3 1.7e308 4 5 6\n"),
             Catch::Contains("bad.dat:1:") && Catch::Contains("t2 - t1"));
}
