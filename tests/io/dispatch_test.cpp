#include <catch2/catch.hpp>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "test_util.hpp"

using namespace peptflow;

TEST_CASE("formats are detected from content, then extension", "[io][dispatch]") {
  const auto dir = test::fresh_dir("dispatch_detect");
  CHECK(io::detect_format(test::data_dir() / "birmingham" / "sample_2p_static.csv") ==
        io::Format::birmingham);
  test::write_file(dir / "a.csv", "t,x,y,z\n0,1,2,3\n");
  CHECK(io::detect_format(dir / "a.csv") == io::Format::csv);
  test::write_file(dir / "b.da01", std::string(2000, '\x01'));
  CHECK(io::detect_format(dir / "b.da01") == io::Format::adac);
  test::write_file(dir / "c.h5", "\x89HDF\r\n\x1a\nrest");
  CHECK(io::detect_format(dir / "c.h5") == io::Format::hdf5);
  test::write_file(dir / "empty.csv", "");
  CHECK_THROWS_WITH(io::detect_format(dir / "empty.csv"), Catch::Contains("empty.csv: empty file"));
  test::write_file(dir / "bin.dat", std::string("\x01\x00\x02garbage", 10));
  CHECK_THROWS_WITH(io::detect_format(dir / "bin.dat"), Catch::Contains("unrecognised binary"));
  CHECK_THROWS_AS(io::detect_format(dir / "missing.csv"), IoError);
  CHECK_THROWS_WITH(io::detect_format(dir / "missing.csv"),
                    Catch::Contains("missing.csv") && Catch::Contains("no such file"));
  CHECK(io::format_from_string("hdf5") == io::Format::hdf5);
  CHECK_THROWS_WITH(io::format_from_string("xls"),
                    Catch::Contains("option '--format'") && Catch::Contains("xls"));
}

TEST_CASE("several files read as one stream and time must keep increasing across them",
          "[io][dispatch]") {
  const auto dir = test::fresh_dir("dispatch_concat");
  const std::string head = "t,x1,y1,z1,x2,y2,z2\n";
  test::write_file(dir / "1.csv", head + "0,1,1,0,1,1,600\n1,1,1,0,1,1,600\n");
  test::write_file(dir / "2.csv", head + "2,1,1,0,1,1,600\n");
  test::write_file(dir / "3.csv", head + "1.5,1,1,0,1,1,600\n");
  const LorBatch all = io::read_all_lors({dir / "1.csv", dir / "2.csv"});
  REQUIRE(all.size() == 3);
  CHECK(all(2, LorBatch::t) == 2);
  CHECK_THROWS_WITH(io::read_all_lors({dir / "2.csv", dir / "3.csv"}),
                    Catch::Contains("3.csv") && Catch::Contains("before the last time"));
  test::write_file(dir / "loc.csv", "t,x,y,z\n3,1,1,1\n");
  CHECK_THROWS_WITH(io::read_all_lors({dir / "1.csv", dir / "loc.csv"}),
                    Catch::Contains("loc.csv: holds locations"));
  CHECK_THROWS_AS(io::read_all_lors({}), OptionError);
}

TEST_CASE("the output format comes from the extension", "[io][dispatch]") {
  CHECK(io::output_format("a.csv", {}) == io::Format::csv);
  CHECK(io::output_format("a.H5", {}) == io::Format::hdf5);
  CHECK(io::output_format("a.hdf5", {}) == io::Format::hdf5);
  CHECK_THROWS_WITH(io::output_format("a.xlsx", {}),
                    Catch::Contains("option '-o'") && Catch::Contains("a.xlsx"));
}
