// tests/cli/hostile_test.cpp - hostile input round two through the CLI (issue 19): no hang,
// no abort on an unwritable stderr, no input overwritten, output sets whole or absent,
// non-regular inputs refused or read once, repeated and implausible inputs refused.
// docs/robustness.md ("Hostile input, round two") lists each case.
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_test.hpp"
#include "test_util.hpp"

using namespace peptflow;
namespace fs = std::filesystem;
using test::run_cli;

namespace {

std::string q(const fs::path& p) {
  std::string s(1, '\'');  // built by appends: GCC 12 warns falsely on "'" + string
  s.append(p.string()).push_back('\'');
  return s;
}

/// A copy of the mill sample (experiment.ini and its data) in `dir`, with `from` -> `to`
/// replaced in experiment.ini (unless `from` is empty).
fs::path mill_copy(const fs::path& dir, const std::string& from = "", const std::string& to = "") {
  for (const char* f : {"experiment.ini", "class_3mm.csv", "class_6mm.csv", "torque.csv"})
    fs::copy_file(test::data_dir() / "mill" / f, dir / f, fs::copy_options::overwrite_existing);
  if (!from.empty()) {
    std::string ini = test::read_file(dir / "experiment.ini");
    const auto at = ini.find(from);
    REQUIRE(at != std::string::npos);
    test::write_file(dir / "experiment.ini", ini.replace(at, from.size(), to));
  }
  return dir / "experiment.ini";
}

const fs::path kBed = test::data_dir() / "birmingham" / "sample_1p_fluidised_bed.csv";

}  // namespace

TEST_CASE("hostile CLI: a closed or full stderr or stdout never aborts", "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_stdio");
  // An error while stderr is closed or full: exit 1, not 134 (abort).
  for (const char* redirect : {" 2>&-", " 2>/dev/full"}) {
    INFO(redirect);
    const std::string cmd = std::string("'") + PEPTFLOW_CLI + "' info " + q(dir / "missing.csv") +
                            redirect + " >/dev/null";
    const int status = std::system(cmd.c_str());
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
  }
  // Results that cannot reach stdout are an error exit, with the reason on stderr.
  const auto r = run_cli("info " + q(kBed) + " >/dev/full", dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("peptflow: error: "));
  CHECK(run_cli("--help >/dev/full", dir).exit_code == 1);
}

TEST_CASE("hostile CLI: FIFOs and devices are refused or read once, never hang", "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_fifo");
  const auto fifo = dir / "pipe.csv";
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Format detection refuses it at once (it once opened the FIFO twice and hung).
  auto r = run_cli("info " + q(fifo), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("is a FIFO (pipe), not a regular file"));
  // With --format it is read once, streaming: a writer feeds it while reconstruct reads.
  const std::string feed = "timeout 20 cat " + q(kBed) + " > " + q(fifo) + " &";
  r = run_cli("--version >/dev/null; " + feed + " '" + PEPTFLOW_CLI + "' reconstruct " + q(fifo) +
                  " --format birmingham -o " + q(dir / "loc.csv"),
              dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.out, Catch::Contains("wrote"));
  // /dev/stdin from a pipe is a FIFO too (it was read twice).
  r = run_cli(
      "info /dev/stdin < /dev/null; cat " + q(kBed) + " | '" + PEPTFLOW_CLI + "' info /dev/stdin",
      dir);
  CHECK_THAT(r.err, Catch::Contains("/dev/stdin: is a FIFO (pipe), not a regular file"));
  // A device: detection refuses it; an experiment file is read at most 1 MiB + 1 byte.
  r = run_cli("info /dev/zero", dir);
  CHECK_THAT(r.err, Catch::Contains("is a character device, not a regular file"));
  r = run_cli("power /dev/zero -o " + q(dir / "out"), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("more than 1048576 bytes is too large for an experiment file"));
}

TEST_CASE("hostile CLI: no input is ever overwritten by an output", "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_overwrite");
  const auto rec = dir / "rec.csv";
  fs::copy_file(kBed, rec);
  const std::string before = test::read_file(rec);
  fs::create_symlink("rec.csv", dir / "link.csv");
  fs::create_hard_link(rec, dir / "hard.csv");
  for (const char* out : {"rec.csv", "link.csv", "hard.csv", "./rec.csv"}) {
    INFO(out);
    const auto r = run_cli("reconstruct " + q(rec) + " -o " + q(dir / out), dir);
    CHECK(r.exit_code == 1);
    CHECK_THAT(r.err, Catch::Contains("an output never replaces an input"));
    CHECK(test::read_file(rec) == before);
  }
  // power -o into the experiment's own folder, where an input is named like an output.
  const auto cfg = mill_copy(dir, "torque_log = torque.csv", "torque_log = cells.csv");
  fs::rename(dir / "torque.csv", dir / "cells.csv");
  const std::string torque = test::read_file(dir / "cells.csv");
  const auto r = run_cli("power " + q(cfg) + " --no-bench -o " + q(dir), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("an output never replaces an input"));
  CHECK(test::read_file(dir / "cells.csv") == torque);
  CHECK_FALSE(fs::exists(dir / "summary.json"));
}

