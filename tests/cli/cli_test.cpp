#include "cli/cli_test.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/core/version.hpp"
#include "peptflow/io/adac.hpp"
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
  auto r = test::run_cli(
      "convert '" + sample("sample_2p_42rpm.csv") + "' -o '" + (dir / "a.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK(r.out == "wrote 80000 lors to " + (dir / "a.csv").string() + "\n");
  r = test::run_cli(
      "convert '" + (dir / "a.csv").string() + "' -o '" + (dir / "b.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_file(dir / "a.csv") == test::read_file(dir / "b.csv"));
  CHECK(io::read_all_lors({dir / "b.csv"}) == io::read_all_lors({sample("sample_2p_42rpm.csv")}));

  // CSV -> HDF5 -> CSV gives the same bytes; the HDF5 file keeps the separation.
  r = test::run_cli(
      "convert '" + (dir / "a.csv").string() + "' -o '" + (dir / "c.h5").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  r = test::run_cli(
      "convert '" + (dir / "c.h5").string() + "' -o '" + (dir / "d.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK(test::read_file(dir / "a.csv") == test::read_file(dir / "d.csv"));
  r = test::run_cli(
      "convert '" + sample("sample_2p_42rpm.csv") + "' -o '" + (dir / "e.h5").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  r = test::run_cli("info '" + (dir / "e.h5").string() + "'", dir);
  CHECK_THAT(r.out, Catch::Contains("format      hdf5") && Catch::Contains("rows        80000") &&
                        Catch::Contains("separation  712 mm"));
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
      // Library option errors come back under the flag the user typed (reconstruct's
      // table-driven flags exit 2 instead: options_cli_test.cpp).
      {"simulate --radius -1 --lors 10", "option '--radius': must be > 0, not -1"},
  };
  for (const auto& c : cases) {
    INFO(c.args);
    const auto r = test::run_cli(c.args, dir);
    // Bad data or files: 1; a value an option cannot take is a usage error: 2 (README).
    CHECK(r.exit_code == (c.expect.rfind("option '", 0) == 0 ? 2 : 1));
    CHECK(test::line_count(r.err) == 1);
    CHECK_THAT(r.err, Catch::StartsWith("peptflow: error: ") && Catch::Contains(c.expect));
    CHECK_FALSE(fs::exists(dir / "out.csv"));
  }
  // Nothing but the inputs and the captured stderr: no temporary files left behind.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  CHECK(files == 3);
}

TEST_CASE("peptflow reads a multi-part ADAC recording as one, and reports a truncated part",
          "[cli][adac]") {
  const auto dir = test::fresh_dir("cli_adac");
  // The real 42 rpm LoRs, re-encoded in the ADAC layout over three parts.
  const LorBatch lors = io::read_all_lors({sample("sample_2p_42rpm.csv")});
  io::AdacEncodeOptions opts;
  opts.separation_mm = 712;
  const auto parts = io::write_adac(dir / "run.da01", lors, opts, 3);
  REQUIRE(parts.size() == 3);

  auto r = test::run_cli("info '" + (dir / "run.da01").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("format      adac"));
  CHECK_THAT(r.out, Catch::Contains("parts       3"));
  CHECK_THAT(r.out, Catch::Contains("rows        80000"));
  CHECK_THAT(r.out, Catch::Contains("separation  712 mm"));

  r = test::run_cli(
      "convert '" + (dir / "run.da01").string() + "' -o '" + (dir / "run.csv").string() + "'", dir);
  REQUIRE(r.exit_code == 0);
  const LorBatch back = io::read_all_lors({dir / "run.csv"});
  REQUIRE(back.size() == lors.size());
  // Exact to the format's resolution: 0.59 mm units (half a unit), time within one tick
  // (the default clock is 1000 ticks per ms), for every LoR of the real recording.
  double worst_xy = 0, worst_t = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    for (auto c : {LorBatch::x1, LorBatch::y1, LorBatch::x2, LorBatch::y2})
      worst_xy = std::max(worst_xy, std::abs(back(i, c) - lors(i, c)));
    worst_t = std::max(worst_t, std::abs(back(i, LorBatch::t) - lors(i, LorBatch::t)));
    REQUIRE(back(i, LorBatch::z2) == 712.0);
  }
  CHECK(worst_xy <= 0.59 / 2 + 1e-9);
  CHECK(worst_t <= 1e-3 + 1e-9);

  // Cut the second part mid-word: the error names the file and the byte offset.
  const auto size = std::filesystem::file_size(parts[1]);
  std::filesystem::resize_file(parts[1], size - 2);
  r = test::run_cli(
      "convert '" + (dir / "run.da01").string() + "' -o '" + (dir / "cut.csv").string() + "'", dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err,
             Catch::Contains("run.da02: byte ") && Catch::Contains(std::to_string(size - 4)));
  CHECK_FALSE(std::filesystem::exists(dir / "cut.csv"));
}

TEST_CASE("peptflow simulate --camera ring: LoRs on the HR++ cylinder; two-face flags refused",
          "[cli][sim]") {
  const auto dir = test::fresh_dir("cli_simulate_ring");
  const std::string out = (dir / "ring.csv").string();
  auto r = test::run_cli(
      "simulate --camera ring --scene static --position 30,-20,10 --lors 3000 "
      "--threads 2 -o '" +
          out + "'",
      dir);
  REQUIRE(r.exit_code == 0);
  const LorBatch lors = io::read_all_lors({out});
  REQUIRE(lors.size() == 3000);
  for (std::size_t i = 0; i < lors.size(); ++i)
    for (int e : {LorBatch::x1, LorBatch::x2}) {
      // CSV keeps 6+ significant digits: on the 419 mm cylinder within 1e-3 mm.
      REQUIRE(std::hypot(lors(i, e), lors(i, e + 1)) == Approx(419.0).margin(1e-3));
      REQUIRE(std::abs(lors(i, e + 2)) <= 116.4 + 1e-3);
    }
  r = test::run_cli("simulate --camera ring --separation 500 --lors 10", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--separation'") && Catch::Contains("two-face"));
  r = test::run_cli("simulate --ring-radius 300 --lors 10", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--ring-radius'"));
  r = test::run_cli("simulate --camera cube --lors 10", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--camera'") && Catch::Contains("faces, ring"));
}
