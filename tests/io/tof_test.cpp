// Time-of-flight LoRs: pept's columns t1, x1, y1, z1, x2, y2, z2, t2 read as t = t1 and the
// extra column tof_dt = t2 - t1 (ms), kept through CSV and HDF5.
#include "peptflow/core/tof.hpp"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "test_util.hpp"

using namespace peptflow;

namespace {
/// A row as numpy's savetxt writes it (pept's LineData.to_csv: "%.18e", blank-separated).
std::string savetxt_row(std::initializer_list<double> values) {
  std::string s;
  for (double v : values) s += fmt::format("{}{:.18e}", s.empty() ? "" : " ", v);
  return s + "\n";
}
}  // namespace

TEST_CASE("pept's time-of-flight LoRs: t = t1, tof_dt = t2 - t1", "[io][tof]") {
  const auto dir = test::fresh_dir("tof_read");
  // A 600 mm LoR along z; the annihilation 200 mm from end 1: the photon to end 2 travels
  // 400 mm, 200 mm further, so it arrives 200 / c ms (0.667 ns) later.
  const double dt = 200.0 / kLightMmPerMs;
  const double t1 = 1234.5;
  test::write_file(dir / "tof.csv", "# t1 x1 y1 z1 x2 y2 z2 t2\n" +
                                        savetxt_row({t1, 10, 20, 0, 10, 20, 600, t1 + dt}) +
                                        savetxt_row({t1 + 1, 1, 2, 0, 3, 4, 600, t1 + 1}));
  const io::SourceInfo info = io::probe(dir / "tof.csv");
  CHECK(info.kind == io::DataKind::lors);
  CHECK(info.columns ==
        std::vector<std::string>{"t", "x1", "y1", "z1", "x2", "y2", "z2", std::string(kTofColumn)});
  const LorBatch b = io::read_all_lors({dir / "tof.csv"});
  REQUIRE(b.size() == 2);
  CHECK(b(0, LorBatch::t) == t1);
  CHECK(b(0, LorBatch::z2) == 600);
  const ExtraColumn* tof = b.find_extra(kTofColumn);
  REQUIRE(tof);
  // t1 = 1234.5 ms is held to 2.3e-13 ms (0.23 fs) by a double: dt to far better than 1 fs.
  CHECK(std::abs(tof->values[0] - dt) < 1e-12);
  CHECK(tof->values[1] == 0.0);
  // pept's formula puts the point (L - c dt) / 2 = 200 mm from end 1 (to 0.3 um).
  CHECK(std::abs((600.0 - kLightMmPerMs * tof->values[0]) / 2.0 - 200.0) < 3e-4);
  CHECK(extra_column_unit(kTofColumn) == "ms");

  // Columns in another order, comma-separated: same values.
  test::write_file(dir / "order.csv",
                   fmt::format("t2,x1,y1,z1,x2,y2,z2,t1\n{},1,2,0,3,4,600,{}\n", 5.0 + 1e-6, 5.0));
  const LorBatch o = io::read_all_lors({dir / "order.csv"});
  CHECK(o(0, LorBatch::t) == 5.0);
  CHECK(std::abs(o.find_extra(kTofColumn)->values[0] - 1e-6) < 1e-15);

  // A file with its own `t` keeps t1 and t2 as ordinary extra columns.
  test::write_file(dir / "plain.csv", "t,x1,y1,z1,x2,y2,z2,t1,t2\n0,1,2,0,3,4,600,7,8\n");
  const LorBatch p = io::read_all_lors({dir / "plain.csv"});
  CHECK(!p.find_extra(kTofColumn));
  CHECK(p.find_extra("t2")->values[0] == 8);
}

TEST_CASE("tof_dt survives CSV and HDF5 round trips", "[io][tof]") {
  const auto dir = test::fresh_dir("tof_roundtrip");
  LorBatch lors;
  lors.add_extra(std::string(kTofColumn));
  for (int i = 0; i < 100; ++i) {
    lors.push_back({0.01 * i, 1.0 * i, 2, 0, 3, 4, 600});
    lors.find_extra(kTofColumn)->values.back() = (i - 50) * 1.3e-8;  // +-0.65 ns
  }
  for (const char* name : {"a.csv", "a.h5"}) {
    auto w = io::create_lor_writer(dir / name);
    w->write(lors);
    w->commit();
    CHECK(io::read_all_lors({dir / name}) == lors);  // bit for bit
  }
}

TEST_CASE("bad time-of-flight rows name the file and line", "[io][tof]") {
  const auto dir = test::fresh_dir("tof_errors");
  auto error_of = [&](const std::string& name, const std::string& text) -> std::string {
    test::write_file(dir / name, text);
    try {
      io::read_all_lors({dir / name});
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  const std::string head = "t1,x1,y1,z1,x2,y2,z2,t2\n";
  CHECK(error_of("ok.csv", head + "0,1,2,0,3,4,600,1e-6\n").empty());
  CHECK_THAT(error_of("huge.csv", head + "0,1,2,0,3,4,600,1e308\n-1e308,1,2,0,3,4,600,1e308\n"),
             Catch::Contains("huge.csv:3:") && Catch::Contains("t2 - t1"));
  CHECK_THAT(error_of("nan.csv", head + "0,1,2,0,3,4,600,nan\n"),
             Catch::Contains("nan.csv:2:") && Catch::Contains("non-finite"));
  CHECK_THAT(error_of("both.csv", "t1,x1,y1,z1,x2,y2,z2,t2,tof_dt\n"),
             Catch::Contains("both.csv:1:") && Catch::Contains("tof_dt"));
  CHECK_THAT(error_of("back.csv", head + "5,1,2,0,3,4,600,5\n4,1,2,0,3,4,600,4\n"),
             Catch::Contains("back.csv:3:") && Catch::Contains("time runs backwards"));
}
