// peptflow power CONFIG -o OUTDIR : the whole mill-power chain from an experiment file.
#include <fmt/format.h>

#include <algorithm>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/config/experiment.hpp"
#include "peptflow/core/atomic_file.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/report/html.hpp"

namespace peptflow::cli {

int run_power(const std::vector<std::string>& args) {
  std::string config_path, outdir;
  std::vector<std::string> bench_svgs;
  bool no_bench = false;
  po::options_description visible("options");
  visible.add_options()("output,o", po::value(&outdir)->required(),
                        "output directory (created; summary.json, report.html, *.csv)");
  visible.add_options()("bench-svg", po::value(&bench_svgs)->composing(),
                        "an SVG of `peptflow bench --svg` to show in the report (repeatable)");
  visible.add_options()("no-bench", po::bool_switch(&no_bench),
                        "do not run the built-in benchmark for the report's speed-against-error "
                        "figure (run when a class was reconstructed from LoRs and no --bench-svg "
                        "is given)");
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
      "and cells.csv. Nothing is written if any stage fails. When a class was\n"
      "reconstructed from LoRs (a LoR recording or virtual PEPT), a small built-in\n"
      "benchmark (the standard scene of `peptflow bench`, 100,000 LoRs, a few seconds)\n"
      "puts the reconstruction's speed-against-error figure in the report; --bench-svg\n"
      "shows a figure made by `peptflow bench --svg` instead, --no-bench skips it.",
      visible, hidden, pos, args);

  const config::ExperimentConfig cfg = config::load_experiment(config_path);
  // Before the long run: no output may replace an input or a read-only file.
  for (const char* name : {"summary.json", "report.html", "estimators.csv", "cells.csv"}) {
    const std::filesystem::path out = std::filesystem::path(outdir) / name;
    refuse_overwriting_input(out, config::input_files(cfg));
    if (std::filesystem::is_directory(outdir)) check_output_path(out);
  }
  std::vector<report::ReportFigure> figures;
  for (const auto& path : bench_svgs)
    figures.push_back(report::read_svg_figure(path, "Speed against error (" + path + ")"));
  const pipeline::ExperimentResult r = pipeline::run_experiment(cfg, interrupt_flag());
  check_interrupted();
  bool reconstructed = false;
  for (const auto& c : r.classes)
    reconstructed |=
        c.source == pipeline::DataSource::lors || c.source == pipeline::DataSource::virtual_pept;
  if (reconstructed && figures.empty() && !no_bench) {
    // The standard scene with fewer LoRs (the full `peptflow bench` takes minutes): the
    // methods' relative speeds and errors at the configured sample size and around it.
    BenchSettings b;
    b.lors = 100'000;
    const std::size_t n = cfg.reconstruct.sample_size;
    b.sample_sizes = fmt::format("{},{},{}", std::max<std::size_t>(n / 2, 10), n, 2 * n);
    b.fopts = fmt::format("{}", cfg.reconstruct.birmingham.fopt);
    b.corrupt = "0.2";
    b.repeat = 1;
    b.threads = cfg.reconstruct.threads;
    figures.push_back(report::ReportFigure{
        fmt::format("Speed against error on the standard scene (built-in benchmark, {} LoRs)",
                    b.lors),
        run_benchmark(b, false).svg});
  }
  report::write_power_outputs(r, outdir, figures);

  fmt::print("measured net power: {:.3f} +- {:.3f} W ({} revolutions at {:.2f} rpm)\n",
             r.measured.net_power_w, r.measured.stderr_w, r.measured.revolutions,
             r.measured.mean_speed_rpm);
  fmt::print("{:<18} {:>12} {:>10} {:>8}\n", "estimator", "power (W)", "stderr", "agrees");
  for (power::Estimator e : power::kEstimators) {
    if (!r.power.has_velocity && e != power::Estimator::lever_arm) continue;
    const auto& est = r.power[e];
    fmt::print("{:<18} {:>12.3f} {:>10.3f} {:>8}\n", power::to_string(e), est.value_w, est.stderr_w,
               r.agrees[static_cast<std::size_t>(e)] ? "yes" : "no");
  }
  fmt::print("regime: {:.3f} of critical speed, Fr = {:.4f}, filling {:.3f}\n",
             r.regime.fraction_of_critical, r.regime.froude, r.regime.filling);
  for (const auto& n : r.notes) fmt::print("note: {}\n", n);
  fmt::print("report: {}\n", (std::filesystem::path(outdir) / "report.html").string());
  return 0;
}

}  // namespace peptflow::cli
