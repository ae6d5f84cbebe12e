// The virtual-PEPT DEM sample (data-samples/dem/small70: 30 beads per size class of a LIGGGHTS
// 0.2 m mill at 70 % of critical speed over 20 revolutions, made by
// scripts/dem/make_vpept_sample.py) against the all-bead values of the raw run that its
// truth.csv keeps (the dump of every bead is 475 MB and stays outside the repository).
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <sstream>
#include <string>
#include <tuple>

#include "peptflow/config/experiment.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using power::Estimator;

namespace {

fs::path sample_dir() { return test::data_dir() / "dem" / "small70"; }

struct Truth {
  double power_w = NAN, stderr_w = NAN;
};

/// truth.csv: source,estimator,class,power_W,stderr_W -> {(source, estimator, class): value}.
const std::map<std::tuple<std::string, std::string, std::string>, Truth>& truth_table() {
  static const auto table = [] {
    std::map<std::tuple<std::string, std::string, std::string>, Truth> t;
    std::ifstream in(sample_dir() / "truth.csv");
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::stringstream ss(line);
      std::string src, est, cls, p, se;
      std::getline(ss, src, ',');
      std::getline(ss, est, ',');
      std::getline(ss, cls, ',');
      std::getline(ss, p, ',');
      std::getline(ss, se, ',');
      t[{src, est, cls}] = Truth{std::stod(p), std::stod(se)};
    }
    return t;
  }();
  return table;
}

Truth truth(const std::string& src, Estimator e, const std::string& cls = "total") {
  const auto& t = truth_table();
  const auto it = t.find({src, std::string(power::to_string(e)), cls});
  REQUIRE(it != t.end());
  return it->second;
}

double dem_shell_w(const std::string& cls = "total") {
  const auto& t = truth_table();
  const auto it = t.find({"dem_shell", "measured", cls});
  REQUIRE(it != t.end());
  return it->second.power_w;
}

/// The sample's experiment (virtual PEPT) or the same beads' exact DEM paths and velocities.
const pipeline::ExperimentResult& run(bool virtual_pept) {
  static std::map<bool, pipeline::ExperimentResult> cache;
  auto it = cache.find(virtual_pept);
  if (it != cache.end()) return it->second;
  std::ifstream in(sample_dir() / "experiment.ini");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!virtual_pept)
    for (std::size_t at; (at = text.find("virtual_pept = true")) != std::string::npos;)
      text.replace(at, 19, "virtual_pept = false");
  return cache
      .emplace(virtual_pept, pipeline::run_experiment(
                                 config::parse_experiment(text, sample_dir() / "experiment.ini")))
      .first->second;
}

constexpr Estimator kVelocitySums[] = {Estimator::cellwise_all, Estimator::cellwise_rising,
                                       Estimator::cellwise_en_masse, Estimator::energy};

}  // namespace

TEST_CASE("DEM vPEPT sample: the torque log and truth file are the run's", "[dem][sample]") {
  const auto& r = run(false);
  // The sample's torque log is the run's (1 ms block means over the same 20 revolutions).
  CHECK(r.measured.revolutions == 20);
  CHECK(r.measured.net_power_w == Approx(dem_shell_w()).epsilon(1e-5));
  // Each class's share from its own copy of the shell mesh: the copies carry every contact
  // once, so the classes add up to the shell (the logs' rounding: 1e-4).
  CHECK(dem_shell_w("3mm") + dem_shell_w("4mm") + dem_shell_w("5mm") ==
        Approx(dem_shell_w()).epsilon(1e-4));
  // All beads: the lever arm is exact in steady state (0.1 % at every validated speed).
  CHECK(truth("all_beads", Estimator::lever_arm).power_w == Approx(dem_shell_w()).epsilon(0.002));
  // The sample's beads are the truth file's: their exact paths give its same_beads values to
  // the sample's rounding (0.1 mm, 1 mm/s: far below a cell's 6.7 mm or a 0.1 m/s velocity).
  for (const Estimator e :
       {Estimator::cellwise_all, Estimator::cellwise_rising, Estimator::cellwise_en_masse,
        Estimator::lever_arm, Estimator::energy}) {
    INFO(power::to_string(e) << ": " << r.power[e].value_w);
    CHECK(r.power[e].value_w == Approx(truth("same_beads", e).power_w).epsilon(0.003));
  }
}

TEST_CASE("DEM vPEPT sample: velocity sums within 5 % of every bead's", "[dem][sample]") {
  const auto& v = run(true);
  const auto& exact = run(false);
  for (const auto& c : v.classes) {
    CHECK(c.source == pipeline::DataSource::virtual_pept);
    CHECK(c.binned.tracers == 30);
  }
  // The lever arm (no velocities) agrees with the DEM shell power (t test, Welch dof).
  CHECK(v.agrees[static_cast<std::size_t>(Estimator::lever_arm)]);
  CHECK(v.power[Estimator::lever_arm].value_w == Approx(dem_shell_w()).epsilon(0.02));
  for (const Estimator e : kVelocitySums) {
    const power::Estimate& est = v.power[e];
    const Truth all = truth("all_beads", e);
    const double rel = est.value_w / all.power_w - 1.0;
    INFO(power::to_string(e) << ": virtual PEPT " << est.value_w << " +- " << est.stderr_w << " W ("
                             << est.dof << " dof), all beads " << all.power_w
                             << " W, exact paths of the same beads " << exact.power[e].value_w
                             << " W; " << 100.0 * rel << " %");
    REQUIRE(est.determined);
    // The target. What separates 90 beads from all 3,275 is their sampling of the
    // charge's layers: the jackknife over the beads gives 1.8-4.0 % (rising and energy
    // 1.8-1.9 %: 5 % is 2.6-2.7 standard errors; all and en_masse 3.6-4.0 %).
    CHECK(std::abs(rel) < 0.05);
    // ... and within the 95 % interval the chain states (t quantile of its dof).
    CHECK(std::abs(est.value_w - all.power_w) < power::interval95_w(est));
    // The velocity chain alone: against the exact paths of the same beads. At 150
    // locations/s the window of 1/20 revolution (45 ms, 18 degrees) holds 6-7 locations; the
    // quadratic fit's bias over such an arc is a fraction of a per cent, and the en-masse
    // test (|omega - Omega| < 0.15 Omega) moves cells at its edge (measured 0.1-1.2 %).
    CHECK(est.value_w == Approx(exact.power[e].value_w).epsilon(0.02));
    for (const auto& c : v.power.classes) {
      const auto& ec = *std::find_if(exact.power.classes.begin(), exact.power.classes.end(),
                                     [&](const auto& x) { return x.name == c.name; });
      INFO(c.name << ": " << c[e].value_w << " W, exact paths " << ec[e].value_w << " W");
      CHECK(c[e].value_w == Approx(ec[e].value_w).epsilon(0.03));
    }
  }
}
