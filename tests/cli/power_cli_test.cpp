// `peptflow power` and `peptflow bin` on the bundled sample: outputs, messages, atomicity.
#include <catch2/catch.hpp>
#include <string>

#include "cli/cli_test.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using peptflow::test::run_cli;

namespace {

std::string sample_ini() {
  return (peptflow::test::data_dir() / "mill" / "experiment.ini").string();
}

/// Files in `dir` whose names start with '.' (AtomicOutput temporaries).
int temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += e.path().filename().string().front() == '.';
  return n;
}

}  // namespace

TEST_CASE("peptflow power writes summary, report and tables and says where", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("power_cli_ok");
  const fs::path out = dir / "out";
  const auto r = run_cli("power '" + sample_ini() + "' -o '" + out.string() + "'", dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("report: " + (out / "report.html").string()));
  CHECK_THAT(r.out, Catch::Contains("lever_arm") && Catch::Contains("yes"));
  for (const char* f : {"summary.json", "report.html", "estimators.csv", "cells.csv"})
    CHECK(fs::file_size(out / f) > 100);
  CHECK(temporaries(out) == 0);
  const std::string summary = peptflow::test::read_file(out / "summary.json");
  CHECK_THAT(summary, Catch::Contains("\"net_power_W\"") && Catch::Contains("\"per_class\""));
  // cells.csv: a header and 15 x 36 cells for each of the two classes and the charge.
  const std::string cells = peptflow::test::read_file(out / "cells.csv");
  CHECK(peptflow::test::line_count(cells) == 1 + 3 * 15 * 36);
  CHECK_THAT(cells, Catch::StartsWith("class,cell,ir,it,x_mm,y_mm"));
}

TEST_CASE("a bad configuration names file, line and key, and writes nothing", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("power_cli_bad");
  std::string text = peptflow::test::read_file(sample_ini());
  const auto pos = text.find("rotation = cw");
  REQUIRE(pos != std::string::npos);
  text.replace(pos, 13, "rotation = sideways");
  // The error comes from parsing, before any data file is opened.
  const fs::path ini = dir / "bad.ini";
  peptflow::test::write_file(ini, text);
  const fs::path out = dir / "out";
  const auto r = run_cli("power '" + ini.string() + "' -o '" + out.string() + "'", dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains(ini.string() + ":12:") && Catch::Contains("'mill.rotation'") &&
                        Catch::Contains("sideways"));
  CHECK(!fs::exists(out));
}

TEST_CASE("a failing stage leaves no output directory", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("power_cli_missing_data");
  std::string text = peptflow::test::read_file(sample_ini());
  // Config in another folder: the relative data paths now point at missing files.
  const fs::path ini = dir / "exp.ini";
  peptflow::test::write_file(ini, text);
  const fs::path out = dir / "out";
  const auto r = run_cli("power '" + ini.string() + "' -o '" + out.string() + "'", dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains((dir / "torque.csv").string()) ||
                        Catch::Contains((dir / "class_3mm.csv").string()));
  CHECK(!fs::exists(out));
}

TEST_CASE("peptflow bin writes the cell fields of every class", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("bin_cli");
  const fs::path out = dir / "fields.csv";
  const auto r = run_cli("bin '" + sample_ini() + "' -o '" + out.string() + "'", dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string csv = peptflow::test::read_file(out);
  CHECK(peptflow::test::line_count(csv) == 1 + 2 * 15 * 36);
  CHECK_THAT(csv, Catch::Contains("\n6mm,"));
  CHECK(temporaries(dir) == 0);
  // HDF5: written (its content is checked in test_experiment); other extensions are a usage error.
  CHECK(run_cli("bin '" + sample_ini() + "' -o '" + (dir / "f.h5").string() + "'", dir).exit_code ==
        0);
  CHECK(fs::file_size(dir / "f.h5") > 1000);
  CHECK(
      run_cli("bin '" + sample_ini() + "' -o '" + (dir / "f.txt").string() + "'", dir).exit_code ==
      2);
}

namespace {

/// The tiny DEM mill (data-samples/dem/tiny) with one virtual PEPT tracer per class.
std::string dem_virtual_ini() {
  const fs::path tiny = peptflow::test::data_dir() / "dem" / "tiny";
  return "[mill]\ncentre = 0,6,0\naxis = 0,1,0\nup = 0,0,1\ndiameter = 100\nlength = 12\n"
         "speed = 96.5728\nrotation = ccw\n[charge]\nbulk_density = 1500\n"
         "[class]\nname = 4mm\ndiameter = 4\nmass = 0.0212\ndata = " +
         (tiny / "dump.mill").string() +
         "\nselect_type = 1\ntracer_ids = 200\ndem_dt_s = 2e-5\ndem_step_origin = 15000\n"
         "virtual_pept = true\n"
         "[measurement]\ntorque_log = " +
         (tiny / "torque.txt").string() +
         "\ndem_dt_s = 2e-5\ndem_step_origin = 15000\nempty_torque = 0\n"
         "[blocks]\ncount = 3\n[reconstruct]\nsample_size = 100\n[time]\nbegin = 0.3\nend = 1.2\n";
}

}  // namespace

TEST_CASE("peptflow info describes a LIGGGHTS dump", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("power_cli_dem_info");
  const std::string dump = (peptflow::test::data_dir() / "dem" / "tiny" / "dump.mill").string();
  auto r = run_cli("info '" + dump + "' --dem-dt 2e-5 --dem-step-origin 15000", dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  CHECK_THAT(r.out,
             Catch::Contains("format      liggghts") && Catch::Contains("holds       locations"));
  CHECK_THAT(r.out, Catch::Contains("rows        20069"));      // 329 beads x 61 steps
  CHECK_THAT(r.out, Catch::Contains("time        0 .. 1200"));  // 61 steps of 20 ms
  CHECK_THAT(r.out, Catch::Contains("counted     steps: 61"));
  // Without the time step: one line naming the file and the flag.
  r = run_cli("info '" + dump + "'", dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains(dump) && Catch::Contains("--dem-dt"));
}

TEST_CASE("peptflow power on virtual PEPT shows the built-in benchmark figure", "[power_cli]") {
  const fs::path dir = peptflow::test::fresh_dir("power_cli_dem_virtual");
  peptflow::test::write_file(dir / "dem.ini", dem_virtual_ini());
  auto r = run_cli("power '" + (dir / "dem.ini").string() + "' -o '" + (dir / "out").string() + "'",
                   dir);
  INFO(r.err);
  REQUIRE(r.exit_code == 0);
  const std::string html = peptflow::test::read_file(dir / "out" / "report.html");
  CHECK_THAT(html, Catch::Contains("virtual_pept") && Catch::Contains("built-in benchmark"));
  CHECK_THAT(html, Catch::Contains("million LoRs/s"));  // the figure's axis
  r = run_cli(
      "power '" + (dir / "dem.ini").string() + "' -o '" + (dir / "out2").string() + "' --no-bench",
      dir);
  REQUIRE(r.exit_code == 0);
  const std::string plain = peptflow::test::read_file(dir / "out2" / "report.html");
  CHECK_THAT(plain, !Catch::Contains("built-in benchmark"));
  CHECK_THAT(plain, Catch::Contains("No speed-against-error figure"));
}
