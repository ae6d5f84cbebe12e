// peptflow merge PARTIAL... -o OUT.(csv|h5|partial): adds partial results of `peptflow bin`.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/partial.hpp"
#include "peptflow/report/html.hpp"

namespace peptflow::cli {
namespace {

constexpr std::uintmax_t kMaxPartialBytes = std::uintmax_t{1} << 31;  // 2 GiB

grid::Partial read_partial(const std::string& path) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw IoError("open", path, "no such file");
  if (!std::filesystem::is_regular_file(status))
    throw InputError::in_file(path, "not a regular file (a partial result is a .partial file)");
  if (std::filesystem::file_size(path) > kMaxPartialBytes)
    throw InputError::in_file(path, "larger than 2 GiB: not a partial result");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("open", path, "cannot read");
  std::ostringstream text;
  text << in.rdbuf();
  return grid::partial_from_text(text.str(), path);
}

}  // namespace

int run_merge(const std::vector<std::string>& args) {
  std::vector<std::string> inputs;
  std::string output;
  po::options_description visible("options");
  visible.add_options()("output,o", po::value(&output)->required(),
                        "output: .csv or .h5 (the fields, as `bin` writes them) or .partial");
  po::options_description hidden;
  hidden.add_options()("input", po::value(&inputs)->composing(), "partial results");
  po::positional_options_description pos;
  pos.add("input", -1);
  parse_command_line(
      "merge", "PARTIAL... -o OUT.(csv|h5|partial)",
      "Adds partial results written by `peptflow bin CONFIG -o X.partial` (for example one per\n"
      "recording of the same classes, binned on the same grid and time line) and writes the\n"
      "fields of one run over all of them (to rounding), or the merged partial result.",
      visible, hidden, pos, args);
  if (inputs.empty()) throw UsageError{"merge: give at least one partial result"};
  const auto ext = std::filesystem::path(output).extension();
  if (ext != ".csv" && ext != ".h5" && ext != ".hdf5" && ext != ".partial")
    throw UsageError{"--output: 'merge' writes .csv, .h5 or .partial (got '" + output + "')"};
  std::error_code ec;
  for (const auto& in : inputs)
    if (std::filesystem::equivalent(in, output, ec))
      throw UsageError{"--output: '" + output + "' is also an input; choose another file"};

  grid::Partial merged = read_partial(inputs.front());
  for (std::size_t i = 1; i < inputs.size(); ++i) {
    check_interrupted();
    grid::merge_partials(merged, read_partial(inputs[i]), inputs[i]);
  }
  check_interrupted();
  if (ext == ".partial") {
    write_file_atomic(output, grid::partial_to_text(merged));
  } else {
    std::vector<report::NamedGrid> grids;
    for (const auto& c : merged.classes)
      grids.push_back(report::NamedGrid{c.name, &c.binned.total, c.mass_kg});
    if (ext == ".csv")
      write_file_atomic(output, report::cell_fields_csv(grids));
    else
      report::write_cell_fields_hdf5(grids, output);
  }
  for (const auto& c : merged.classes)
    fmt::print("{}: {} tracers, {:.1f} s observed, {:.4f} outside the mill\n", c.name,
               c.binned.tracers, c.binned.total.observed_time_s(),
               c.binned.total.fraction_outside());
  fmt::print("merged {} partial results: {}\n", inputs.size(), output);
  return 0;
}

}  // namespace peptflow::cli
