#include "cli_options.hpp"

#include <fmt/format.h>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace peptflow::cli {

namespace {

template <class... U>
bool is_one_of(const po::value_semantic* s) {
  return ((dynamic_cast<const po::typed_value<U>*>(s) != nullptr) || ...);
}

/// True for an option whose value Boost stores as an unsigned integer (or a list of them).
bool is_unsigned(const po::value_semantic* s) {
  return is_one_of<unsigned short, unsigned, unsigned long, unsigned long long,
                   std::vector<unsigned>, std::vector<unsigned long>,
                   std::vector<unsigned long long>>(s);
}

/// Boost reads "-1" for an unsigned option as 2^64 - 1 (or 2^32 - 1) without a word: every
/// such flag of every command refuses a sign here, naming the flag, before anything is stored.
void refuse_negative_counts(const std::string& name, const po::options_description& all,
                            const po::parsed_options& parsed) {
  for (const auto& opt : parsed.options) {
    if (opt.position_key != -1 || opt.unregistered) continue;
    const auto* d = all.find_nothrow(opt.string_key, false);
    if (d == nullptr || !is_unsigned(d->semantic().get())) continue;
    for (const auto& token : opt.value) {
      const auto first = token.find_first_not_of(" \t");
      if (first != std::string::npos && token[first] == '-')
        throw UsageError{fmt::format(
            "{}: option '--{}': expected a whole number >= 0, got '{}' (see 'peptflow {} --help')",
            name, opt.string_key, token, name)};
    }
  }
}

}  // namespace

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
    const po::parsed_options parsed =
        po::command_line_parser(args).options(all).positional(positional).run();
    refuse_negative_counts(name, all, parsed);
    po::store(parsed, vm);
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

void print_note(const std::string& line) noexcept {
  std::fputs(line.c_str(), stderr);
  std::fflush(stderr);
}

std::string table_help(const std::string& help, const std::string& unit) {
  return unit.empty() ? help : help + " (" + unit + ")";
}

}  // namespace peptflow::cli
