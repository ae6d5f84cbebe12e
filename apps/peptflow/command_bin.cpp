// peptflow bin CONFIG -o FIELDS.csv : the Eulerian cell fields of every size class
// (or, with -o X.partial, the binned sums that `peptflow merge` adds up).
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/grid/partial.hpp"
#include "peptflow/pipeline/classes.hpp"
#include "peptflow/report/html.hpp"

namespace peptflow::cli {

int run_bin(const std::vector<std::string>& args) {
  std::string config_path, output;
  po::options_description visible("options");
  visible.add_options()("output,o", po::value(&output)->required(), "output file: .csv or .h5");
  po::options_description hidden;
  hidden.add_options()("config", po::value(&config_path)->required(), "experiment file");
  po::positional_options_description pos;
  pos.add("config", 1);
  parse_command_line(
      "bin", "CONFIG -o FIELDS.(csv|h5|partial)",
      "Reads (reconstructs, tracks) each size class of an experiment file, transforms it\n"
      "into the mill frame and writes the time-weighted Eulerian fields of every cell:\n"
      "class,cell,ir,it,x_mm,y_mm,area_mm2,f,mass_kg,vx,vy,vz,vt,vr,speed,omega,samples,passes.\n"
      "No torque log is needed. HDF5: one group per class under /fields, one dataset per\n"
      "column, the same names (docs/cells.md). .partial: the binned sums of every class and time\n"
      "block with their provenance, which `peptflow merge` adds up (docs/campaigns.md).",
      visible, hidden, pos, args);
  const auto ext = std::filesystem::path(output).extension();
  if (ext != ".csv" && ext != ".h5" && ext != ".hdf5" && ext != ".partial")
    throw UsageError{"--output: 'bin' writes .csv, .h5 or .partial (got '" + output + "')"};

  const config::ExperimentConfig cfg = config::load_experiment(config_path);
  refuse_overwriting_input(output, config::input_files(cfg));  // before the long run
  check_output_path(output);
  // The blocks' time line is the analysed span ([time] begin/end), as in `peptflow power`, so
  // partial results of experiments with the same span line up.
  pipeline::BinOptions bo;
  bo.blocks = pipeline::experiment_blocks(cfg);
  const std::vector<pipeline::ClassRun> runs = pipeline::bin_classes(cfg, bo, interrupt_flag());
  if (ext == ".partial") {
    grid::Partial partial;
    partial.provenance.push_back(fmt::format("peptflow {} bin {}", version(),
                                             std::filesystem::absolute(config_path).string()));
    for (const auto& run : runs) partial.classes.push_back({run.name, run.mass_kg, run.binned});
    check_interrupted();
    write_file_atomic(output, grid::partial_to_text(partial));
    fmt::print("partial result: {}\n", output);
    return 0;
  }
  std::vector<report::NamedGrid> grids;
  for (const auto& run : runs)
    grids.push_back(report::NamedGrid{run.name, &run.binned.total, run.mass_kg, 0.0, cfg.power.g});
  check_interrupted();
  if (ext == ".csv")
    write_file_atomic(output, report::cell_fields_csv(grids));
  else
    report::write_cell_fields_hdf5(grids, output);
  for (const auto& run : runs)
    fmt::print("{}: {} tracers, {:.1f} s observed, {:.4f} outside the mill\n", run.name,
               run.binned.tracers, run.binned.total.observed_time_s(),
               run.binned.total.fraction_outside());
  fmt::print("fields: {}\n", output);
  return 0;
}

}  // namespace peptflow::cli
