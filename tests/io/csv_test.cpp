#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <charconv>
#include <cmath>
#include <cstring>
#include <random>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/text.hpp"
#include "peptflow/io/writer.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {
std::string error_of(const std::string& name, const std::string& text, bool locations = false) {
  const auto path = test::fresh_dir("csv_err_" + name) / name;
  test::write_file(path, text);
  try {
    if (locations)
      io::read_all_locations({path});
    else
      io::read_all_lors({path});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

/// Random LoRs with awkward doubles (many digits, tiny and huge magnitudes) and an extra column.
LorBatch awkward_lors(std::size_t n) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-1000, 1000);
  LorBatch b;
  b.add_extra("energy_kev");
  double t = 0;
  for (std::size_t i = 0; i < n; ++i) {
    t += std::abs(u(rng)) * 1e-3;
    b.push_back({t, u(rng), u(rng) * 1e-7, 0.1 + 0.2, u(rng) * 1e12, 1.0 / 3.0, 600});
    b.find_extra("energy_kev")->values.back() = 511 + u(rng);
  }
  return b;
}
}  // namespace

TEST_CASE("CSV write then read is exact, extras included", "[io][csv]") {
  const auto dir = test::fresh_dir("csv_roundtrip");
  const LorBatch lors = awkward_lors(5000);
  {
    auto w = io::create_lor_writer(dir / "a.csv");
    w->write(lors);
    w->commit();
  }
  CHECK(test::read_file(dir / "a.csv").rfind("t,x1,y1,z1,x2,y2,z2,energy_kev\n", 0) == 0);
  const LorBatch back = io::read_all_lors({dir / "a.csv"});
  CHECK(back == lors);  // bitwise: shortest round-trip decimals
}

TEST_CASE("CSV columns in any order, any delimiter, pept's '#' header", "[io][csv]") {
  const auto dir = test::fresh_dir("csv_layouts");
  test::write_file(dir / "order.csv", "z2,y2,x2,z1,y1,x1,t,extra\n600,5,4,0,3,2,1.5,9\n");
  LorBatch b = io::read_all_lors({dir / "order.csv"});
  REQUIRE(b.size() == 1);
  CHECK(b(0, LorBatch::t) == 1.5);
  CHECK(b(0, LorBatch::x1) == 2);
  CHECK(b(0, LorBatch::y2) == 5);
  CHECK(b(0, LorBatch::z2) == 600);
  CHECK(b.find_extra("extra")->values[0] == 9);

  test::write_file(dir / "pept.csv", "# t x1 y1 z1 x2 y2 z2\n0 1 2 3 4 5 6\n1 1 2 3 4 5 6\n");
  CHECK(io::read_all_lors({dir / "pept.csv"}).size() == 2);
  test::write_file(dir / "tab.tsv", "t\tx1\ty1\tz1\tx2\ty2\tz2\n0\t1\t2\t3\t4\t5\t6\n");
  CHECK(io::read_all_lors({dir / "tab.tsv"})(0, LorBatch::z2) == 6);
  test::write_file(dir / "semi.csv", "t;x1;y1;z1;x2;y2;z2\r\n0;1;2;3;4;5;6\r\n");
  CHECK(io::read_all_lors({dir / "semi.csv"})(0, LorBatch::z2) == 6);
}

TEST_CASE("CSV locations: optional columns and per-tracer time order", "[io][csv]") {
  const auto dir = test::fresh_dir("csv_locations");
  // Two tracers listed one after the other: each tracer's time increases.
  test::write_file(dir / "loc.csv",
                   "t,x,y,z,tracer,vx\n0,1,2,3,1,0.5\n10,1,2,3,1,0.5\n0,4,5,6,2,0\n5,4,5,6,2,0\n");
  const io::SourceInfo info = io::probe(dir / "loc.csv");
  CHECK(info.kind == io::DataKind::locations);
  CHECK(info.columns ==
        std::vector<std::string>{"t", "x", "y", "z", "error", "n_used", "tracer", "vx"});
  const LocationBatch loc = io::read_all_locations({dir / "loc.csv"});
  REQUIRE(loc.size() == 4);
  CHECK(loc(2, LocationBatch::x) == 4);
  CHECK(loc(2, LocationBatch::error) == 0);  // absent: 0
  CHECK(loc.find_extra("tracer")->values == std::vector<double>{1, 1, 2, 2});
  CHECK_THAT(error_of("loc_back.csv", "t,x,y,z,tracer\n0,1,2,3,1\n10,1,2,3,1\n5,1,2,3,1\n", true),
             Catch::Contains("loc_back.csv:4:") && Catch::Contains("time runs backwards"));
}

