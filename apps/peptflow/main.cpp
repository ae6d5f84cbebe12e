// apps/peptflow/main.cpp - dispatch from sub-command name to its run function.
#include <fmt/format.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <span>
#include <string>
#include <vector>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"

namespace {

using peptflow::cli::Command;

constexpr Command kCommands[] = {
    {"simulate", "synthetic LoRs and ground truth of tracer scenes", peptflow::cli::run_simulate},
    {"info", "describe recordings: format, rows, time span, bounds, LoR rate",
     peptflow::cli::run_info},
    {"convert", "convert recordings between formats (CSV, HDF5)", peptflow::cli::run_convert},
    {"reconstruct", "tracer locations from LoRs (Birmingham, robust, multi-tracer)",
     peptflow::cli::run_reconstruct},
    {"track", "tracer ids, filters and velocities for locations", peptflow::cli::run_track},
    {"bin", "Eulerian cell fields per size class from an experiment file", peptflow::cli::run_bin},
    {"merge", "adds partial results (bin -o X.partial) into the fields of one run",
     peptflow::cli::run_merge},
    {"power", "mill power: every estimator against the torque log, with a report",
     peptflow::cli::run_power},
    {"export-vtk", "trajectories (.vtp) and Eulerian grids (.vtu) for ParaView",
     peptflow::cli::run_export_vtk},
    {"bench", "speed against error of the reconstruction methods (simulated)",
     peptflow::cli::run_bench},
};

void print_help() {
  fmt::print("peptflow {} - Positron Emission Particle Tracking for tumbling mills\n\n",
             peptflow::version());
  fmt::print("usage: peptflow <command> [options]   (peptflow <command> --help for more)\n\n");
  fmt::print("commands:\n");
  for (const auto& c : kCommands) fmt::print("  {:<12} {}\n", c.name, c.summary);
  fmt::print("\noptions:\n  --help       show this help\n  --version    print the version\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    print_help();
    return args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    fmt::print("peptflow {}\n", peptflow::version());
    return 0;
  }
  const Command* command = nullptr;
  for (const auto& c : kCommands)
    if (args[0] == c.name) command = &c;
  if (!command) {
    fmt::print(stderr, "peptflow: error: unknown command '{}' (see 'peptflow --help')\n", args[0]);
    return 2;
  }
  peptflow::cli::install_interrupt_handler();
  try {
    return command->run(std::vector<std::string>(args.begin() + 1, args.end()));
  } catch (const peptflow::cli::HelpRequested& h) {
    fmt::print("{}", h.text);
    return 0;
  } catch (const peptflow::cli::UsageError& u) {
    fmt::print(stderr, "peptflow: error: {}\n", u.message);
    return 2;
  } catch (const peptflow::Cancelled&) {
    // Stopped by Ctrl-C / SIGTERM: outputs not committed were discarded on the way here.
    fmt::print(stderr, "peptflow: interrupted\n");
    const int signo = peptflow::cli::interrupt_signal();
    return 128 + (signo ? signo : 2);
  } catch (const peptflow::Error& e) {
    fmt::print(stderr, "peptflow: error: {}\n", e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    fmt::print(stderr, "peptflow: error: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    fmt::print(stderr, "peptflow: internal error: {}\n", e.what());
    return 3;
  }
}
