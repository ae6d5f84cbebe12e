#include "cli_options.hpp"

#include <fmt/format.h>

#include <sstream>

namespace peptflow::cli {

po::positional_options_description positional_inputs(po::options_description& hidden,
                                                     std::vector<std::string>& inputs) {
  hidden.add_options()("input", po::value(&inputs)->required(), "input files");
  po::positional_options_description pos;
  pos.add("input", -1);
  return pos;
}

po::variables_map parse_command_line(const std::string& name, const std::string& usage,
                                     const std::string& description,
                                     po::options_description visible,
                                     const po::options_description& hidden,
                                     const po::positional_options_description& positional,
                                     const std::vector<std::string>& args) {
  visible.add_options()("help,h", "show this help");
  po::options_description all;
  all.add(visible).add(hidden);
  po::variables_map vm;
  try {
    po::store(po::command_line_parser(args).options(all).positional(positional).run(), vm);
    if (vm.count("help")) {
      std::ostringstream text;
      text << fmt::format("usage: peptflow {} {}\n\n{}\n\n", name, usage, description) << visible;
      throw HelpRequested{text.str()};
    }
    po::notify(vm);
  } catch (const po::error& e) {
    throw UsageError{fmt::format("{}: {} (see 'peptflow {} --help')", name, e.what(), name)};
  }
  return vm;
}

std::string table_help(const std::string& help, const std::string& unit) {
  return unit.empty() ? help : help + " (" + unit + ")";
}

}  // namespace peptflow::cli
