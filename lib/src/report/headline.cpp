// What the power report leads with; see headline.hpp.
#include "report/headline.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <limits>

#include "peptflow/core/error.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "peptflow/report/svg.hpp"

namespace peptflow::report {
namespace {

using power::Estimator;
using power::kEstimators;

std::size_t idx(Estimator e) { return static_cast<std::size_t>(e); }

bool computed(const pipeline::ExperimentResult& r, Estimator e) {
  return r.power.has_velocity || e == Estimator::lever_arm;
}

std::string w3(double v) { return fmt::format("{:.3f}", v); }

/// "1.234 ± 0.056" with the 95 % interval, or "not determined".
std::string with_error(const power::Estimate& e) {
  if (!e.determined) return w3(e.value_w) + " (error not determined)";
  return fmt::format("{} &plusmn; {}", w3(e.value_w), w3(power::interval95_w(e)));
}

std::string dof_text(const power::Estimate& e) {
  if (!e.determined) return "&ndash;";
  if (std::isinf(e.dof)) return "&infin;";
  return fmt::format("{:.1f}", e.dof);
}

/// Charge X_cm (mm) from a lever-arm power P = Omega g M X_cm.
double x_cm_mm(const pipeline::ExperimentResult& r, double p_w, double mass_kg) {
  return 1e3 * p_w / (r.omega_rad_s * r.config.power.g * mass_kg);
}

}  // namespace

const std::vector<DemRatio>& dem_ratios() {
  // All beads, LIGGGHTS lab mill (docs/dem-validation.csv, column `ratio`).
  static const std::vector<DemRatio> t{
      {Estimator::cellwise_all, 0.2509, 0.2254, 0.2306},
      {Estimator::cellwise_rising, 0.6082, 0.5432, 0.5077},
      {Estimator::cellwise_en_masse, 0.3693, 0.2691, 0.1343},
      {Estimator::lever_arm, 1.0007, 1.0005, 1.0008},
      {Estimator::energy, 0.5759, 0.5062, 0.4729},
  };
  return t;
}

double nearest_dem_ratio(Estimator e, double f) {
  const DemRatio& d = dem_ratios()[idx(e)];
  if (f < 0.6) return d.at50;
  return f < 0.8 ? d.at70 : d.at90;
}

std::string what_it_measures(Estimator e) {
  switch (e) {
    case Estimator::cellwise_all:
      return "\u03a3 m g X \u03c9 over every cell: the lever arm for a rigid charge; the "
             "cascade's negative \u03c9 cancels most of it in a real one.";
    case Estimator::cellwise_rising:
      return "the sum over the rising cells (V_y > 0): since X\u03c9 = V_y \u2212 V_r sin "
             "\u03b8, within 2 % the rate at which the rising charge gains potential energy, "
             "not the shell power.";
    case Estimator::cellwise_en_masse:
      return "the sum over cells turning with the shell (|\u03c9 \u2212 \u03a9| \u2264 15 %): "
             "Morrell's rising annulus; few cells qualify when the rising charge shears.";
    case Estimator::lever_arm:
      return "P = \u03a9 g M X_cm: the torque the shell (with its end walls) must supply to "
             "hold the charge's centre of mass off the axis; exact in steady state, needs no "
             "velocities.";
    case Estimator::energy:
      return "potential-energy gain of the rising charge plus the kinetic energy it is "
             "given; misses the energy dissipated inside the rising charge.";
  }
  return "";
}

std::vector<power::ClassicalModel> classical_for(const pipeline::ExperimentResult& r) {
  power::ClassicalInputs in;
  in.mill_diameter_m = 1e-3 * r.config.mill.diameter_mm;
  in.mill_length_m = 1e-3 * r.config.mill.length_mm;
  in.speed_rad_s = r.omega_rad_s;
  in.charge_mass_kg = r.charge_mass_kg;
  in.bulk_density_kg_m3 = r.config.bulk_density_kg_m3;
  in.fraction_of_critical = r.regime.fraction_of_critical;
  in.g = r.config.power.g;
  if (r.charge_descriptors && r.charge_descriptors->has_contact_arc) {
    in.shoulder_theta = r.charge_descriptors->shoulder_theta;
    in.toe_theta = r.charge_descriptors->toe_theta;
  }
  if (r.state) in.free_flight_fraction = r.state->free_flight;
  try {
    return power::classical_models(in);
  } catch (const OptionError&) {
    return {};
  }
}

bool agrees_t(const pipeline::ExperimentResult& r, Estimator e) {
  const power::Estimate& p = r.power[e];
  return computed(r, e) && p.determined &&
         power::in_agreement_t(p.value_w, p.stderr_w, p.dof, r.measured.net_power_w,
                               r.measured.stderr_w, r.measured_dof());
}

std::vector<std::string> headline_notes(const pipeline::ExperimentResult& r) {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < r.classes.size(); ++k) {
    const auto& c = r.classes[k];
    if (c.binned.physical_tracers == 1)
      out.push_back(fmt::format(
          "class '{}' is seen through one physical tracer: its power is that tracer's time "
          "average, and its error comes from time blocks as long as the tracer's memory; it "
          "covers only a run many memories long",
          c.name));
  }
  if (r.power.blocks < 2)
    out.push_back(
        "too few time blocks (fewer than 2 as long as the charge's memory): time blocks give no "
        "standard error; only classes with 3 or more physical tracers have one");
  for (Estimator e : kEstimators)
    if (computed(r, e) && !r.power[e].determined) {
      out.push_back(fmt::format("the standard error of {} is not determined (never read as 0 W)",
                                power::to_string(e)));
      break;
    }
  // Steadiness: the charge's X_cm in the two halves of the run (lever-arm block values).
  const std::size_t nb = r.power.blocks;
  if (nb >= 4) {
    std::vector<double> v(nb, 0.0);
    for (const auto& c : r.power.classes)
      for (std::size_t b = 0; b < nb && b < c[Estimator::lever_arm].block_values_w.size(); ++b)
        v[b] += c[Estimator::lever_arm].block_values_w[b];
    const std::size_t h = nb / 2;
    double m1 = 0.0, m2 = 0.0;
    for (std::size_t b = 0; b < nb; ++b) (b < h ? m1 : m2) += v[b];
    m1 /= static_cast<double>(h);
    m2 /= static_cast<double>(nb - h);
    double ss = 0.0;
    for (std::size_t b = 0; b < nb; ++b) ss += std::pow(v[b] - (b < h ? m1 : m2), 2);
    const double s = std::sqrt(ss / static_cast<double>(nb - 2));
    const double se =
        s * std::sqrt(1.0 / static_cast<double>(h) + 1.0 / static_cast<double>(nb - h));
    const double lim = power::t_quantile(0.95, static_cast<double>(nb - 2)) * se;
    if (std::abs(m2 - m1) > lim)
      out.push_back(fmt::format(
          "the charge is not steady: X_cm moves from {:.2f} mm in the first half of the run to "
          "{:.2f} mm in the second (more than its 95 % error of {:.2f} mm); the lever arm and "
          "every estimator assume a steady charge",
          x_cm_mm(r, m1, r.charge_mass_kg), x_cm_mm(r, m2, r.charge_mass_kg),
          x_cm_mm(r, lim, r.charge_mass_kg)));
  } else {
    out.push_back(
        "steadiness of the charge not tested (fewer than 4 time blocks to compare the halves "
        "of the run)");
  }
  return out;
}

