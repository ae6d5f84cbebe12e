// apps/peptflow/commands.hpp - the sub-commands of the peptflow CLI.
//
// Each command lives in its own command_NAME.cpp and is listed in main.cpp's table.
// A command parses its own options (cli_options.hpp), calls the library, prints its
// results on stdout, and returns the process exit code. Errors propagate as exceptions
// and main() turns them into one line on stderr.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace peptflow::cli {

/// Signature of a command: arguments after the command name.
using CommandFn = int (*)(const std::vector<std::string>& args);

struct Command {
  const char* name;
  const char* summary;
  CommandFn run;
};

int run_info(const std::vector<std::string>& args);
int run_convert(const std::vector<std::string>& args);
int run_reconstruct(const std::vector<std::string>& args);
int run_simulate(const std::vector<std::string>& args);
int run_bench(const std::vector<std::string>& args);
int run_track(const std::vector<std::string>& args);
int run_power(const std::vector<std::string>& args);
int run_bin(const std::vector<std::string>& args);
int run_merge(const std::vector<std::string>& args);
int run_export_vtk(const std::vector<std::string>& args);

/// What `peptflow bench` runs (its flags; defaults = the full benchmark).
struct BenchSettings {
  std::size_t lors = 2'000'000;  ///< LoRs simulated per scene
  std::string sample_sizes = "50,100,200,500,1000", fopts = "0.3,0.5,0.7", corrupt = "0.2,0.5,0.6",
              methods = "birmingham,robust,multi";
  std::size_t threads = 0;  ///< multi-thread column (0: all cores)
  int repeat = 3;           ///< timing runs per row (best kept)
  std::uint64_t seed = 2024;
  /// Also time a whole `peptflow reconstruct` process per row (this executable on an HDF5
  /// file of the scene, one thread): the "process" column.
  bool whole_process = false;
  /// The camera of the scene: "faces" (the standard scene) or "ring" (the ECAT HR++ of PEPT
  /// Cape Town, the circle about its centre).
  std::string camera = "faces";
};
/// The benchmark's table (CSV) and its speed-against-error figure (SVG).
struct BenchResult {
  std::string csv, svg;
};
/// Runs the benchmark on the standard scene; prints its table on stdout if `print`.
BenchResult run_benchmark(const BenchSettings& settings, bool print);

}  // namespace peptflow::cli
