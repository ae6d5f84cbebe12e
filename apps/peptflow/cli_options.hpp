// apps/peptflow/cli_options.hpp - one options helper over Boost.ProgramOptions.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

namespace peptflow::cli {

namespace po = boost::program_options;

/// Thrown when the user asked for --help: the text to print on stdout, exit code 0.
struct HelpRequested {
  std::string text;
};

/// Usage error (bad flag, missing argument): printed as one line, exit code 2.
struct UsageError {
  std::string message;
};

/// Declares the positional input files (one or more, required) in `hidden`, stored in
/// `inputs`; returns the positional description to pass to parse_command_line.
po::positional_options_description positional_inputs(po::options_description& hidden,
                                                     std::vector<std::string>& inputs);

/// Parses `args` for command `name`. `visible` are the named options (a --help flag is
/// added); `positional` maps positional arguments to option names. Throws HelpRequested
/// for --help and UsageError for anything Boost rejects, naming the option.
po::variables_map parse_command_line(const std::string& name, const std::string& usage,
                                     const std::string& description,
                                     po::options_description visible,
                                     const po::options_description& hidden,
                                     const po::positional_options_description& positional,
                                     const std::vector<std::string>& args);

}  // namespace peptflow::cli
