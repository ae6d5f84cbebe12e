// report/headline.hpp (private) - what the power report leads with: the recommended estimator
// (the lever arm) with its per-class table, the seed paper's cell-wise sums with their
// DEM-measured ratio to the shell power, the classical models beside the measurement, and
// the notes on what limits the numbers (one physical tracer, an unsteady charge, too few
// blocks, errors not determined). Used by html.cpp for report.html, summary.json and
// estimators.csv.
#pragma once

#include <string>
#include <vector>

#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/power/classical.hpp"
#include "peptflow/report/json.hpp"

namespace peptflow::report {

/// The estimator the report recommends and leads with.
inline constexpr power::Estimator kRecommended = power::Estimator::lever_arm;

/// Ratio of an estimator to the DEM shell power from all beads at 50, 70 and 90 % of
/// critical speed (docs/dem-validation.csv, scripts/dem/validate.py).
struct DemRatio {
  power::Estimator estimator;
  double at50, at70, at90;
};
/// The validated ratios, one per estimator (kEstimators order).
const std::vector<DemRatio>& dem_ratios();
/// The DEM ratio at the validated speed nearest to `fraction_of_critical`.
double nearest_dem_ratio(power::Estimator e, double fraction_of_critical);
/// One line: what the estimator measures.
std::string what_it_measures(power::Estimator e);

/// The classical models on this run's measured charge (power/classical.hpp); empty if the
/// inputs are unusable (e.g. a filling outside (0, 1)).
std::vector<power::ClassicalModel> classical_for(const pipeline::ExperimentResult& r);

/// Notes on what limits the numbers, for the report and summary.json.
std::vector<std::string> headline_notes(const pipeline::ExperimentResult& r);

/// Agreement of estimator e with the measurement by the t test (power/uncertainty.hpp).
bool agrees_t(const pipeline::ExperimentResult& r, power::Estimator e);

/// The HTML section that opens the report.
std::string headline_html(const pipeline::ExperimentResult& r);

/// Adds "interval95_W" (t_{0.975,dof} se) and "dof" of `e` to an open JSON object: both null
/// where the error is not determined (or `computed` is false), dof null when exact (infinite).
void interval_json(JsonWriter& j, const power::Estimate& e, bool computed = true);

/// Adds "error_model" to an open JSON object: what the intervals are (t_{0.975,dof} se), where
/// the errors come from, the blocks, each class's memory, block length, error source and dof.
void error_model_json(JsonWriter& j, const pipeline::ExperimentResult& r);

/// Adds "error_model", "recommended", "headline" (per-estimator dof, 95 % interval, error source, t
/// agreement, DEM ratio), "classical" and "headline_notes" to an open JSON object.
void headline_json(JsonWriter& j, const pipeline::ExperimentResult& r);

/// Rows of estimators.csv for the classical models (estimator "model:NAME", class "total").
std::string classical_csv_rows(const pipeline::ExperimentResult& r);

}  // namespace peptflow::report
