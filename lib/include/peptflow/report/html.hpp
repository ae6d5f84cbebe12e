// peptflow/report/html.hpp - the outputs of `peptflow power`: report page, summary, tables.
//
// render_report: one self-contained HTML page (inline CSS and SVG, no scripts, no external
// files): the measured power against every estimator with 2-sigma error bars, the operating
// regime (fraction of critical speed, Froude number, filling degree, Mellmann regimes) next
// to what the fields show (shares of the charge in free flight, en masse, cascading), and
// per class and for the whole charge the occupancy map with the descriptors drawn on
// (equilibrium surface, centre of circulation, shoulder, toe, shell), the velocity map with
// arrows, and the cell power map (m_i g X_i omega_i, diverging colours).
//
// summary_json: machine-readable results (keys listed in README "Mill power"); numbers are
// finite or null. CSV tables: per-cell fields and the estimators per class.
//
// write_power_outputs writes everything into a directory atomically per file: every file is
// first completed under a temporary name and only then are all of them renamed into place,
// so an error leaves no half-written output.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "peptflow/grid/eulerian.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/report/cells.hpp"

namespace peptflow::report {

/// An extra figure for the report, e.g. the reconstruction's speed-against-error plot that
/// `peptflow bench --svg` writes.
struct ReportFigure {
  std::string title;
  std::string svg;  ///< one complete <svg> element (anything before "<svg" is dropped)
};

/// Reads an SVG file as a ReportFigure; throws IoError, or InputError if it holds no <svg>.
ReportFigure read_svg_figure(const std::filesystem::path& path, const std::string& title);

/// The report page; `extra` figures go into the section "Reconstruction".
std::string render_report(const pipeline::ExperimentResult& result,
                          const std::vector<ReportFigure>& extra = {});

/// summary.json text.
std::string summary_json(const pipeline::ExperimentResult& result);

/// CSV of the estimators: estimator, class ("total" for the sum), power_W, stderr_W,
/// then the measured power and its standard error on a row of its own.
std::string estimators_csv(const pipeline::ExperimentResult& result);

/// Writes summary.json, report.html, estimators.csv and cells.csv into `outdir` (created if
/// missing). Returns the paths written.
std::vector<std::filesystem::path> write_power_outputs(const pipeline::ExperimentResult& result,
                                                       const std::filesystem::path& outdir,
                                                       const std::vector<ReportFigure>& extra = {});

}  // namespace peptflow::report
