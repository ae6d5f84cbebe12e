// peptflow convert IN... -o OUT : any readable recording to CSV or HDF5.
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "progress.hpp"
#include "read_flags.hpp"

namespace peptflow::cli {

namespace {

template <class Batch, class Reader, class Writer>
std::uint64_t copy_rows(Reader& reader, Writer& writer, std::size_t chunk) {
  Batch batch;
  std::uint64_t rows = 0;
  Progress progress("convert");
  while (true) {
    check_interrupted();
    if (!reader.next(batch, chunk)) break;
    writer.write(batch);
    rows += batch.size();
    progress.add(batch.size());
  }
  return rows;
}

}  // namespace

int run_convert(const std::vector<std::string>& args) {
  po::options_description visible("options");
  std::string format = "auto", output, dialect = "standard", gate_axes = "xyz";
  std::size_t chunk = 1 << 16;
  visible.add_options()("output,o", po::value(&output)->required(), "output file: .csv or .h5")(
      "format", po::value(&format)->default_value("auto"), io::format_help().c_str())(
      "gate-axes", po::value(&gate_axes)->default_value(gate_axes),
      "GATE coincidences: GATE axes as camera x, y, z (xyz; yzx puts GATE x, the Forte heads' "
      "normal, on camera z)")(
      "csv-dialect", po::value(&dialect)->default_value(dialect),
      "CSV layout: standard (comma-separated) or pept (space-separated, for pept.read_csv)")(
      "chunk", po::value(&chunk)->default_value(chunk), "rows per chunk while streaming");
  ModularFlags modular;
  add_modular_flags(visible, modular);
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  parse_command_line("convert", "IN... -o OUT",
                     "Converts LoRs or locations from any readable format to CSV (.csv) or\n"
                     "HDF5 (.h5), streaming. Several inputs are concatenated in order. The\n"
                     "output appears only when complete.",
                     visible, hidden, pos, args);
  if (chunk == 0) throw UsageError{"convert: option '--chunk' must be at least 1"};

  io::ReadOptions options;
  options.format = io::format_from_string(format);
  options.gate_axes = io::gate_axes_from_string(gate_axes);
  apply_modular_flags(modular, options);
  const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());

  io::WriteOptions wopts;
  wopts.provenance.sources = inputs;
  wopts.provenance.command = "peptflow convert";
  wopts.csv_dialect = io::csv_dialect_from_string(dialect);
  io::output_format(output, wopts);  // reject a bad extension before reading anything

  const io::SourceInfo probed = io::probe(paths.front(), options);
  std::uint64_t rows = 0;
  if (probed.kind == io::DataKind::lors) {
    auto reader = io::open_lors(paths, options);
    wopts.separation_mm = reader->info().separation_mm;
    auto writer = io::create_lor_writer(output, wopts);
    rows = copy_rows<LorBatch>(*reader, *writer, chunk);
    check_interrupted();
    writer->commit();
  } else {
    auto reader = io::open_locations(paths, options);
    auto writer = io::create_location_writer(output, wopts);
    rows = copy_rows<LocationBatch>(*reader, *writer, chunk);
    check_interrupted();
    writer->commit();
  }
  fmt::print("wrote {} {} to {}\n", rows, io::to_string(probed.kind), output);
  return 0;
}

}  // namespace peptflow::cli
