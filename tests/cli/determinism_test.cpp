// tests/cli/determinism_test.cpp - the same input and options give the same bytes,
// whatever the thread count and chunk size: reconstruct (every method, count and time
// samples; CSV and HDF5 outputs), track, bin and power (summary.json without the config's
// path, estimators.csv, cells.csv), through the CLI.
#include <catch2/catch.hpp>

#include "cli_run.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using peptflow::test::read_file;
using peptflow::test::run_to_end;

namespace {

void run_ok(const std::vector<std::string>& args, const fs::path& dir) {
  const auto [code, secs] = run_to_end(args, dir / "stderr.txt");
  INFO(read_file(dir / "stderr.txt"));
  REQUIRE(code == 0);
}

/// (threads, chunk) settings compared with the first.
const std::vector<std::pair<std::string, std::string>> kSettings{
    {"1", "65536"}, {"2", "1000"}, {"3", "7777"}, {"2", "1"}};

/// summary.json without its "config" entry (the configuration file's path differs).
std::string without_config_path(std::string json) {
  const auto at = json.find("\"config\":");
  REQUIRE(at != std::string::npos);
  const auto end = json.find('\n', at);
  return json.erase(at, end - at);
}

}  // namespace

TEST_CASE("reconstruct and track give the same bytes for every thread count and chunk size",
          "[robustness][determinism]") {
  const fs::path dir = peptflow::test::fresh_dir("determinism_reconstruct");
  const fs::path lors = dir / "lors.h5";
  // Two tracers, so that the multi-tracer method has something to separate.
  run_ok({"simulate", "--lors", "40000", "--seed", "11", "--tracer",
          "circle centre=300,250,300 radius=60 rpm=60", "--tracer", "static position=250,200,280",
          "-o", lors.string()},
         dir);
  struct Variant {
    std::string name;
    std::vector<std::string> args;
  };
  const std::vector<Variant> variants{
      {"birmingham", {"--method", "birmingham"}},
      {"birmingham_overlap",
       {"--method", "birmingham", "--sample-size", "300", "--overlap", "150"}},
      {"birmingham_time", {"--method", "birmingham", "--time-window", "10", "--time-overlap", "5"}},
      {"robust", {"--method", "robust"}},
      {"multi", {"--method", "multi", "--tracers", "2"}},
  };
  for (const auto& v : variants) {
    for (const std::string ext : {".csv", ".h5"}) {
      std::string first;
      for (const auto& [threads, chunk] : kSettings) {
        INFO(v.name << ext << " threads " << threads << " chunk " << chunk);
        const fs::path out = dir / (v.name + "_" + threads + "_" + chunk + ext);
        std::vector<std::string> args{"reconstruct", lors.string(), "--threads", threads,
                                      "--chunk",     chunk,         "-o",        out.string()};
        args.insert(args.end(), v.args.begin(), v.args.end());
        run_ok(args, dir);
        const std::string bytes = read_file(out);
        REQUIRE(bytes.size() > 200);  // locations were written
        if (first.empty())
          first = bytes;
        else
          CHECK(bytes == first);
      }
    }
  }
  // track: from the CSV and the HDF5 locations of different settings, twice.
  std::string first;
  for (const std::string in :
       {"birmingham_1_65536.csv", "birmingham_3_7777.h5", "birmingham_2_1.csv"}) {
    const fs::path out = dir / ("track_" + in + ".csv");
    run_ok({"track", (dir / in).string(), "-o", out.string()}, dir);
    const std::string bytes = read_file(out);
    REQUIRE(bytes.size() > 200);
    if (first.empty())
      first = bytes;
    else
      CHECK(bytes == first);
  }
}

TEST_CASE("bin and power give the same bytes for every thread count", "[robustness][determinism]") {
  const fs::path dir = peptflow::test::fresh_dir("determinism_power");
  const fs::path mill = peptflow::test::data_dir() / "mill";
  std::string cells_first, fields_first, summary_first, estimators_first, power_cells_first;
  for (const std::string threads : {"1", "2", "3"}) {
    INFO("threads " << threads);
    // The sample experiment with absolute data paths and [grid] threads = N.
    std::string ini = read_file(mill / "experiment.ini");
    for (const std::string f : {"class_3mm.csv", "class_6mm.csv", "torque.csv"}) {
      const auto at = ini.find("= " + f);
      REQUIRE(at != std::string::npos);
      ini.replace(at + 2, f.size(), (mill / f).string());
    }
    const auto grid = ini.find("[grid]\n");
    REQUIRE(grid != std::string::npos);
    ini.insert(grid + 7, "threads = " + threads + "\n");
    const fs::path cfg = dir / ("experiment_" + threads + ".ini");
    peptflow::test::write_file(cfg, ini);

    const fs::path fields = dir / ("fields_" + threads + ".csv");
    run_ok({"bin", cfg.string(), "-o", fields.string()}, dir);
    const fs::path fields_h5 = dir / ("fields_" + threads + ".h5");
    run_ok({"bin", cfg.string(), "-o", fields_h5.string()}, dir);
    const fs::path out = dir / ("power_" + threads);
    run_ok({"power", cfg.string(), "-o", out.string()}, dir);

    const std::string c = read_file(fields), h = read_file(fields_h5);
    const std::string s = without_config_path(read_file(out / "summary.json"));
    const std::string e = read_file(out / "estimators.csv"), pc = read_file(out / "cells.csv");
    REQUIRE(c.size() > 1000);
    if (cells_first.empty()) {
      cells_first = c, fields_first = h, summary_first = s, estimators_first = e,
      power_cells_first = pc;
      continue;
    }
    CHECK(c == cells_first);
    CHECK(h == fields_first);
    CHECK(s == summary_first);
    CHECK(e == estimators_first);
    CHECK(pc == power_cells_first);
  }
}
