// The report leads with the lever arm (recommended), then the seed paper's cell-wise sums with
// their DEM ratios, then the classical models; its notes say what limits the numbers.
#include "report/headline.hpp"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <charconv>
#include <cmath>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "peptflow/report/html.hpp"

using namespace peptflow;
using power::Estimator;

namespace {
const pipeline::ExperimentResult& mill_run() {
  static const pipeline::ExperimentResult r =
      pipeline::run_experiment(config::load_experiment(PEPTFLOW_DATA_DIR "/mill/experiment.ini"));
  return r;
}

bool has_note(const std::vector<std::string>& notes, const std::string& what) {
  for (const auto& n : notes)
    if (n.find(what) != std::string::npos) return true;
  return false;
}
}  // namespace

TEST_CASE("report: the lever arm leads, the cell-wise sums follow with their DEM ratios",
          "[report][headline]") {
  const auto& r = mill_run();
  const std::string h = report::render_report(r);
  const auto lead = h.find("the lever arm (recommended)");
  const auto seed = h.find("The seed paper's method: cell-wise sums");
  const auto classical = h.find("Classical models on the measured charge");
  const auto all = h.find("<h2>Measured and estimated power</h2>");
  REQUIRE(lead != std::string::npos);
  REQUIRE(seed != std::string::npos);
  REQUIRE(classical != std::string::npos);
  CHECK(lead < seed);
  CHECK(seed < classical);
  CHECK(classical < all);
  // The cell-wise rows carry the DEM ratios of docs/dem-validation.csv (cellwise_rising from all
  // beads at 50/70/90 % of critical: 0.608, 0.543, 0.508) and one line on what they measure.
  CHECK(h.find("0.61 / 0.54 / 0.51") != std::string::npos);
  CHECK(h.find("gains potential energy") != std::string::npos);
  // The per-class lever-arm table: X_cm = P / (Omega g M) of each class (truth.json, over
  // the 27 whole revolutions: 38.60 and 43.52 mm; the binned paths are within 0.1 mm of it).
  CHECK(h.find("<td>38.5") != std::string::npos);
  CHECK(h.find("<td>43.5") != std::string::npos);

  const std::string j = report::summary_json(r);
  CHECK(j.find("\"recommended\": \"lever_arm\"") != std::string::npos);
  CHECK(j.find("\"hogg_fuerstenau\"") != std::string::npos);
  // Classical rows: ratio = model power / measured power.
  const auto models = report::classical_for(r);
  REQUIRE(models.size() == 3);
  for (const auto& m : models) {
    REQUIRE(m.power_w);
    CHECK(*m.power_w > 0.0);
  }
  const std::string csv = report::estimators_csv(r);
  CHECK(csv.find("model:morrell_c,total,") != std::string::npos);
  CHECK(csv.find("estimator,class,power_W,stderr_W,agrees,dof,interval95_W,error_source") == 0);
  // The 95 % interval of the lever arm uses the t quantile of its degrees of freedom.
  const power::Estimate& lev = r.power[Estimator::lever_arm];
  REQUIRE(lev.determined);
  CHECK(power::interval95_w(lev) ==
        Approx(power::t_quantile(0.95, lev.dof) * lev.stderr_w).epsilon(1e-12));
  CHECK(report::agrees_t(r, Estimator::lever_arm));
  // Every +- of the report is that interval, never 2 sigma; summary.json names the error model.
  CHECK(h.find("2&sigma; combined") == std::string::npos);
  CHECK(h.find(fmt::format("{:.3f}", power::interval95_w(lev))) != std::string::npos);
  CHECK(j.find("\"error_model\"") != std::string::npos);
  CHECK(j.find("\"memory_blocks\": 4") != std::string::npos);
  CHECK(j.find(fmt::format("\"error_source\": \"{}\"", power::to_string(lev.source))) !=
        std::string::npos);
  // summary.json gives the 95 % half-width (and dof) of the measurement and of each class too,
  // for the campaign report's bars.
  auto num = [](double v) {
    char b[32];
    const auto e = std::to_chars(b, b + sizeof b, v);
    return std::string(b, e.ptr);
  };
  const double um = power::t_quantile(0.95, r.measured_dof()) * r.measured.stderr_w;
  CHECK(j.find("\"interval95_W\": " + num(um)) != std::string::npos);
  for (const auto& c : r.power.classes) {
    REQUIRE(c[Estimator::lever_arm].determined);
    CHECK(j.find("\"interval95_W\": " + num(power::interval95_w(c[Estimator::lever_arm]))) !=
          std::string::npos);
  }
  // The agreement column is the t test's half-width.
  const double u = r.agreement_interval95_w(Estimator::lever_arm);
  CHECK(u == Approx(power::agreement_interval95_w(lev.stderr_w, lev.dof, r.measured.stderr_w,
                                                  r.measured_dof())));
  CHECK(h.find(fmt::format("<td>{:.3f}</td>", u)) != std::string::npos);
}

TEST_CASE("report: notes on one tracer, an unsteady charge and too few blocks",
          "[report][headline]") {
  pipeline::ExperimentResult r = mill_run();
  CHECK_FALSE(has_note(report::headline_notes(r), "not steady"));
  CHECK_FALSE(has_note(report::headline_notes(r), "one physical tracer"));
  r.classes[0].binned.physical_tracers = 1;
  CHECK(has_note(report::headline_notes(r), "class '3mm' is seen through one physical tracer"));
  // Ten blocks whose X_cm scatters by 1 % and drifts by 5 % between the halves.
  r.power.blocks = 10;
  for (auto& c : r.power.classes) {
    auto& e = c.estimates[static_cast<std::size_t>(Estimator::lever_arm)];
    e.block_values_w.clear();
    for (std::size_t b = 0; b < 10; ++b)
      e.block_values_w.push_back(e.value_w * (1.0 + 0.01 * (static_cast<double>(b % 3) - 1.0)) *
                                 (b < 5 ? 1.0 : 1.05));
  }
  CHECK(has_note(report::headline_notes(r), "the charge is not steady"));
  // One block: no time-block error, never a 0 W error.
  r.power.blocks = 1;
  for (auto& e : r.power.total) e.determined = false;
  const auto notes = report::headline_notes(r);
  CHECK(has_note(notes, "too few time blocks"));
  CHECK(has_note(notes, "not determined"));
  CHECK(report::render_report(r).find("error not determined") != std::string::npos);
  CHECK(report::summary_json(r).find("\"interval95_W\": null") != std::string::npos);
}
