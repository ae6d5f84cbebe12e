#include <catch2/catch.hpp>

#include "cli/cli_test.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/io/reader.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

namespace {
std::string sample(const char* name) { return (test::data_dir() / "birmingham" / name).string(); }
}  // namespace

TEST_CASE("peptflow --version and --help", "[cli]") {
  const auto dir = test::fresh_dir("cli_help");
  auto r = test::run_cli("--version", dir);
  CHECK(r.exit_code == 0);
  CHECK(r.out == "peptflow " + std::string(version()) + "\n");
  r = test::run_cli("--help", dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("info") && Catch::Contains("convert"));
  r = test::run_cli("convert --help", dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("--output"));
  r = test::run_cli("frobnicate", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("unknown command 'frobnicate'"));
  r = test::run_cli("info --no-such-flag x", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("no-such-flag"));
}

TEST_CASE("peptflow info describes the real recording", "[cli]") {
  const auto dir = test::fresh_dir("cli_info");
  const auto r = test::run_cli("info '" + sample("sample_1p_fluidised_bed.csv") + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("format      birmingham"));
  CHECK_THAT(r.out, Catch::Contains("rows        80000"));
  CHECK_THAT(r.out, Catch::Contains("time        0 .. 2644.4 ms"));
  CHECK_THAT(r.out, Catch::Contains("separation  600 mm"));
  // 80,000 LoRs over 2.6444 s.
  CHECK_THAT(r.out, Catch::Contains("rate        30252.6 LoRs/s"));
  CHECK_THAT(r.out, Catch::Contains("z           0 .. 600 mm"));
}

TEST_CASE("peptflow convert text to CSV and back is exact", "[cli]") {
  const auto dir = test::fresh_dir("cli_convert");
  auto r = test::run_cli("convert '" + sample("sample_2p_42rpm.csv") + "' -o '" + (dir / "a.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out == "wrote 80000 lors to " + (dir / "a.csv").string() + "\n");
  r = test::run_cli("convert '" + (dir / "a.csv").string() + "' -o '" + (dir / "b.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_file(dir / "a.csv") == test::read_file(dir / "b.csv"));
  CHECK(io::read_all_lors({dir / "b.csv"}) == io::read_all_lors({sample("sample_2p_42rpm.csv")}));
}

TEST_CASE("bad input: one line naming the file, non-zero exit, no output left", "[cli]") {
  const auto dir = test::fresh_dir("cli_bad");
  test::write_file(dir / "bad.csv", "t,x1,y1,z1,x2,y2,z2\n0,1,2,3,4,5,6\n1,1,2,3,4,5,oops\n");
  test::write_file(dir / "empty.csv", "");
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"convert '" + (dir / "missing.csv").string() + "' -o '" + (dir / "out.csv").string() + "'",
       "missing.csv: no such file"},
      {"convert '" + (dir / "bad.csv").string() + "' -o '" + (dir / "out.csv").string() + "'",
       "bad.csv:3: column z2: 'oops' is not a number"},
      {"convert '" + (dir / "empty.csv").string() + "' -o '" + (dir / "out.csv").string() + "'",
       "empty.csv: empty file"},
      {"convert '" + sample("sample_2p_static.csv") + "' -o '" + (dir / "out.xyz").string() + "'",
       "option '-o'"},
      {"info --format nonsense '" + sample("sample_2p_static.csv") + "'", "option '--format'"},
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const auto r = test::run_cli(c.args, dir);
    CHECK(r.exit_code == 1);
    CHECK(test::line_count(r.err) == 1);
    CHECK_THAT(r.err, Catch::StartsWith("peptflow: error: ") && Catch::Contains(c.expect));
    CHECK_FALSE(fs::exists(dir / "out.csv"));
  }
  // Nothing but the inputs and the captured stderr: no temporary files left behind.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 3);
}
