// The compact DEM sample (data-samples/dem/lab70: a LIGGGHTS 0.3 m laboratory mill at 70% of
// critical speed) against its own shell torque, with the tolerances that the validation of
// docs/dem-validation.md established (scripts/dem/validate.py on the full runs at 50, 70 and
// 90% of critical speed).
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using power::Estimator;

namespace {

fs::path sample_dir() { return test::data_dir() / "dem" / "lab70"; }

const pipeline::ExperimentResult& run(const char* ini) {
  static std::map<std::string, pipeline::ExperimentResult> cache;
  auto it = cache.find(ini);
  if (it == cache.end())
    it = cache.emplace(ini, pipeline::run_experiment(config::load_experiment(sample_dir() / ini)))
             .first;
  return it->second;
}

/// The full 70% run of the validation: shell power 1.419 +- 0.001 W over four revolutions.
constexpr double kDemPowerW = 1.419;

/// Ratio of each estimator to the DEM power in the validation at 70% of critical speed
/// (docs/dem-validation.md), all beads of the full run and virtual PEPT of every candidate.
struct Expected {
  Estimator e;
  double ratio_all, ratio_vpept;
  /// Scatter (W) between single-tracer experiments (one bead per class) in the validation
  /// at 70%: the standard deviation of 5 such experiments.
  double single_tracer_sd_w;
};
constexpr Expected kExpected[] = {
    {Estimator::cellwise_all, 0.225, 0.182, 0.109},
    {Estimator::cellwise_rising, 0.543, 0.422, 0.137},
    {Estimator::cellwise_en_masse, 0.269, 0.067, 0.093},
    {Estimator::lever_arm, 1.000, 1.000,
     0.291},  // exact: 1 (the pooled validation run gave 1.051 +- 0.046)
    {Estimator::energy, 0.506, 0.415, 0.130},
};

}  // namespace

TEST_CASE("DEM sample: the measured power is the shell torque of the full run", "[dem][sample]") {
  const auto& r = run("all_particles.ini");
  INFO("measured " << r.measured.net_power_w << " +- " << r.measured.stderr_w << " W");
  // The sample keeps the torque log of 1.5..5.9 s: the same whole revolutions as the full run.
  CHECK(r.measured.revolutions >= 3);
  CHECK(std::abs(r.measured.net_power_w - kDemPowerW) < 0.005);
  CHECK(r.regime.fraction_of_critical == Approx(0.70).margin(0.005));
}

TEST_CASE(
    "DEM sample, all beads: lever arm equals the shell power, the other estimators keep the "
    "validated bias",
    "[dem][sample]") {
  const auto& r = run("all_particles.ini");
  const double p_dem = r.measured.net_power_w;
  for (const Expected& x : kExpected) {
    const auto& est = r.power[x.e];
    INFO(power::to_string(x.e) << ": " << est.value_w << " +- " << est.stderr_w << " W, ratio "
                               << est.value_w / p_dem << " (validation " << x.ratio_all << ")");
    if (x.e == Estimator::lever_arm) {
      // Exact in steady state: within 2 combined standard errors, as at every validated speed.
      CHECK(std::abs(est.value_w - p_dem) < 2.0 * r.combined_stderr_w(x.e));
      CHECK(r.agrees[static_cast<std::size_t>(x.e)]);
    } else {
      // Biased low by the physics (docs/dem-validation.md); 12 snapshots of every bead
      // reproduce the full run's ratio within 0.03 (the ratios vary by 0.05-0.1 between
      // speeds, so this also checks the sample is the 70% run).
      CHECK(std::abs(est.value_w / p_dem - x.ratio_all) < 0.03);
      CHECK_FALSE(r.agrees[static_cast<std::size_t>(x.e)]);
    }
  }
}

TEST_CASE(
    "DEM sample, virtual PEPT of three beads per class: within the single-tracer scatter of the "
    "validation",
    "[dem][sample]") {
  const auto& r = run("experiment.ini");
  const double p_dem = r.measured.net_power_w;
  for (const auto& c : r.classes) {
    CHECK(c.source == pipeline::DataSource::virtual_pept);
    CHECK(c.binned.tracers == 3);
  }
  // The same beads' exact DEM paths and velocities (virtual_pept = false).
  std::ifstream in(sample_dir() / "experiment.ini");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (std::size_t at; (at = text.find("virtual_pept = true")) != std::string::npos;)
    text.replace(at, 19, "virtual_pept = false");
  const auto exact =
      pipeline::run_experiment(config::parse_experiment(text, sample_dir() / "experiment.ini"));
  for (const Expected& x : kExpected) {
    const auto& est = r.power[x.e];
    // The bead sample: three independent beads per class, so the validation's single-tracer
    // scatter / sqrt(3), twice that for the test, around the all-bead ratio (the exact paths
    // of these 9 beads read 0.76-0.90 of all beads; docs/tracking.md). The lever arm needs no
    // velocities.
    const double tol = 2.0 * x.single_tracer_sd_w / std::sqrt(3.0);
    INFO(power::to_string(x.e) << ": " << est.value_w << " W, all beads " << x.ratio_all * p_dem
                               << " +- " << tol << " W, exact paths " << exact.power[x.e].value_w);
    if (x.e == Estimator::lever_arm) CHECK(std::abs(est.value_w - p_dem) < tol);
    // The velocities: against the exact paths of the same beads, within 5 % (the en-masse
    // sum, a threshold on omega within 15 % of Omega, within 10 %); 11 points per velocity
    // fit read them 12-60 % low.
    const double rel = x.e == Estimator::cellwise_en_masse ? 0.10 : 0.05;
    CHECK(std::abs(est.value_w - exact.power[x.e].value_w) < rel * exact.power[x.e].value_w);
  }
  // The reported standard error is honest: with three beads per class it is the scatter
  // between the beads (time blocks alone gave 0.03 W), and it matches the validation's
  // single-tracer scatter / sqrt(3) = 0.168 W within a factor of two (an estimate from 3
  // groups per class has few degrees of freedom).
  const double se = r.power[Estimator::lever_arm].stderr_w;
  const double expected_se = kExpected[3].single_tracer_sd_w / std::sqrt(3.0);
  INFO("lever arm stderr " << se << " W, validation " << expected_se << " W");
  CHECK(se > 0.5 * expected_se);
  CHECK(se < 2.0 * expected_se);
  CHECK(r.agrees[static_cast<std::size_t>(Estimator::lever_arm)]);
}
