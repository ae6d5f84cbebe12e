// The synthetic sample that favours no estimator (data-samples/mill-shear, made by
// scripts/make-shear-sample.py: shear across the rising layer, a cascade that carries torque)
// against its truth file: which estimators it confirms and which it does not (docs/power.md,
// "A sample that favours no estimator").
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "test_util.hpp"

using namespace peptflow;
using power::Estimator;

namespace {
/// A top-level number of truth.json (the last occurrence of "key": value: the totals follow
/// the per-class entries).
double truth(const std::string& key) {
  std::ifstream in(test::data_dir() / "mill-shear" / "truth.json");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::regex re("\"" + key + "\": ([-0-9.eE+]+)");
  double v = NAN;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it)
    v = std::stod((*it)[1]);
  return v;
}
}  // namespace

TEST_CASE("mill-shear sample: the lever arm is confirmed, the cell-wise sums are not",
          "[power][experiment][shear]") {
  const pipeline::ExperimentResult r = pipeline::run_experiment(
      config::load_experiment(test::data_dir() / "mill-shear" / "experiment.ini"));
  const double shell = truth("shell_power_W");  // 69.552 W over the 27 whole revolutions
  const double rising_pe = truth("rising_potential_energy_rate_W");
  REQUIRE(shell > 60.0);
  REQUIRE(rising_pe > 40.0);
  // The lever arm within its 95 % interval of the truth (and within 2 %), and in agreement
  // with the torque log made from the same angular-momentum balance.
  const power::Estimate& lev = r.power[Estimator::lever_arm];
  REQUIRE(lev.determined);
  CHECK(std::abs(lev.value_w - shell) < power::interval95_w(lev));
  CHECK(lev.value_w == Approx(shell).epsilon(0.02));
  CHECK(std::abs(r.measured.net_power_w - shell) < 0.01 * shell);
  // cellwise_rising is not the shell power here (0.62 of it: the sheared rising layer turns
  // slower than the shell and the cascade's torque is left out) ...
  const double rising = r.power[Estimator::cellwise_rising].value_w;
  CHECK(rising < 0.75 * shell);
  CHECK(rising > 0.5 * shell);
  // ... but it is the rate at which the rising charge gains potential energy, to within the
  // cells where the cascade crosses the rising layer (measured 0.93; 15 % tolerance).
  CHECK(rising == Approx(rising_pe).epsilon(0.15));
  // The other velocity sums read low as well: all cells (the cascade's negative omega) and
  // the en-masse cells (few cells turn within 15 % of Omega in a sheared layer).
  CHECK(r.power[Estimator::cellwise_all].value_w < 0.6 * shell);
  CHECK(r.power[Estimator::cellwise_en_masse].value_w < 0.3 * shell);
  CHECK(r.power[Estimator::energy].value_w < 0.75 * shell);
}
