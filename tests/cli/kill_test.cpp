// tests/cli/kill_test.cpp - no data lost: `peptflow convert`, `reconstruct` and
// `power` killed with SIGKILL at random moments leave at the output path either nothing or
// the previous complete output (byte for byte), never a truncated file; the only other
// files left are temporaries ".NAME.tmp-PID-N" of killed processes, which the next run that
// writes NAME removes. Ctrl-C (SIGINT) stops a run with "interrupted" and exit code 130, leaving
// the previous output and no temporary.
#include <catch2/catch.hpp>
#include <chrono>
#include <random>
#include <regex>
#include <thread>

#include "cli_run.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using peptflow::test::Child;
using peptflow::test::run_to_end;

namespace {

/// Files of `dir` that are not in `expected` (by file name).
std::vector<std::string> others(const fs::path& dir, const std::vector<std::string>& expected) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    if (std::find(expected.begin(), expected.end(), name) == expected.end()) out.push_back(name);
  }
  return out;
}

/// A recording big enough that a run lasts a good fraction of a second: simulated LoRs
/// (HDF5: quick to read, so the run's time goes into the command under test).
fs::path big_recording(const fs::path& dir) {
  const fs::path path = dir / "big.h5";
  const auto [code, secs] = run_to_end(
      {"simulate", "--lors", "600000", "--seed", "5", "-o", path.string()}, dir / "simulate.err");
  REQUIRE(code == 0);
  return path;
}

/// Kills `args` (which write the files `outputs` in `out_dir`) at `kills` random moments in
/// [0, 1.3 x the duration of a complete run]. Before each run the outputs hold the complete
/// reference output (even runs) or nothing (odd runs).
void kill_at_random_moments(const std::vector<std::string>& args, const fs::path& out_dir,
                            const std::vector<std::string>& outputs, const fs::path& scratch,
                            int kills, unsigned seed) {
  // The reference: one complete run.
  const auto [code, secs] = run_to_end(args, scratch / "ref.err");
  INFO(peptflow::test::read_file(scratch / "ref.err"));
  REQUIRE(code == 0);
  std::vector<std::string> reference;
  for (const auto& o : outputs) reference.push_back(peptflow::test::read_file(out_dir / o));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> when(0.0, 1.3 * secs);
  const std::regex temp_name(R"(\.(.+)\.tmp-(\d+)-(\d+))");
  int killed_mid_run = 0;
  std::vector<int> killed;  // PIDs of the killed runs
  for (int k = 0; k < kills; ++k) {
    const bool start_empty = k % 2 == 1;
    for (std::size_t j = 0; j < outputs.size(); ++j) {
      if (start_empty)
        fs::remove(out_dir / outputs[j]);
      else if (!fs::exists(out_dir / outputs[j]))
        peptflow::test::write_file(out_dir / outputs[j], reference[j]);  // the previous output
    }
    const double delay = when(rng);
    Child child(args, scratch / "kill.err");
    killed.push_back(child.pid());
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    child.signal(SIGKILL);
    const int status = child.wait();
    killed_mid_run += status == 128 + SIGKILL;
    INFO("kill " << k << " after " << delay << " s (complete run " << secs << " s), exit "
                 << status);
    for (std::size_t j = 0; j < outputs.size(); ++j) {
      const fs::path p = out_dir / outputs[j];
      if (!fs::exists(p)) {
        CHECK(start_empty);  // an existing output is never removed
        continue;
      }
      CHECK(peptflow::test::read_file(p) == reference[j]);  // whole, never truncated
    }
    // Anything else is a temporary of the killed process.
    for (const auto& name : others(out_dir, outputs)) {
      std::smatch m;
      INFO("stray file " << name);
      REQUIRE(std::regex_match(name, m, temp_name));
      CHECK(std::find(outputs.begin(), outputs.end(), m[1].str()) != outputs.end());
      // of a killed run: this one, or an earlier one killed before it reached its output
      CHECK(std::find(killed.begin(), killed.end(), std::stoi(m[2].str())) != killed.end());
    }
  }
  CHECK(killed_mid_run > 0);  // the moments did hit running processes
  // A complete run removes the dead runs' temporaries and leaves the reference output.
  const auto [code2, secs2] = run_to_end(args, scratch / "last.err");
  REQUIRE(code2 == 0);
  CHECK(others(out_dir, outputs).empty());
  for (std::size_t j = 0; j < outputs.size(); ++j)
    CHECK(peptflow::test::read_file(out_dir / outputs[j]) == reference[j]);
}

}  // namespace

