// peptflow power CONFIG -o OUTDIR : the whole mill-power chain from an experiment file.
#include <fmt/format.h>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/power/experiment.hpp"
#include "peptflow/report/html.hpp"

namespace peptflow::cli {

int run_power(const std::vector<std::string>& args) {
  std::string config_path, outdir;
  std::vector<std::string> bench_svgs;
  po::options_description visible("options");
  visible.add_options()("output,o", po::value(&outdir)->required(),
                        "output directory (created; summary.json, report.html, *.csv)");
  visible.add_options()("bench-svg", po::value(&bench_svgs)->composing(),
                        "an SVG of `peptflow bench --svg` to show in the report (repeatable)");
  po::options_description hidden;
  hidden.add_options()("config", po::value(&config_path)->required(), "experiment file");
  po::positional_options_description pos;
  pos.add("config", 1);
  parse_command_line(
      "power", "CONFIG -o OUTDIR",
      "Runs the mill-power chain of an experiment file (README \"Mill power\"): reads or\n"
      "reconstructs each size class, tracks, bins into the Eulerian grid, evaluates every\n"
      "power estimator with block standard errors, compares them with the net power from\n"
      "the torque log and writes OUTDIR/summary.json, OUTDIR/report.html, estimators.csv\n"
      "and cells.csv. Nothing is written if any stage fails. --bench-svg adds the\n"
      "reconstruction's speed-against-error figure made by `peptflow bench --svg`.",
      visible, hidden, pos, args);

  const config::ExperimentConfig cfg = config::load_experiment(config_path);
  std::vector<report::ReportFigure> figures;
  for (const auto& path : bench_svgs)
    figures.push_back(report::read_svg_figure(path, "Speed against error (" + path + ")"));
  const power::ExperimentResult r = power::run_experiment(cfg, interrupt_flag());
  check_interrupted();
  report::write_power_outputs(r, outdir, figures);

  fmt::print("measured net power: {:.3f} +- {:.3f} W ({} revolutions at {:.2f} rpm)\n",
             r.measured.net_power_w, r.measured.stderr_w, r.measured.revolutions,
             r.measured.mean_speed_rpm);
  fmt::print("{:<18} {:>12} {:>10} {:>8}\n", "estimator", "power (W)", "stderr", "agrees");
  for (power::Estimator e : power::kEstimators) {
    if (!r.power.has_velocity && e != power::Estimator::lever_arm) continue;
    const auto& est = r.power[e];
    fmt::print("{:<18} {:>12.3f} {:>10.3f} {:>8}\n", power::to_string(e), est.value_w,
               est.stderr_w, r.agrees[static_cast<std::size_t>(e)] ? "yes" : "no");
  }
  fmt::print("regime: {:.3f} of critical speed, Fr = {:.4f}, filling {:.3f}\n",
             r.regime.fraction_of_critical, r.regime.froude, r.regime.filling);
  for (const auto& n : r.notes) fmt::print("note: {}\n", n);
  fmt::print("report: {}\n", (std::filesystem::path(outdir) / "report.html").string());
  return 0;
}

}  // namespace peptflow::cli