TEST_CASE("hostile CLI: read-only outputs are refused, symlinked outputs followed",
          "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_outputs");
  const auto out = dir / "loc.csv";
  test::write_file(out, "keep me\n");
  ::chmod(out.c_str(), 0444);
  auto r = run_cli("reconstruct " + q(kBed) + " -o " + q(out), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("it is read-only: refusing to replace it"));
  CHECK(test::read_file(out) == "keep me\n");
  ::chmod(out.c_str(), 0644);
  fs::create_symlink("loc.csv", dir / "latest.csv");
  r = run_cli("reconstruct " + q(kBed) + " -o " + q(dir / "latest.csv"), dir);
  CHECK(r.exit_code == 0);
  CHECK(fs::is_symlink(dir / "latest.csv"));
  CHECK(test::read_file(out).rfind("t,x,y,z", 0) == 0);
}

TEST_CASE("hostile CLI: a failing export-vtk --config leaves no part of its set",
          "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_vtk");
  // The second class's data is a LoR-less text file: the first class is done by then.
  const auto cfg = mill_copy(dir, "data = class_6mm.csv", "data = broken.csv");
  test::write_file(dir / "broken.csv", "t,x,y,z\n0,1,2,3\n0.5,1,2,oops\n");
  const auto r = run_cli("export-vtk --config " + q(cfg) + " -o " + q(dir / "vtk"), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("broken.csv:3"));
  CHECK_FALSE(fs::exists(dir / "vtk" / "trajectories_3mm.vtp"));
  CHECK_FALSE(fs::exists(dir / "vtk" / "grid.vtu"));
}

TEST_CASE("hostile CLI: class names are quoted in CSV tables", "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_quote");
  const auto cfg = mill_copy(dir, "name = 3mm", "name = 3mm, \"fine\"");
  const auto r = run_cli("bin " + q(cfg) + " -o " + q(dir / "cells.csv"), dir);
  REQUIRE(r.exit_code == 0);
  const std::string csv = test::read_file(dir / "cells.csv");
  CHECK_THAT(csv, Catch::Contains("\n\"3mm, \"\"fine\"\"\",0,"));
  // Every row has as many fields as the header (commas inside quotes do not count).
  std::size_t header_fields = 0, pos = 0;
  for (; csv[pos] != '\n'; ++pos) header_fields += csv[pos] == ',';
  std::size_t fields = 0;
  bool quoted = false;
  for (++pos; pos < csv.size(); ++pos) {
    if (csv[pos] == '"') quoted = !quoted;
    if (csv[pos] == ',' && !quoted) ++fields;
    if (csv[pos] == '\n') {
      REQUIRE(fields == header_fields);
      fields = 0;
    }
  }
}

TEST_CASE("hostile CLI: repeated inputs, implausible geometry and windows are errors",
          "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_wrong");
  auto r = run_cli("reconstruct " + q(kBed) + " " + q(kBed) + " -o " + q(dir / "a.csv"), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("is given twice (input 2 is the same file as input 1)"));
  // A centre 10 m from the data: every sample outside the mill (once 0 W, exit 0).
  const auto cfg = mill_copy(dir, "centre = 300,250,356", "centre = 10300,250,356");
  r = run_cli("power " + q(cfg) + " --no-bench -o " + q(dir / "out"), dir);
  CHECK(r.exit_code == 1);
  CHECK_THAT(r.err, Catch::Contains("every sample lies outside the mill"));
  CHECK_FALSE(fs::exists(dir / "out" / "summary.json"));
  // Time windows below the spacing of doubles at the recording's times, and an overlap
  // within a hair of the window: refused with the reason (they once never ended).
  r = run_cli("reconstruct " + q(kBed) + " --time-window 1e-13 -o " + q(dir / "w.csv"), dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("cannot be told apart at the recording's times"));
  r = run_cli(
      "reconstruct " + q(kBed) + " --time-window 1 --time-overlap 0.9999999 -o " + q(dir / "w.csv"),
      dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--time-overlap"));
  CHECK_THAT(r.err, Catch::Contains("puts every LoR in more than 10000 samples"));
  CHECK_FALSE(fs::exists(dir / "w.csv"));
}

