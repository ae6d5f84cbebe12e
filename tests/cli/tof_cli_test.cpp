// Time of flight through the CLI: simulate with --tof-fwhm-ps, info names the column,
// reconstruct --tof-fwhm-ps uses it and refuses LoRs without it, naming the flag.
#include <catch2/catch.hpp>
#include <cmath>

#include "cli/cli_test.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/io/reader.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;

TEST_CASE("simulate --tof-fwhm-ps, then reconstruct --tof-fwhm-ps", "[cli][tof]") {
  const auto dir = test::fresh_dir("cli_tof");
  const std::string lors = (dir / "tof.csv").string(), plain = (dir / "plain.csv").string();
  auto r =
      test::run_cli("simulate --scene static --lors 4000 --tof-fwhm-ps 30 -o '" + lors + "'", dir);
  REQUIRE(r.exit_code == 0);
  const LorBatch b = io::read_all_lors({lors});
  const ExtraColumn* dt = b.find_extra(kTofColumn);
  REQUIRE(dt);
  // |t2 - t1| <= L / c of the longest line between the faces (600 x 500 mm, 600 mm apart:
  // 985 mm, 3.29 ns; a random's point may be anywhere on it) plus 5 sigma (64 ps) of noise.
  for (double v : dt->values) CHECK(std::abs(v) < 3.36e-6);
  r = test::run_cli("info '" + lors + "'", dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("tof_dt"));

  const std::string loc = (dir / "loc.csv").string();
  r = test::run_cli("reconstruct '" + lors + "' --tof-fwhm-ps 30 -o '" + loc + "'", dir);
  REQUIRE(r.exit_code == 0);
  const LocationBatch l = io::read_all_locations({loc});
  REQUIRE(l.size() == 20);                    // 4000 / 200
  for (std::size_t i = 0; i < l.size(); ++i)  // the tracer at (300, 250, 300): 5 sigma of z
    CHECK(std::abs(l(i, LocationBatch::z) - 300.0) < 1.5);

  REQUIRE(test::run_cli("simulate --scene static --lors 1000 -o '" + plain + "'", dir).exit_code ==
          0);
  r = test::run_cli("reconstruct '" + plain + "' --tof-fwhm-ps 30 -o '" + loc + "'", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--tof-fwhm-ps") && Catch::Contains("tof_dt"));
  r = test::run_cli("simulate --scene static --lors 10 --tof-fwhm-ps -5 -o '" + plain + "'", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--tof-fwhm-ps"));
}