TEST_CASE("SIGKILL during convert and reconstruct leaves the previous output or nothing",
          "[robustness][kill]") {
  const fs::path dir = peptflow::test::fresh_dir("kill_convert");
  const fs::path input = big_recording(dir);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  SECTION("convert to CSV") {
    kill_at_random_moments({"convert", input.string(), "-o", (out / "lors.csv").string()}, out,
                           {"lors.csv"}, dir, 8, 1);
  }
  SECTION("convert to HDF5") {
    kill_at_random_moments({"convert", input.string(), "-o", (out / "lors.h5").string()}, out,
                           {"lors.h5"}, dir, 6, 2);
  }
  SECTION("reconstruct") {
    kill_at_random_moments(
        {"reconstruct", input.string(), "--threads", "2", "-o", (out / "loc.csv").string()}, out,
        {"loc.csv"}, dir, 8, 3);
  }
}

TEST_CASE("SIGKILL during power leaves each output file previous-and-whole or absent",
          "[robustness][kill]") {
  const fs::path dir = peptflow::test::fresh_dir("kill_power");
  const fs::path out = dir / "report";
  kill_at_random_moments(
      {"power", (peptflow::test::data_dir() / "mill/experiment.ini").string(), "-o", out.string()},
      out, {"summary.json", "report.html", "estimators.csv", "cells.csv"}, dir, 8, 4);
}

TEST_CASE("Ctrl-C stops reconstruct cleanly: 'interrupted', exit 130, previous output kept",
          "[robustness][kill]") {
  const fs::path dir = peptflow::test::fresh_dir("interrupt");
  // A long simulated recording: 6e6 LoRs through the multi-tracer method (~1.7 M LoRs/s)
  // on one thread is a run of over 3 s on an idle machine, interrupted once it is under way.
  const fs::path input = dir / "long.h5";
  {
    const auto [code, secs] =
        run_to_end({"simulate", "--lors", "6000000", "--seed", "6", "-o", input.string()},
                   dir / "simulate_long.err");
    REQUIRE(code == 0);
  }
  const fs::path out = dir / "out";
  fs::create_directories(out);
  const std::string previous = "t,x,y,z,error,n_used\n1,2,3,4,5,6\n";
  peptflow::test::write_file(out / "loc.csv", previous);
  const std::vector<std::string> args{
      "reconstruct", input.string(), "--threads", "1",  "--chunk",
      "4096",        "--method",     "multi",     "-o", (out / "loc.csv").string()};
  Child child(args, dir / "int.err");
  // Wait for a real sign that the run is under way (not a fixed sleep, which a loaded
  // machine outlasts before the process has even installed its handler): the output's
  // temporary ".loc.csv.tmp-PID-N" exists once main has installed the Ctrl-C handler and the
  // command has opened its input and created its writer; the run then lasts seconds more.
  const std::string temp_prefix = ".loc.csv.tmp-" + std::to_string(child.pid()) + "-";
  const auto started = [&] {
    for (const auto& e : fs::directory_iterator(out))
      if (e.path().filename().string().rfind(temp_prefix, 0) == 0) return true;
    return false;
  };
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!started() && std::chrono::steady_clock::now() < give_up)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  REQUIRE(started());
  child.signal(SIGINT);
  const int status = child.wait();
  const std::string err = peptflow::test::read_file(dir / "int.err");
  INFO(err);
  CHECK(status == 130);
  CHECK(err == "peptflow: interrupted\n");
  CHECK(peptflow::test::read_file(out / "loc.csv") == previous);
  CHECK(others(out, {"loc.csv"}).empty());  // the temporary was removed on the way out
}
