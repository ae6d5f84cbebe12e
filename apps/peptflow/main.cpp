// apps/peptflow/main.cpp - dispatch from sub-command name to its run function.
#include <fmt/format.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <span>
#include <string>
#include <system_error>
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

std::string help_text() {
  std::string h = fmt::format(
      "peptflow {} - Positron Emission Particle Tracking for tumbling mills\n\n"
      "usage: peptflow <command> [options]   (peptflow <command> --help for more)\n\n"
      "commands:\n",
      peptflow::version());
  for (const auto& c : kCommands) h += fmt::format("  {:<12} {}\n", c.name, c.summary);
  return h + "\noptions:\n  --help       show this help\n  --version    print the version\n";
}

/// Writes one message line to stderr and never throws: an error report must not itself
/// fail (a full or closed stderr once aborted with exit 134 from inside a catch block).
void report(const std::string& line) noexcept {
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

/// Flushes stdout; false if anything written to it was lost (a full disk, a closed pipe):
/// results that did not reach the user are an error, not a success.
bool stdout_ok() noexcept { return std::fflush(stdout) == 0 && !std::ferror(stdout); }

int run(const Command& command, const std::vector<std::string>& args) {
  try {
    const int code = command.run(args);
    if (!stdout_ok()) {
      report(fmt::format("peptflow: error: cannot write the results to stdout: {}\n",
                         std::strerror(errno)));
      return 1;
    }
    return code;
  } catch (const peptflow::cli::HelpRequested& h) {
    std::fputs(h.text.c_str(), stdout);
    return stdout_ok() ? 0 : 1;
  } catch (const peptflow::cli::UsageError& u) {
    report(fmt::format("peptflow: error: {}\n", u.message));
    return 2;
  } catch (const peptflow::Cancelled&) {
    // Stopped by Ctrl-C / SIGTERM: outputs not committed were discarded on the way here.
    report("peptflow: interrupted\n");
    const int signo = peptflow::cli::interrupt_signal();
    return 128 + (signo ? signo : 2);
  } catch (const peptflow::OptionError& e) {
    // A value the command cannot use (checked by the library) is a usage error too, as
    // the README promises: exit 2.
    report(fmt::format("peptflow: error: {}\n", e.what()));
    return 2;
  } catch (const peptflow::Error& e) {
    report(fmt::format("peptflow: error: {}\n", e.what()));
    return 1;
  } catch (const std::bad_alloc&) {
    report("peptflow: error: out of memory\n");
    return 1;
  } catch (const std::system_error& e) {
    // fmt::print throws this when stdout cannot be written (a full disk): an error exit.
    report(fmt::format("peptflow: error: {}\n", e.what()));
    return 1;
  } catch (const std::exception& e) {
    report(fmt::format("peptflow: internal error: {}\n", e.what()));
    return 3;
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(help_text().c_str(), stdout);
    return !stdout_ok() ? 1 : args.empty() ? 2 : 0;
  }
  if (args[0] == "--version") {
    std::fputs(fmt::format("peptflow {}\n", peptflow::version()).c_str(), stdout);
    return stdout_ok() ? 0 : 1;
  }
  const Command* command = nullptr;
  for (const auto& c : kCommands)
    if (args[0] == c.name) command = &c;
  if (!command) {
    report(fmt::format("peptflow: error: unknown command '{}' (see 'peptflow --help')\n", args[0]));
    return 2;
  }
  peptflow::cli::install_interrupt_handler();
  return run(*command, std::vector<std::string>(args.begin() + 1, args.end()));
}