std::string headline_html(const pipeline::ExperimentResult& r) {
  const power::Estimate& lev = r.power[kRecommended];
  std::string h = "<h2>Power draw: the lever arm (recommended)</h2>\n";
  h += fmt::format(
      "<p><b>P = &Omega; g M X<sub>cm</sub> = {} W</b> (95 % interval, {} degrees of freedom; "
      "error from {}) against the measured <b>{} &plusmn; {} W</b>: ratio {:.3f}, {}. {} In the "
      "DEM validation the lever arm is {:.3f} of the shell power at this speed.</p>\n",
      with_error(lev), dof_text(lev), power::to_string(lev.source), w3(r.measured.net_power_w),
      w3(power::t_quantile(0.95, r.measured_dof()) * r.measured.stderr_w),
      lev.value_w / r.measured.net_power_w,
      agrees_t(r, kRecommended) ? "in agreement" : "not in agreement",
      xml_escape(what_it_measures(kRecommended)),
      nearest_dem_ratio(kRecommended, r.regime.fraction_of_critical));
  h += "<table>\n<tr><th class=\"l\">class</th><th>mass (kg)</th><th>tracers</th>"
       "<th>X<sub>cm</sub> (mm)</th><th>power (W, 95 %)</th><th>std. error (W)</th>"
       "<th>dof</th><th class=\"l\">error from</th></tr>\n";
  for (std::size_t k = 0; k < r.power.classes.size(); ++k) {
    const auto& c = r.power.classes[k];
    const auto& e = c[kRecommended];
    h += fmt::format(
        "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{:.2f}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td class=\"l\">{}</td></tr>\n",
        xml_escape(c.name), c.mass_kg,
        k < r.classes.size() ? r.classes[k].binned.physical_tracers : 0,
        x_cm_mm(r, e.value_w, c.mass_kg), with_error(e), e.determined ? w3(e.stderr_w) : "&ndash;",
        dof_text(e), power::to_string(e.source));
  }
  h += fmt::format(
      "<tr><td class=\"l\"><b>total</b></td><td>{}</td><td></td><td>{:.2f}</td><td>{}</td>"
      "<td>{}</td><td>{}</td><td class=\"l\">{}</td></tr>\n</table>\n",
      r.charge_mass_kg, x_cm_mm(r, lev.value_w, r.charge_mass_kg), with_error(lev),
      lev.determined ? w3(lev.stderr_w) : "&ndash;", dof_text(lev), power::to_string(lev.source));

  if (r.power.has_velocity) {
    h += "<h3>The seed paper's method: cell-wise sums</h3>\n<p>Each cell's gravity torque "
         "times its mean angular velocity, accumulated over a set of cells. They measure "
         "parts of the charge's motion, not the shell power; the DEM ratio is what each gave "
         "against the LIGGGHTS shell torque from all beads (docs/dem-validation.md).</p>\n";
    h += "<table>\n<tr><th class=\"l\">estimator</th><th>power (W, 95 %)</th><th>ratio to "
         "measured</th><th>DEM ratio to shell power (50 / 70 / 90 % crit.)</th><th "
         "class=\"l\">what it measures</th></tr>\n";
    for (Estimator e : kEstimators) {
      if (e == kRecommended) continue;
      const DemRatio& d = dem_ratios()[idx(e)];
      h += fmt::format(
          "<tr><td class=\"l\">{}</td><td>{}</td><td>{:.3f}</td><td>{:.2f} / {:.2f} / "
          "{:.2f}</td><td class=\"l\">{}</td></tr>\n",
          power::to_string(e), with_error(r.power[e]), r.power[e].value_w / r.measured.net_power_w,
          d.at50, d.at70, d.at90, xml_escape(what_it_measures(e)));
    }
    h += "</table>\n";
  }
  const auto models = classical_for(r);
  if (!models.empty()) {
    h += "<h3>Classical models on the measured charge</h3>\n<table>\n<tr><th "
         "class=\"l\">model</th><th>power (W)</th><th>ratio to measured</th><th "
         "class=\"l\">equation</th><th class=\"l\">source</th></tr>\n";
    for (const auto& m : models)
      h += fmt::format(
          "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td class=\"l\">{}</td><td "
          "class=\"l\">{}</td></tr>\n",
          xml_escape(m.label), m.power_w ? w3(*m.power_w) : "&ndash;",
          m.power_w ? fmt::format("{:.3f}", *m.power_w / r.measured.net_power_w)
                    : xml_escape(m.missing),
          xml_escape(m.equation), xml_escape(m.source));
    h += "</table>\n";
  }
  const auto notes = headline_notes(r);
  if (!notes.empty()) {
    h += "<ul class=\"notes\">\n";
    for (const auto& n : notes) h += "<li>" + xml_escape(n) + "</li>\n";
    h += "</ul>\n";
  }
  return h;
}

