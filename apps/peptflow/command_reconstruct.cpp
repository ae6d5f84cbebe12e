// peptflow reconstruct IN... -o OUT : tracer locations from LoRs (Birmingham method, its
// robust variant, or several tracers at once by cutpoint clustering).
#include <fmt/format.h>

#include <map>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/multi.hpp"
#include "peptflow/reconstruct/stream.hpp"

namespace peptflow::cli {

namespace {

/// The CLI flag of a BirminghamOptions / MultiOptions field, for error messages.
std::string flag_of(const std::string& option) {
  static const std::map<std::string, std::string> flags{{"sample_size", "--sample-size"},
                                                        {"overlap", "--overlap"},
                                                        {"time_window_ms", "--time-window"},
                                                        {"time_overlap_ms", "--time-overlap"},
                                                        {"fopt", "--fopt"},
                                                        {"threads", "--threads"},
                                                        {"chunk_rows", "--chunk"},
                                                        {"robust_sigma_mm", "--robust-sigma"},
                                                        {"tracers", "--tracers"},
                                                        {"max_distance_mm", "--max-distance"},
                                                        {"cell_mm", "--cell"}};
  const auto it = flags.find(option);
  return it == flags.end() ? option : it->second;
}

}  // namespace

int run_reconstruct(const std::vector<std::string>& args) {
  reconstruct::BirminghamOptions o;
  reconstruct::MultiOptions mo;
  po::options_description visible("options");
  std::string output, format = "auto", method = "birmingham", gate_axes = "xyz";
  visible.add_options()("output,o", po::value(&output)->required(),
                        "output location file: .csv or .h5")(
      "sample-size", po::value(&o.sample_size)->default_value(o.sample_size), "LoRs per sample")(
      "overlap", po::value(&o.overlap)->default_value(o.overlap),
      "LoRs shared by consecutive samples (< sample size)")(
      "time-window", po::value(&o.time_window_ms)->default_value(o.time_window_ms),
      "> 0: samples are time windows of this many ms instead of LoR counts")(
      "time-overlap", po::value(&o.time_overlap_ms)->default_value(o.time_overlap_ms),
      "overlap of consecutive time windows, ms")(
      "fopt", po::value(&o.fopt)->default_value(o.fopt),
      "fraction of each sample's LoRs kept for the final fit")(
      "method", po::value(&method)->default_value(method),
      "birmingham (classic, as pept), robust (for heavily corrupted data) or multi (several "
      "tracers: cutpoints clustered by density)")(
      "tracers", po::value(&mo.tracers)->default_value(mo.tracers),
      "multi: at most this many locations per sample, the densest (0: as found)")(
      "max-distance", po::value(&mo.max_distance_mm)->default_value(mo.max_distance_mm),
      "multi: largest distance between two LoRs whose cutpoint is kept, mm")(
      "cell", po::value(&mo.cell_mm)->default_value(mo.cell_mm), "multi: clustering cell size, mm")(
      "robust-sigma", po::value(&o.robust_sigma_mm)->default_value(o.robust_sigma_mm),
      "robust: per-axis blur scale in mm (0: estimate per sample)")(
      "threads", po::value(&o.threads)->default_value(o.threads), "worker threads (0: all cores)")(
      "chunk", po::value(&o.chunk_rows)->default_value(o.chunk_rows), "LoRs read per chunk")(
      "format", po::value(&format)->default_value(format), io::format_help().c_str())(
      "gate-axes", po::value(&gate_axes)->default_value(gate_axes),
      "GATE coincidences: GATE axes as camera x, y, z (xyz; yzx puts GATE x, the Forte heads' "
      "normal, on camera z)");
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  parse_command_line(
      "reconstruct", "IN... -o OUT [options]",
      "Locates the tracer in every sample of LoRs, streaming: several inputs are one\n"
      "recording, in order. --method birmingham (Parker et al. 1993, exactly as pept),\n"
      "robust (Tukey-biweight refinement, for heavily corrupted data) or multi (several\n"
      "tracers: one location per density cluster of LoR cutpoints). Rows t, x, y, z,\n"
      "error, n_used (ms, mm). Samples that give no trustworthy point are counted by\n"
      "reason, never written. The output appears only when complete.",
      visible, hidden, pos, args);
  const bool multi = method == "multi";
  o.cancel = interrupt_flag();
  mo.cancel = interrupt_flag();
  if (multi) {
    mo.sample_size = o.sample_size, mo.overlap = o.overlap, mo.time_window_ms = o.time_window_ms;
    mo.time_overlap_ms = o.time_overlap_ms, mo.threads = o.threads, mo.chunk_rows = o.chunk_rows;
  } else {
    o.method = reconstruct::method_from_string(method, "--method");
  }
  try {
    if (multi)
      mo.validate();
    else
      o.validate();
  } catch (const OptionError& e) {
    throw OptionError(flag_of(e.option()), e.reason());  // name the flag the user typed
  }

  io::ReadOptions ropts;
  ropts.format = io::format_from_string(format);
  ropts.gate_axes = io::gate_axes_from_string(gate_axes);
  const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());
  io::WriteOptions wopts;
  wopts.provenance.sources = inputs;
  wopts.provenance.command = "peptflow reconstruct";
  wopts.provenance.options = multi ? mo.to_string() : o.to_string();
  io::output_format(output, wopts);  // reject a bad extension before reading anything

  auto reader = io::open_lors(paths, ropts);
  wopts.separation_mm = reader->info().separation_mm;
  auto writer = io::create_location_writer(output, wopts);
  if (multi) {
    const reconstruct::MultiSummary ms = reconstruct::multi_tracer_stream(*reader, *writer, mo);
    check_interrupted();
    writer->commit();
    fmt::print("{}\n", ms.brief());
    fmt::print("wrote {} locations to {}\n", ms.locations, output);
    return 0;
  }
  const reconstruct::ReconstructSummary s = reconstruct::reconstruct_stream(*reader, *writer, o);
  check_interrupted();
  writer->commit();

  fmt::print("{}\n", s.brief());
  for (std::size_t k = 0; k < reconstruct::kRejectReasonCount; ++k)
    fmt::print("  rejected {:<18} {}\n",
               reconstruct::to_string(static_cast<reconstruct::RejectReason>(k)), s.rejected[k]);
  if (s.unsampled_lors > 0)
    fmt::print("  {} LoRs after the last complete sample were not used\n", s.unsampled_lors);
  fmt::print("wrote {} locations to {}\n", s.locations, output);
  return 0;
}

}  // namespace peptflow::cli