TEST_CASE("hostile CLI: bench and simulate refuse work that cannot finish", "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_work");
  auto r = run_cli("bench --sample-sizes 0 --lors 20000", dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--sample-sizes': 0 is not in 2..100000"));
  r = run_cli("bench --sample-sizes=-1 --lors 20000", dir);
  CHECK(r.exit_code == 2);
  r = run_cli("simulate --lors 1000 --threads 100000 -o " + q(dir / "s.csv"), dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("--threads"));
  // A reconstruction estimated from the input's size to outlast its limit is refused before
  // it starts, with the estimate (max_work_hours, 24 h by default; 0: no limit). Here every
  // LoR is in 10^4 samples: about 0.03 h on one thread, far above the 0.0001 h allowed.
  const auto t1 = std::chrono::steady_clock::now();
  r = run_cli("reconstruct " + q(kBed) +
                  " --sample-size 100000 --overlap 99990 --threads 1 --max-work-hours 0.0001 -o " +
                  q(dir / "w.csv"),
              dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--max-work-hours': about "));
  CHECK_THAT(r.err, Catch::Contains("LoRs (from the size of the input, at 32 bytes a LoR) with "
                                    "these options is about "));
  CHECK_THAT(r.err, Catch::Contains("more than the 0.0001 h allowed"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count() < 5.0);
  CHECK_FALSE(fs::exists(dir / "w.csv"));
  // An output that cannot be written is refused before the benchmark runs.
  const auto t0 = std::chrono::steady_clock::now();
  r = run_cli("bench --csv " + q(dir / "no" / "b.csv"), dir);
  CHECK(r.exit_code == 1);
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5.0);
}

TEST_CASE("hostile CLI: '-1' for a count is refused naming the flag, ignored options noted",
          "[cli][hostile]") {
  const auto dir = test::fresh_dir("hostile_cli_options");
  // Boost once read -1 for an unsigned flag as 2^64 - 1: `simulate --lors -1` simulated
  // without end, `--seed -1` and `--chunk -1` ran with the wrapped value. Every unsigned
  // flag of every command is checked by the same parser (cli_options.cpp).
  for (const char* flag : {"--lors -1", "--seed -1", "--chunk=-1", "--threads -1"}) {
    INFO(flag);
    const auto r =
        run_cli(std::string("simulate --duration-ms 10 ") + flag + " -o " + q(dir / "s.csv"), dir);
    CHECK(r.exit_code == 2);
    const std::string name = std::string(flag).substr(2, std::string(flag).find_first_of(" =") - 2);
    CHECK_THAT(r.err, Catch::Contains("simulate: option '--" + name +
                                      "': expected a whole number >= 0, got '-1'"));
    CHECK_FALSE(fs::exists(dir / "s.csv"));
  }
  auto r = run_cli("export-vtk --config x.ini --arc-segments -1 -o " + q(dir / "v"), dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--arc-segments': expected a whole number >= 0"));
  // A table flag (reconstruct) said so already, naming the flag.
  r = run_cli("reconstruct " + q(kBed) + " --sample-size -1 -o " + q(dir / "a.csv"), dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--sample-size': expected a whole number >= 0"));

  // Options the method ignores: a note on stderr naming the flag, the run goes on.
  r = run_cli("reconstruct " + q(kBed) + " --tracers 2 --time-overlap 1 -o " + q(dir / "b.csv"),
              dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("peptflow: note: reconstruct: option '--tracers' is used by "
                                    "method multi only: method birmingham ignores it"));
  CHECK_THAT(r.err, Catch::Contains("option '--time-overlap' overlaps time windows, but no time "
                                    "window is set"));
  r = run_cli("reconstruct " + q(kBed) +
                  " --method multi --fopt 0.3 --time-window 50 "
                  "--sample-size 100 -o " +
                  q(dir / "c.csv"),
              dir);
  CHECK(r.exit_code == 0);
  CHECK_THAT(r.err, Catch::Contains("option '--fopt' is used by method birmingham and robust "
                                    "only: method multi ignores it"));
  CHECK_THAT(r.err, Catch::Contains("option '--sample-size' counts LoRs per sample, but the "
                                    "samples are time windows"));
  // Options the method uses give no note.
  r = run_cli("reconstruct " + q(kBed) + " --fopt 0.3 -o " + q(dir / "d.csv"), dir);
  CHECK(r.exit_code == 0);
  CHECK(r.err.empty());

  // [track] tracers: more tracers than PEPT resolves is refused at load (was unbounded).
  const auto cfg = mill_copy(dir, "[grid]", "[track]\ntracers = 1000000\n\n[grid]");
  r = run_cli("bin " + q(cfg) + " -o " + q(dir / "f.csv"), dir);
  CHECK(r.exit_code != 0);
  CHECK_THAT(r.err, Catch::Contains("key 'track.tracers'"));
  CHECK_THAT(r.err, Catch::Contains("more tracers than PEPT resolves"));
  r = run_cli("reconstruct " + q(kBed) + " --method multi --tracers 5000 -o " + q(dir / "e.csv"),
              dir);
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.err, Catch::Contains("option '--tracers'"));
}
