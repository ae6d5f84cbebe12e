// peptflow bin CONFIG -o FIELDS.csv : the Eulerian cell fields of every size class.
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/experiment.hpp"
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
      "bin", "CONFIG -o FIELDS.(csv|h5)",
      "Reads (reconstructs, tracks) each size class of an experiment file, transforms it\n"
      "into the mill frame and writes the time-weighted Eulerian fields of every cell:\n"
      "class,cell,ir,it,x_mm,y_mm,area_mm2,f,mass_kg,vx,vy,vz,vt,vr,speed,omega,samples,passes.\n"
      "No torque log is needed. HDF5: one group per class under /fields, one dataset per\n"
      "quantity (see report/html.hpp).",
      visible, hidden, pos, args);
  const auto ext = std::filesystem::path(output).extension();
  if (ext != ".csv" && ext != ".h5" && ext != ".hdf5")
    throw UsageError{"--output: 'bin' writes .csv or .h5 (got '" + output + "')"};

  const config::ExperimentConfig cfg = config::load_experiment(config_path);
  refuse_overwriting_input(output, config::input_files(cfg));  // before the long run
  check_output_path(output);
  std::vector<grid::BinnedClass> binned;
  for (const auto& cls : cfg.classes) {
    const LocationBatch traj =
        power::class_trajectories(cfg, cls, nullptr, nullptr, interrupt_flag());
    binned.push_back(grid::bin_class(traj, cfg.grid, cfg.blocks));
  }
  std::vector<report::NamedGrid> grids;
  for (std::size_t k = 0; k < cfg.classes.size(); ++k)
    grids.push_back(report::NamedGrid{cfg.classes[k].name, &binned[k].total, cfg.classes[k].mass_kg,
                                      0.0, cfg.power.g});
  check_interrupted();
  if (ext == ".csv")
    write_file_atomic(output, report::cell_fields_csv(grids));
  else
    report::write_cell_fields_hdf5(grids, output);
  for (std::size_t k = 0; k < cfg.classes.size(); ++k)
    fmt::print("{}: {} tracers, {:.1f} s observed, {:.4f} outside the mill\n", cfg.classes[k].name,
               binned[k].tracers, binned[k].total.observed_time_s(),
               binned[k].total.fraction_outside());
  fmt::print("fields: {}\n", output);
  return 0;
}

}  // namespace peptflow::cli
