// peptflow export-vtk : trajectories and Eulerian grids as VTK XML files for ParaView.
//
//   peptflow export-vtk --trajectories TRACKS.csv -o tracks.vtp   (any location file)
//   peptflow export-vtk --config experiment.ini -o OUTDIR         (grid.vtu + one .vtp per class)
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/pipeline/classes.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/report/vtk.hpp"

namespace peptflow::cli {

int run_export_vtk(const std::vector<std::string>& args) {
  std::string trajectories, config_path, output;
  std::size_t arc_segments = report::VtkGridOptions{}.arc_segments;
  po::options_description visible("options");
  visible.add_options()("trajectories", po::value(&trajectories),
                        "location/trajectory file (CSV, HDF5) -> one .vtp (-o FILE.vtp)");
  visible.add_options()("config", po::value(&config_path),
                        "experiment file -> OUTDIR/grid.vtu and OUTDIR/trajectories_CLASS.vtp");
  visible.add_options()("output,o", po::value(&output)->required(),
                        "output .vtp file or directory");
  visible.add_options()("arc-segments", po::value(&arc_segments)->default_value(arc_segments),
                        "straight segments per arc of a polar cell");
  po::options_description hidden;
  po::positional_options_description pos;
  parse_command_line(
      "export-vtk", "(--trajectories FILE -o OUT.vtp | --config CONFIG -o OUTDIR)",
      "Writes VTK XML files that ParaView opens (README \"Open it in ParaView\").\n"
      "--trajectories: one polyline per tracer with point data time (ms), tracer, error,\n"
      "velocity and speed (m/s, when the file has vx, vy, vz).\n"
      "--config: reads and tracks every size class as `peptflow bin` does and writes\n"
      "OUTDIR/grid.vtu (mill frame, Z = 0 plane; cell data CLASS_COLUMN for the columns of\n"
      "cells.csv, e.g. CLASS_f, _omega, _mass_kg, with a constant [mill] speed _cell_power_W,\n"
      "and CLASS_velocity) and\n"
      "OUTDIR/trajectories_CLASS.vtp (mill frame).",
      visible, hidden, pos, args);
  if (trajectories.empty() == config_path.empty())
    throw UsageError{"give exactly one of --trajectories and --config"};
  report::VtkGridOptions vo;
  vo.arc_segments = arc_segments;
  try {
    vo.validate();
  } catch (const OptionError& e) {
    throw OptionError("--arc-segments", e.reason());
  }

  if (!trajectories.empty()) {
    if (std::filesystem::path(output).extension() != ".vtp")
      throw UsageError{"--output: trajectories are written as .vtp (got '" + output + "')"};
    const LocationBatch b = io::read_all_locations({trajectories});
    report::write_trajectories_vtp(b, output);
    fmt::print("{} points -> {}\n", b.size(), output);
    return 0;
  }

  const config::ExperimentConfig cfg = config::load_experiment(config_path);
  const double omega = cfg.speed_rpm ? power::rpm_to_rad_s(*cfg.speed_rpm) : 0.0;
  const std::filesystem::path dir(output);
  // The whole set is rendered, then written at once (core/atomic_file.hpp): a class that
  // fails leaves no part of the set, and no file replaces one of the inputs.
  std::vector<std::pair<std::filesystem::path, std::string>> files;
  std::string done;  // printed once the set is written
  pipeline::BinOptions bo;
  bo.blocks = cfg.blocks;
  bo.on_trajectories = [&](const config::ClassConfig& cls, const LocationBatch& traj) {
    files.emplace_back(dir / ("trajectories_" + cls.name + ".vtp"), report::trajectories_vtp(traj));
    done +=
        fmt::format("{}: {} points -> {}\n", cls.name, traj.size(), files.back().first.string());
  };
  const std::vector<pipeline::ClassRun> runs = pipeline::bin_classes(cfg, bo);
  std::vector<report::NamedGrid> grids;
  for (const auto& run : runs)
    grids.push_back(
        report::NamedGrid{run.name, &run.binned.total, run.mass_kg, omega, cfg.power.g});
  const auto grid_path = dir / "grid.vtu";
  files.emplace_back(grid_path, report::grids_vtu(grids, vo));
  for (const auto& f : files) refuse_overwriting_input(f.first, config::input_files(cfg));
  std::filesystem::create_directories(dir);
  write_files_atomic(files);
  fmt::print("{}", done);
  fmt::print("grid: {} cells x {} classes -> {}{}\n", runs.front().binned.total.cell_count(),
             grids.size(), grid_path.string(),
             omega > 0.0 ? "" : " (no cell power: [mill] speed is a log)");
  return 0;
}

}  // namespace peptflow::cli
