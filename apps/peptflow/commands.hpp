// apps/peptflow/commands.hpp - the sub-commands of the peptflow CLI.
//
// Each command lives in its own command_NAME.cpp and is listed in main.cpp's table.
// A command parses its own options (cli_options.hpp), calls the library, prints its
// results on stdout, and returns the process exit code. Errors propagate as exceptions
// and main() turns them into one line on stderr.
#pragma once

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
int run_export_vtk(const std::vector<std::string>& args);

}  // namespace peptflow::cli
