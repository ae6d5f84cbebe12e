// apps/peptflow/cli_options.hpp - one options helper over Boost.ProgramOptions.
#pragma once

#include <boost/program_options.hpp>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"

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

/// Writes a note (a line ending in '\n') on stderr; never throws: a closed or full stderr
/// loses the note, not the run.
void print_note(const std::string& line) noexcept;

/// The help line of a table entry: its help and unit.
std::string table_help(const std::string& help, const std::string& unit);

/// Adds one flag per entry of `table` to `desc`: `--name-with-dashes` (or the entry's older
/// flag), taking the value as text, showing the value in `defaults` as its default; a
/// switch entry's flag takes no value and means "true".
template <class T>
void add_table_flags(po::options_description& desc, const options::Table<T>& table,
                     const T& defaults) {
  for (const auto& e : table.entries()) {
    auto* value = po::value<std::string>();
    if (e.cli_switch)
      value->zero_tokens()->implicit_value("true");
    else
      value->default_value(e.get(defaults));
    desc.add_options()(e.flag().substr(2).c_str(), value, table_help(e.help, e.unit).c_str());
  }
}

/// Usage error (exit code 2) of command `name` for an OptionError about a table entry,
/// naming the entry's flag: "NAME: option '--flag': WHAT (see 'peptflow NAME --help')".
template <class T>
UsageError flag_error(const std::string& name, const options::Table<T>& table,
                      const OptionError& e) {
  const auto* entry = table.find(e.option());
  const std::string flag = entry ? entry->flag() : e.option();
  return UsageError{name + ": option '" + flag + "': " + e.reason() + " (see 'peptflow " + name +
                    " --help')"};
}

/// Sets every option of `o` the user gave on the command line (strict syntax, the entry's
/// check), then validates `o`; a bad value is a UsageError naming the flag.
template <class T>
void apply_table_flags(const std::string& name, const po::variables_map& vm,
                       const options::Table<T>& table, T& o) {
  try {
    for (const auto& e : table.entries()) {
      const auto it = vm.find(e.flag().substr(2));
      if (it != vm.end() && !it->second.defaulted())
        e.set(o, it->second.template as<std::string>());
    }
    o.validate();
  } catch (const OptionError& e) {
    throw flag_error(name, table, e);
  }
}

}  // namespace peptflow::cli