void error_model_json(JsonWriter& j, const pipeline::ExperimentResult& r) {
  j.key("error_model").begin_object();
  j.key("interval")
      .value(
          "interval95_W = t_{0.975,dof} * stderr_W (Student t with the estimate's degrees of "
          "freedom); every +- of report.html is this 95 % interval, 2 sigma only for many dof");
  j.key("sources").value(
      "blocks: sd(block values)/sqrt(B), B - 1 dof, blocks >= 4 class memories long; tracers: "
      "jackknife over the physical tracers (>= 3), n - 1 dof; none: not determined (null)");
  j.key("totals").value("classes in quadrature, dof by Welch-Satterthwaite");
  j.key("agreement")
      .value(
          "|P - P_measured| < t_{0.975,nu} sqrt(se^2 + se_measured^2), nu by "
          "Welch-Satterthwaite");
  j.key("blocks").value(static_cast<std::uint64_t>(r.power.blocks));
  j.key("memory_blocks").value(power::kMemoryBlocks);
  j.key("measured_dof").value(r.measured_dof());
  j.key("classes").begin_object();
  for (std::size_t k = 0; k < r.classes.size() && k < r.power.classes.size(); ++k) {
    const auto& c = r.classes[k];
    const power::Estimate& lev = r.power.classes[k][kRecommended];
    j.key(c.name).begin_object();
    if (c.memory_ms)
      j.key("memory_s").value(1e-3 * *c.memory_ms);
    else
      j.key("memory_s").null();
    j.key("block_s").value(1e-3 * c.binned.block_ms);
    j.key("error_source").value(power::to_string(lev.source));
    if (lev.determined && !std::isinf(lev.dof))
      j.key("dof").value(lev.dof);
    else
      j.key("dof").null();
    const bool jack = lev.source == power::ErrorSource::tracers;
    j.key("jackknife_groups").value(jack ? static_cast<std::uint64_t>(lev.dof + 1.5) : 0);
    j.end_object();
  }
  j.end_object();
  j.end_object();
}

