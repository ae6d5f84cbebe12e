// peptflow reconstruct IN... -o OUT : tracer locations from LoRs (Birmingham method, its
// robust variant, or several tracers at once by cutpoint clustering).
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "read_flags.hpp"

namespace peptflow::cli {

namespace {

/// The CLI flag of a ReconstructOptions field, for error messages: the options table's flag.
std::string flag_of(const std::string& option) {
  const auto* entry = reconstruct::reconstruct_option_table().find(option);
  return entry ? entry->flag() : option;
}

/// Runs `f`, naming the flag of an option it refuses (some are checked against the data).
template <class F>
auto flagged(F&& f) {
  try {
    return f();
  } catch (const OptionError& e) {
    throw OptionError(flag_of(e.option()), e.reason());
  }
}

}  // namespace

int run_reconstruct(const std::vector<std::string>& args) {
  const auto& table = reconstruct::reconstruct_option_table();
  reconstruct::ReconstructOptions o;
  po::options_description visible("options");
  std::string output, format = "auto", gate_axes = "xyz";
  io::EcatOptions ecat;
  ModularFlags modular;
  visible.add_options()("output,o", po::value(&output)->required(),
                        "output location file: .csv or .h5");
  add_table_flags(visible, table, o);
  visible.add_options()("format", po::value(&format)->default_value(format),
                        io::format_help().c_str())(
      "gate-axes", po::value(&gate_axes)->default_value(gate_axes),
      "GATE coincidences: GATE axes as camera x, y, z (xyz; yzx puts GATE x, the Forte heads' "
      "normal, on camera z)")(
      "ecat-rotation", po::value(&ecat.rotation_deg)->default_value(ecat.rotation_deg),
      "ECAT HR++: rotation of the ring frame about its axis into the camera frame (degrees)")(
      "ecat-keep-randoms", po::bool_switch(&ecat.keep_randoms),
      "ECAT HR++: delayed-window (random) events become LoRs too (default: only counted)");
  add_modular_flags(visible, modular);
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  const po::variables_map vm = parse_command_line(
      "reconstruct", "IN... -o OUT [options]",
      "Locates the tracer in every sample of LoRs, streaming: several inputs are one\n"
      "recording, in order. --method birmingham (Parker et al. 1993, exactly as pept),\n"
      "robust (Tukey-biweight refinement, for heavily corrupted data) or multi (several\n"
      "tracers: one location per density cluster of LoR cutpoints). Rows t, x, y, z,\n"
      "error, n_used (ms, mm). Samples that give no trustworthy point are counted by\n"
      "reason, never written. The output appears only when complete.",
      visible, hidden, pos, args);
  apply_table_flags("reconstruct", vm, table, o);  // a bad value: exit 2 naming the flag
  for (const auto& ignored : reconstruct::ignored_options(o))
    print_note(fmt::format("peptflow: note: reconstruct: option '{}' {}\n",
                           table.find(ignored.name)->flag(), ignored.reason));
  o.cancel = interrupt_flag();

  io::ReadOptions ropts;
  ropts.format = io::format_from_string(format);
  ropts.gate_axes = io::gate_axes_from_string(gate_axes);
  ropts.ecat = ecat;
  apply_modular_flags(modular, ropts);
  const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());
  io::WriteOptions wopts;
  wopts.provenance.sources = inputs;
  wopts.provenance.command = "peptflow reconstruct";
  wopts.provenance.options = o.to_string();
  io::output_format(output, wopts);  // reject a bad extension before reading anything

  auto reader = io::open_lors(paths, ropts);
  wopts.separation_mm = reader->info().separation_mm;
  auto writer = io::create_location_writer(output, wopts);
  const reconstruct::ReconstructReport r =
      flagged([&] { return reconstruct::reconstruct(*reader, *writer, o); });
  check_interrupted();
  writer->commit();

  fmt::print("{}\n", r.brief());
  if (r.method != reconstruct::ReconstructMethod::multi) {
    const reconstruct::ReconstructSummary& s = r.single;
    for (std::size_t k = 0; k < reconstruct::kRejectReasonCount; ++k)
      fmt::print("  rejected {:<18} {}\n",
                 reconstruct::to_string(static_cast<reconstruct::RejectReason>(k)), s.rejected[k]);
    if (s.unsampled_lors > 0)
      fmt::print("  {} LoRs after the last complete sample were not used\n", s.unsampled_lors);
  }
  fmt::print("wrote {} locations to {}\n", r.locations(), output);
  return 0;
}

}  // namespace peptflow::cli