TEST_CASE("bad CSV files give one error naming the file and line", "[io][csv]") {
  const std::string head = "t,x1,y1,z1,x2,y2,z2\n";
  CHECK(error_of("ok.csv", head + "0,1,2,3,4,5,6\n").empty());
  CHECK_THAT(
      error_of("nonnum.csv", head + "0,1,2,3,4,5,6\n1,1,2,x3,4,5,6\n"),
      Catch::Contains("nonnum.csv:3:") && Catch::Contains("column z1: 'x3' is not a number"));
  CHECK_THAT(error_of("short.csv", head + "0,1,2,3,4,5\n0,1,2,3,4,5,6\n"),
             Catch::Contains("short.csv:2:") && Catch::Contains("expected 7 fields, found 6"));
  CHECK_THAT(error_of("empty_field.csv", head + "0,1,,3,4,5,6\n"),
             Catch::Contains("empty_field.csv:2:"));
  CHECK_THAT(error_of("nan.csv", head + "0,1,2,3,4,NaN,6\n"),
             Catch::Contains("nan.csv:2:") && Catch::Contains("column y2: non-finite"));
  CHECK_THAT(error_of("back.csv", head + "5,1,2,3,4,5,6\n4,1,2,3,4,5,6\n"),
             Catch::Contains("back.csv:3:") && Catch::Contains("time runs backwards"));
  CHECK_THAT(error_of("nohead.csv", "0,1,2,3,4,5,6\n"),
             Catch::Contains("nohead.csv:1:") && Catch::Contains("header"));
  CHECK_THAT(error_of("missing.csv", "t,x1,y1,x2,y2\n0,1,2,3,4\n"),
             Catch::Contains("missing.csv:1:") && Catch::Contains("names neither"));
  CHECK_THAT(error_of("twice.csv", "t,x1,x1,y1,z1,x2,y2,z2\n"), Catch::Contains("appears twice"));
  CHECK_THAT(error_of("blank.csv", "\n\n  \n"),
             Catch::Contains("blank.csv: ") && Catch::Contains("empty"));
  CHECK_THAT(error_of("kind.csv", "t,x,y,z\n0,1,2,3\n"),
             Catch::Contains("holds locations, not lors"));
}

TEST_CASE("a CSV writer that is not committed leaves no file and keeps the old one", "[io][csv]") {
  const auto dir = test::fresh_dir("csv_atomic");
  test::write_file(dir / "out.csv", "old");
  {
    auto w = io::create_lor_writer(dir / "out.csv");
    w->write(awkward_lors(10));
  }
  CHECK(test::read_file(dir / "out.csv") == "old");
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 1);
}

TEST_CASE("a writer refuses batches whose extra columns change", "[io][csv]") {
  const auto dir = test::fresh_dir("csv_extras");
  auto w = io::create_lor_writer(dir / "out.csv");
  w->write(awkward_lors(3));
  LorBatch plain;
  plain.push_back({100, 0, 0, 0, 0, 0, 600});
  CHECK_THROWS_AS(w->write(plain), OptionError);
}