void interval_json(JsonWriter& j, const power::Estimate& e, bool computed) {
  if (computed && e.determined) {
    j.key("interval95_W").value(power::interval95_w(e));
    if (std::isinf(e.dof))
      j.key("dof").null();
    else
      j.key("dof").value(e.dof);
  } else {
    j.key("interval95_W").null();
    j.key("dof").null();
  }
}

void headline_json(JsonWriter& j, const pipeline::ExperimentResult& r) {
  error_model_json(j, r);
  j.key("recommended").value(power::to_string(kRecommended));
  j.key("headline").begin_object();
  for (Estimator e : kEstimators) {
    const power::Estimate& p = r.power[e];
    j.key(power::to_string(e)).begin_object();
    const bool ok = computed(r, e);
    j.key("error_determined").value(ok && p.determined);
    interval_json(j, p, ok);
    j.key("error_source").value(power::to_string(p.source));
    j.key("agrees_t").value(agrees_t(r, e));
    j.key("dem_ratio_to_shell_power").value(nearest_dem_ratio(e, r.regime.fraction_of_critical));
    j.key("measures").value(what_it_measures(e));
    j.end_object();
  }
  j.end_object();
  j.key("classical").begin_array();
  for (const auto& m : classical_for(r)) {
    j.begin_object();
    j.key("name").value(m.name);
    j.key("label").value(m.label);
    if (m.power_w) {
      j.key("power_W").value(*m.power_w);
      j.key("ratio_to_measured").value(*m.power_w / r.measured.net_power_w);
    } else {
      j.key("power_W").null();
      j.key("ratio_to_measured").null();
      j.key("missing").value(m.missing);
    }
    j.key("equation").value(m.equation);
    j.key("source").value(m.source);
    j.end_object();
  }
  j.end_array();
  j.key("headline_notes").begin_array();
  for (const auto& n : headline_notes(r)) j.value(n);
  j.end_array();
}

std::string classical_csv_rows(const pipeline::ExperimentResult& r) {
  std::string out;
  for (const auto& m : classical_for(r))
    if (m.power_w) out += fmt::format("model:{},total,{:.6g},,,,,model\n", m.name, *m.power_w);
  return out;
}

}  // namespace peptflow::report