TEST_CASE("CSV pept dialect: blank-separated, header without '#', exact round trip",
          "[io][csv][pept]") {
  const auto dir = test::fresh_dir("csv_pept");
  const LorBatch lors = awkward_lors(300);
  io::WriteOptions o;
  o.csv_dialect = io::CsvDialect::pept;
  {
    auto w = io::create_lor_writer(dir / "lines.csv", o);
    w->write(lors);
    w->commit();
  }
  const std::string text = test::read_file(dir / "lines.csv");
  // pept.read_csv (pandas, sep=r"\s+") takes the first line as the names: it must hold
  // exactly as many fields as every row, so no '#'.
  CHECK(text.rfind("t x1 y1 z1 x2 y2 z2 energy_kev\n", 0) == 0);
  CHECK(text.find(',') == std::string::npos);
  const std::string row1 =
      text.substr(text.find('\n') + 1, text.find('\n', text.find('\n') + 1) - text.find('\n') - 1);
  CHECK(std::count(row1.begin(), row1.end(), ' ') == 7);  // 8 fields
  CHECK(io::read_all_lors({dir / "lines.csv"}) == lors);

  // pept's own PointData.to_csv: numpy.savetxt(header="t x y z error", delimiter=" ", "%.18e").
  test::write_file(dir / "points.csv",
                   "# t x y z error cluster_size\n"
                   "0.000000000000000000e+00 3.105000000000000000e+02 2.400000000000000000e+02 "
                   "2.900000000000000000e+02 1.250000000000000000e+00 4.200000000000000000e+01\n"
                   "1.000000000000000000e+00 3.110000000000000000e+02 2.410000000000000000e+02 "
                   "2.910000000000000000e+02 7.500000000000000000e-01 3.000000000000000000e+01\n");
  const LocationBatch p = io::read_all_locations({dir / "points.csv"});
  REQUIRE(p.size() == 2);
  CHECK(p(1, LocationBatch::x) == 311.0);
  CHECK(p(0, LocationBatch::error) == 1.25);
  CHECK(p(0, LocationBatch::n_used) == 0.0);  // pept has no n_used
  CHECK(p.find_extra("cluster_size")->values[1] == 30.0);

  // A column name with a blank cannot be written blank-separated (it would shift columns).
  LocationBatch named;
  named.add_extra("cluster size");
  named.push_back({0, 1, 2, 3, 0, 0});
  auto w = io::create_location_writer(dir / "named.csv", o);
  CHECK_THROWS_AS(w->write(named), OptionError);

  CHECK(io::csv_dialect_from_string("pept") == io::CsvDialect::pept);
  CHECK_THROWS_AS(io::csv_dialect_from_string("excel"), OptionError);
}

TEST_CASE("CSV numbers are the correctly rounded doubles of their text, in every spelling",
          "[io][csv]") {
  // Plain decimals take a fast path (digits / 10^k); other spellings the general parser.
  // Either way each value must equal std::from_chars of its text, bit for bit.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1000);
  std::uniform_int_distribution<int> decimals(0, 19), spelling(0, 9);
  std::vector<std::string> fields;
  std::string text = "t,x1,y1,z1,x2,y2,z2\n";
  const std::size_t rows = 4000;
  for (std::size_t i = 0; i < rows; ++i) {
    std::string line = fmt::format("{}", i);  // times: integers, non-decreasing
    fields.push_back(line);
    for (int c = 0; c < 6; ++c) {
      const double v = u(rng) * (spelling(rng) < 5 ? 1.0 : -1.0);
      std::string f;
      switch (spelling(rng)) {
        case 0:
          f = fmt::format("{:e}", v);
          break;  // exponent: general path
        case 1:
          f = fmt::format("{}", v);
          break;  // shortest round trip
        case 2:
          f = fmt::format("{:.0f}.{:017d}", v, i * 7919);
          break;  // > 2^53 digits
        case 3:
          f = fmt::format("+{:.4f}", std::abs(v));
          break;
        case 4:
          f = "-0.0000";
          break;
        default:
          f = fmt::format("{:.{}f}", v, decimals(rng));
          break;
      }
      fields.push_back(f);
      line += "," + f;
    }
    text += line + "\n";
  }
  const auto path = test::fresh_dir("csv_exact") / "lors.csv";
  test::write_file(path, text);
  const LorBatch b = io::read_all_lors({path});
  REQUIRE(b.size() == rows);
  std::size_t mismatches = 0;
  for (std::size_t k = 0; k < fields.size(); ++k) {
    std::string_view f = fields[k];
    if (f.front() == '+') f.remove_prefix(1);
    double want = 0;
    std::from_chars(f.data(), f.data() + f.size(), want);
    const double got = b.data()[k];
    if (std::memcmp(&got, &want, sizeof got) != 0) ++mismatches;
  }
  CHECK(mismatches == 0);
}
