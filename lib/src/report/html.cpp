// Report page, summary.json and CSV tables of `peptflow power`.
#include "peptflow/report/html.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "peptflow/report/json.hpp"
#include "peptflow/report/svg.hpp"
#include "report/headline.hpp"

namespace peptflow::report {
namespace {

using power::Estimator;
using power::kEstimators;

constexpr double kPi = 3.14159265358979323846;

std::size_t idx(Estimator e) { return static_cast<std::size_t>(e); }

bool computed(const pipeline::ExperimentResult& r, Estimator e) {
  return r.power.has_velocity || e == Estimator::lever_arm;
}

/// Edges and values of a grid as a CellMap, values from `value(cell)`.
template <class F>
CellMap make_map(const grid::ClassGrid& g, F value) {
  const auto& o = g.options();
  CellMap m;
  std::size_t n1 = 0, n2 = 0;
  if (o.kind == grid::GridKind::polar) {
    m.kind = CellMap::Kind::polar;
    n1 = o.nr;
    n2 = o.ntheta;
    for (std::size_t i = 0; i <= n1; ++i)
      m.edges1.push_back(o.radius_mm * static_cast<double>(i) / static_cast<double>(n1));
    for (std::size_t j = 0; j <= n2; ++j)
      m.edges2.push_back(-kPi + 2 * kPi * static_cast<double>(j) / static_cast<double>(n2));
  } else {
    m.kind = CellMap::Kind::cartesian;
    n1 = o.nx;
    n2 = o.ny;
    for (std::size_t i = 0; i <= n1; ++i)
      m.edges1.push_back(-o.radius_mm +
                         2 * o.radius_mm * static_cast<double>(i) / static_cast<double>(n1));
    for (std::size_t j = 0; j <= n2; ++j)
      m.edges2.push_back(-o.radius_mm +
                         2 * o.radius_mm * static_cast<double>(j) / static_cast<double>(n2));
  }
  m.values.assign(n1 * n2, 0.0);
  m.has_value.assign(n1 * n2, false);
  for (std::size_t i = 0; i < n1; ++i)
    for (std::size_t j = 0; j < n2; ++j) {
      const std::size_t cell = g.index(i, j);
      double v = 0.0;
      if (value(cell, v)) {
        m.values[i * n2 + j] = v;
        m.has_value[i * n2 + j] = true;
      }
    }
  return m;
}

Overlay point_overlay(const char* label, const char* colour, double x_mm, double y_mm) {
  Overlay o;
  o.kind = Overlay::Kind::points;
  o.label = label;
  o.colour = colour;
  o.x = {x_mm};
  o.y = {y_mm};
  return o;
}

std::vector<Overlay> descriptor_overlays(const grid::ChargeDescriptors& d) {
  std::vector<Overlay> out;
  if (!d.equilibrium_surface.empty()) {
    Overlay eq;
    eq.kind = Overlay::Kind::polyline;
    eq.label = "equilibrium surface";
    eq.colour = "#ffffff";
    for (const auto& p : d.equilibrium_surface) {
      eq.x.push_back(p.x_mm);
      eq.y.push_back(p.y_mm);
    }
    out.push_back(eq);
  }
  if (d.centre_of_circulation)
    out.push_back(point_overlay("centre of circulation", "#ff00ff", d.centre_of_circulation->x_mm,
                                d.centre_of_circulation->y_mm));
  if (d.has_contact_arc) {
    out.push_back(point_overlay("shoulder", "#d62728", d.shoulder_x_mm, d.shoulder_y_mm));
    out.push_back(point_overlay("toe", "#1f77b4", d.toe_x_mm, d.toe_y_mm));
  }
  return out;
}

std::string maps_for(const std::string& title, const grid::ClassGrid& g, double mass_kg,
                     double gravity, const std::optional<grid::ChargeDescriptors>& d) {
  std::string html = fmt::format("<h3>{}</h3>\n<div class=\"maps\">\n", xml_escape(title));
  const double R = g.options().radius_mm;
  MapOptions mo;
  mo.circle_radius = R;
  mo.x_label = "X (mm)";
  mo.y_label = "Y (mm)";
  mo.size = 360;
  // Occupancy density (time fraction per cm^2).
  mo.title = title + ": occupancy";
  mo.value_label = "f / area (1/cm\u00b2)";
  const CellMap occ = make_map(g, [&](std::size_t c, double& v) {
    const double a = g.geometry(c).area_mm2;
    if (!(a > 0.0) || g.occupancy(c) <= 0.0) return false;
    v = g.occupancy(c) / (a / 100.0);
    return true;
  });
  html += cell_map_svg(occ, d ? descriptor_overlays(*d) : std::vector<Overlay>{}, mo);
  if (g.has_velocity()) {
    // Speed with arrows of the mean transverse velocity.
    mo.title = title + ": velocity";
    mo.value_label = "mean speed (m/s)";
    double vmax = 0.0;
    Overlay arrows;
    arrows.kind = Overlay::Kind::arrows;
    arrows.label = "mean velocity";
    arrows.colour = "#ffffff";
    for (std::size_t c = 0; c < g.cell_count(); ++c) {
      const grid::CellField f = g.field(c);
      if (!f.occupied) continue;
      vmax = std::max(vmax, std::hypot(f.vx, f.vy));
      arrows.x.push_back(f.x_mm);
      arrows.y.push_back(f.y_mm);
      arrows.u.push_back(f.vx);
      arrows.v.push_back(f.vy);
    }
    const double cell_mm = g.options().kind == grid::GridKind::polar
                               ? R / static_cast<double>(g.options().nr)
                               : 2 * R / static_cast<double>(g.options().nx);
    arrows.arrow_scale = vmax > 0.0 ? 1.6 * cell_mm / vmax : 1.0;
    const CellMap spd = make_map(g, [&](std::size_t c, double& v) {
      const grid::CellField f = g.field(c);
      if (!f.occupied) return false;
      v = f.speed;
      return true;
    });
    std::vector<Overlay> ov{arrows};
    if (d)
      for (auto& o : descriptor_overlays(*d)) ov.push_back(o);
    html += cell_map_svg(spd, ov, mo);
    // Cell power.
    mo.title = title + ": cell power";
    mo.value_label = "m g X \u03c9 (W)";
    mo.diverging = true;
    const CellMap pm = make_map(g, [&](std::size_t c, double& v) {
      if (g.occupancy(c) <= 0.0) return false;
      v = power::cell_power_w(g.field(c), mass_kg, gravity);
      return true;
    });
    html += cell_map_svg(pm, {}, mo);
  }
  html += "</div>\n";
  return html;
}

std::string fmt_w(double v) { return fmt::format("{:.3f}", v); }
/// The 95 % half-width t_{0.975, dof} se of an estimate, or "n.d." (not determined).
std::string u95(const power::Estimate& e) {
  return e.determined ? fmt_w(power::interval95_w(e)) : "n.d.";
}

std::string join_regimes(const power::OperatingRegime& r) {
  std::string s;
  for (auto m : r.regimes) s += (s.empty() ? "" : ", ") + std::string(power::to_string(m));
  return s.empty() ? "none (slipping or at rest)" : s;
}

}  // namespace

ReportFigure read_svg_figure(const std::filesystem::path& path, const std::string& title) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw IoError("open", path.string(), std::strerror(errno));
  std::string text;
  char buf[65536];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
  const bool bad = std::ferror(f) != 0;
  std::fclose(f);
  if (bad) throw IoError("read", path.string(), std::strerror(errno));
  const auto start = text.find("<svg");
  const auto end = text.rfind("</svg>");
  if (start == std::string::npos || end == std::string::npos || end < start)
    throw InputError::in_file(path.string(), "no <svg> element");
  return ReportFigure{title, text.substr(start, end + 6 - start)};
}

namespace {

/// The measured power and every estimator against it, as a table.
std::string power_table_html(const pipeline::ExperimentResult& r) {
  std::string h;
  h += "<h2>Measured and estimated power</h2>\n";
  h += fmt::format(
      "<p>Measured net power P = 2&pi;N(T &minus; T<sub>empty</sub>)/60 = <b>{} &plusmn; {} W</b> "
      "over {} whole revolutions ({:.2f}&ndash;{:.2f} s) at a mean {:.2f} rpm; T<sub>empty</sub> = "
      "{:.4f} N&middot;m. Every &plusmn; on this page is a 95 % interval, t<sub>0.975,&nu;</sub> "
      "times the standard error with its &nu; degrees of freedom (2&sigma; only for many). "
      "Agreement: |P &minus; P<sub>measured</sub>| &lt; t<sub>0.975,&nu;</sub> &times; the "
      "combined standard error, &nu; by Welch&ndash;Satterthwaite.</p>\n",
      fmt_w(r.measured.net_power_w),
      fmt_w(power::t_quantile(0.95, r.measured_dof()) * r.measured.stderr_w),
      r.measured.revolutions, r.measured.t_begin_s, r.measured.t_end_s, r.measured.mean_speed_rpm,
      r.empty_torque_nm);
  h += "<table>\n<tr><th class=\"l\">estimator</th><th>power (W)</th><th>std. error (W)</th>";
  for (const auto& c : r.classes) h += fmt::format("<th>{} (W, 95 %)</th>", xml_escape(c.name));
  h += "<th>P &minus; P<sub>meas</sub> (W)</th><th>95 % of the difference (t, W)</th>"
       "<th>agrees</th></tr>\n";
  for (Estimator e : kEstimators) {
    if (!computed(r, e)) {
      h += fmt::format(
          "<tr><td class=\"l\">{}</td><td colspan=\"{}\">not computed (no velocities)</td></tr>\n",
          power::to_string(e), 5 + r.classes.size());
      continue;
    }
    const auto& t = r.power[e];
    h += fmt::format("<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td>", power::to_string(e),
                     fmt_w(t.value_w), fmt_w(t.stderr_w));
    for (const auto& c : r.power.classes)
      h += fmt::format("<td>{} &plusmn; {}</td>", fmt_w(c[e].value_w), u95(c[e]));
    const bool ok = r.agrees[idx(e)];
    const double u = r.agreement_interval95_w(e);
    h += fmt::format("<td>{}</td><td>{}</td><td class=\"{}\">{}</td></tr>\n",
                     fmt_w(t.value_w - r.measured.net_power_w),
                     std::isnan(u) ? "&ndash;" : fmt_w(u), ok ? "yes" : "no", ok ? "yes" : "no");
  }
  h += "</table>\n";
  return h;
}

/// The same as a plot: estimators with their 95 % intervals, the measured power as a line.
std::string power_plot_svg(const pipeline::ExperimentResult& r) {
  std::vector<Series> s;
  Series est;
  est.label = "estimators (95 % t interval)";
  est.style = Series::Style::markers;
  double k = 1.0;
  for (Estimator e : kEstimators) {
    if (computed(r, e)) {
      est.x.push_back(k);
      est.y.push_back(r.power[e].value_w);
      const double u = power::interval95_w(r.power[e]);
      est.yerr.push_back(std::isnan(u) ? 0.0 : u);
      est.point_labels.emplace_back(power::to_string(e));
    }
    k += 1.0;
  }
  Series meas;
  meas.label = "measured (95 % t interval)";
  meas.style = Series::Style::markers;
  meas.colour = "#000000";
  meas.x = {0.0};
  meas.y = {r.measured.net_power_w};
  const double um = power::t_quantile(0.95, r.measured_dof()) * r.measured.stderr_w;
  meas.yerr = {um};
  meas.point_labels = {"measured"};
  Series line;
  line.label = "measured";
  line.style = Series::Style::line;
  line.colour = "#000000";
  line.dashed = true;
  line.x = {-0.5, 5.5};
  line.y = {r.measured.net_power_w, r.measured.net_power_w};
  s = {line, meas, est};
  PlotOptions po;
  po.title = "Measured against estimated power";
  po.x_label = "estimator (0: measured)";
  po.y_label = "power (W)";
  po.width = 760;
  po.x_min = -0.5;
  po.x_max = 5.8;
  // Head room above the points for the legend.
  double lo = r.measured.net_power_w - um;
  double hi = r.measured.net_power_w + um;
  for (std::size_t i = 0; i < est.y.size(); ++i) {
    lo = std::min(lo, est.y[i] - est.yerr[i]);
    hi = std::max(hi, est.y[i] + est.yerr[i]);
  }
  const double span = std::max(hi - lo, 1e-3 * std::max(1.0, std::abs(hi)));
  po.y_min = lo - 0.1 * span;
  po.y_max = hi + 0.45 * span;
  return xy_plot_svg(s, po);
}

/// The operating regime: speed, critical speed, Froude number, filling, what the fields show.
std::string regime_html(const pipeline::ExperimentResult& r) {
  const auto& cfg = r.config;
  std::string h;
  const auto& g = r.regime;
  h += "<h2>Operating regime</h2>\n<table>\n";
  h += fmt::format("<tr><td class=\"l\">mill speed</td><td>{:.2f} rpm ({:.3f} rad/s)</td></tr>\n",
                   r.speed_rpm, r.omega_rad_s);
  h += fmt::format(
      "<tr><td class=\"l\">critical speed (smallest bead)</td><td>{:.2f} rpm</td></tr>\n",
      g.critical_speed_rpm);
  h += fmt::format("<tr><td class=\"l\">fraction of critical speed</td><td>{:.3f}</td></tr>\n",
                   g.fraction_of_critical);
  h += fmt::format(
      "<tr><td class=\"l\">Froude number Fr = &Omega;&sup2;R/g</td><td>{:.4f}</td></tr>\n",
      g.froude);
  h += fmt::format(
      "<tr><td class=\"l\">filling degree (M = {:.3f} kg, &rho;<sub>bulk</sub> = {:.0f} "
      "kg/m&sup3;)</td><td>{:.3f}</td></tr>\n",
      r.charge_mass_kg, cfg.bulk_density_kg_m3, g.filling);
  h += fmt::format("<tr><td class=\"l\">Mellmann regime(s) implied</td><td>{}</td></tr>\n",
                   join_regimes(g));
  if (r.state) {
    h += fmt::format(
        "<tr><td class=\"l\">measured: charge in free flight (dilute "
        "cells)</td><td>{:.3f}</td></tr>\n",
        r.state->free_flight);
    h += fmt::format(
        "<tr><td class=\"l\">measured: charge moving en masse with the "
        "shell</td><td>{:.3f}</td></tr>\n",
        r.state->en_masse);
    h += fmt::format(
        "<tr><td class=\"l\">measured: dense charge cascading back (V<sub>t</sub> &le; "
        "0)</td><td>{:.3f}</td></tr>\n",
        r.state->cascading);
  }
  if (r.charge_descriptors && r.charge_descriptors->has_contact_arc)
    h += fmt::format(
        "<tr><td class=\"l\">shoulder / toe angle</td><td>{:.1f}&deg; / {:.1f}&deg;</td></tr>\n",
        r.charge_descriptors->shoulder_theta * 180 / kPi,
        r.charge_descriptors->toe_theta * 180 / kPi);
  h += "</table>\n";
  return h;
}

/// The size classes: data, rows, tracers, observed time; the run's notes.
std::string classes_html(const pipeline::ExperimentResult& r) {
  std::string h;
  h += "<h2>Size classes</h2>\n<table>\n<tr><th class=\"l\">class</th><th>bead (mm)</th><th>mass "
       "(kg)</th>"
       "<th class=\"l\">data</th><th>rows read</th><th>rows binned</th><th>tracers</th>"
       "<th>observed (tracer&middot;s)</th><th>outside mill</th></tr>\n";
  for (const auto& c : r.classes)
    h += fmt::format(
        "<tr><td class=\"l\">{}</td><td>{}</td><td>{}</td><td "
        "class=\"l\">{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{:.1f}</td><td>{:.4f}</td></tr>\n",
        xml_escape(c.name), c.diameter_mm, c.mass_kg, pipeline::to_string(c.source), c.rows_read,
        c.locations, c.binned.tracers, c.binned.total.observed_time_s(),
        c.binned.total.fraction_outside());
  h += "</table>\n";
  if (!r.notes.empty()) {
    h += "<ul>\n";
    for (const auto& n : r.notes) h += "<li>" + xml_escape(n) + "</li>\n";
    h += "</ul>\n";
  }
  return h;
}

/// What the data were, and the reconstruction's speed-against-error figures.
std::string reconstruction_html(const pipeline::ExperimentResult& r,
                                const std::vector<ReportFigure>& extra) {
  std::string h;
  h += "<h2>Reconstruction</h2>\n<p>This experiment's data were given as ";
  {
    std::string kinds;
    for (const auto& c : r.classes) {
      const std::string k(pipeline::to_string(c.source));
      if (kinds.find(k) == std::string::npos) kinds += (kinds.empty() ? "" : ", ") + k;
    }
    h += xml_escape(kinds) + ".";
  }
  if (extra.empty())
    h += " No speed-against-error figure was given (<code>peptflow bench --svg FILE</code>, then "
         "<code>peptflow power ... --bench-svg FILE</code>).</p>\n";
  else
    h += " Speed against error of the reconstruction methods on the simulated camera "
         "(<code>peptflow bench</code>):</p>\n";
  for (const auto& fig : extra)
    h += "<h3>" + xml_escape(fig.title) + "</h3>\n<div>" + fig.svg + "</div>\n";
  return h;
}

/// The maps of the whole charge and of every class.
std::string fields_html(const pipeline::ExperimentResult& r) {
  const auto& cfg = r.config;
  std::string h;
  h += "<h2>Fields</h2>\n<p>Mill frame: the shell turns counter-clockwise (from +X towards +Y); "
       "X positive where the charge rises; Y up; mm.</p>\n";
  h += maps_for("whole charge", r.charge, r.charge_mass_kg, cfg.power.g, r.charge_descriptors);
  for (const auto& c : r.classes)
    h += maps_for("class " + c.name, c.binned.total, c.mass_kg, cfg.power.g, c.descriptors);
  return h;
}

}  // namespace

std::string render_report(const pipeline::ExperimentResult& r,
                          const std::vector<ReportFigure>& extra) {
  const auto& cfg = r.config;
  std::string h;
  h += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<title>peptflow mill power report</title>\n<style>\n"
       "body{font-family:sans-serif;margin:24px;color:#222;max-width:1200px}\n"
       "table{border-collapse:collapse;margin:8px 0 16px}\n"
       "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}\n"
       "th{background:#eee}td.l,th.l{text-align:left}\n"
       ".maps{display:flex;flex-wrap:wrap;gap:8px}\n.yes{color:#080}.no{color:#b00}\n"
       "</style>\n</head>\n<body>\n";
  h += fmt::format(
      "<h1>Mill power report</h1>\n<p>Configuration <code>{}</code>; peptflow {}.</p>\n",
      xml_escape(cfg.source.string()), xml_escape(std::string(version())));
  h += headline_html(r);  // the recommended estimator, the seed's sums, classical models

  h += power_table_html(r);
  h += power_plot_svg(r);
  h += regime_html(r);
  h += classes_html(r);
  h += reconstruction_html(r, extra);
  h += fields_html(r);
  h += "</body>\n</html>\n";
  return h;
}

std::string summary_json(const pipeline::ExperimentResult& r) {
  JsonWriter j;
  j.begin_object();
  j.key("peptflow_version").value(version());
  j.key("config").value(r.config.source.string());
  j.key("measured").begin_object();
  j.key("net_power_W").value(r.measured.net_power_w);
  j.key("stderr_W").value(r.measured.stderr_w);
  j.key("dof").value(r.measured_dof());
  j.key("interval95_W").value(power::t_quantile(0.95, r.measured_dof()) * r.measured.stderr_w);
  j.key("mean_net_torque_Nm").value(r.measured.mean_net_torque_nm);
  j.key("empty_torque_Nm").value(r.empty_torque_nm);
  j.key("mean_speed_rpm").value(r.measured.mean_speed_rpm);
  j.key("revolutions").value(static_cast<std::uint64_t>(r.measured.revolutions));
  j.key("t_begin_s").value(r.measured.t_begin_s);
  j.key("t_end_s").value(r.measured.t_end_s);
  j.end_object();
  j.key("estimators").begin_object();
  for (Estimator e : kEstimators) {
    j.key(power::to_string(e)).begin_object();
    const bool ok = computed(r, e);
    j.key("computed").value(ok);
    if (ok) {
      j.key("power_W").value(r.power[e].value_w);
      // An error that nothing determines is null, never 0 W.
      j.key("error_determined").value(r.power[e].determined);
      if (r.power[e].determined) {
        j.key("stderr_W").value(r.power[e].stderr_w);
        j.key("combined_stderr_W").value(r.combined_stderr_w(e));
      } else {
        j.key("stderr_W").null();
        j.key("combined_stderr_W").null();
      }
    } else {
      j.key("power_W").null();
      j.key("stderr_W").null();
      j.key("combined_stderr_W").null();
    }
    j.key("agrees").value(ok && r.agrees[idx(e)]);
    j.key("per_class").begin_object();
    for (const auto& c : r.power.classes) {
      j.key(c.name).begin_object();
      if (ok) {
        j.key("power_W").value(c[e].value_w);
        if (c[e].determined)
          j.key("stderr_W").value(c[e].stderr_w);
        else
          j.key("stderr_W").null();
      } else {
        j.key("power_W").null();
        j.key("stderr_W").null();
      }
      interval_json(j, c[e], ok);
      j.end_object();
    }
    j.end_object();
    j.end_object();
  }
  j.end_object();
  j.key("headline_cell_set").value(power::to_string(r.config.headline_cell_set));
  j.key("regime").begin_object();
  j.key("speed_rpm").value(r.speed_rpm);
  j.key("critical_speed_rpm").value(r.regime.critical_speed_rpm);
  j.key("fraction_of_critical").value(r.regime.fraction_of_critical);
  j.key("froude").value(r.regime.froude);
  j.key("filling_degree").value(r.regime.filling);
  j.key("mellmann").begin_array();
  for (auto m : r.regime.regimes) j.value(power::to_string(m));
  j.end_array();
  if (r.state) {
    j.key("free_flight_fraction").value(r.state->free_flight);
    j.key("en_masse_fraction").value(r.state->en_masse);
    j.key("cascading_fraction").value(r.state->cascading);
  }
  j.end_object();
  j.key("classes").begin_array();
  for (const auto& c : r.classes) {
    j.begin_object();
    j.key("name").value(c.name);
    j.key("mass_kg").value(c.mass_kg);
    j.key("diameter_mm").value(c.diameter_mm);
    j.key("source").value(pipeline::to_string(c.source));
    j.key("rows_read").value(c.rows_read);
    j.key("rows_binned").value(c.locations);
    j.key("tracers").value(static_cast<std::uint64_t>(c.binned.tracers));
    j.key("physical_tracers").value(static_cast<std::uint64_t>(c.binned.physical_tracers));
    j.key("observed_s").value(c.binned.total.observed_time_s());
    j.key("fraction_outside").value(c.binned.total.fraction_outside());
    j.end_object();
  }
  j.end_array();
  j.key("charge_mass_kg").value(r.charge_mass_kg);
  j.key("blocks").value(static_cast<std::uint64_t>(r.power.blocks));
  headline_json(j, r);
  j.key("notes").begin_array();
  for (const auto& n : r.notes) j.value(n);
  j.end_array();
  j.end_object();
  return j.str() + "\n";
}

std::string estimators_csv(const pipeline::ExperimentResult& r) {
  // The last three columns: degrees of freedom, 95 % half-width, where the error comes from
  // (power/uncertainty.hpp); empty where the error is not determined.
  auto tail = [](const power::Estimate& e) {
    if (!e.determined) return fmt::format(",,,{}", power::to_string(e.source));
    return fmt::format(",{:.6g},{:.6g},{}", e.dof, power::interval95_w(e),
                       power::to_string(e.source));
  };
  std::string out = "estimator,class,power_W,stderr_W,agrees,dof,interval95_W,error_source\n";
  for (Estimator e : kEstimators) {
    if (!computed(r, e)) continue;
    for (const auto& c : r.power.classes)
      out += fmt::format("{},{},{:.6g},{:.6g},{}\n", power::to_string(e), csv_quote(c.name),
                         c[e].value_w, c[e].stderr_w, tail(c[e]));
    out += fmt::format("{},total,{:.6g},{:.6g},{}{}\n", power::to_string(e), r.power[e].value_w,
                       r.power[e].stderr_w, r.agrees[idx(e)] ? "yes" : "no", tail(r.power[e]));
  }
  out += classical_csv_rows(r);
  out += fmt::format("measured,total,{:.6g},{:.6g},,{},,blocks\n", r.measured.net_power_w,
                     r.measured.stderr_w, r.measured.blocks >= 2 ? r.measured.blocks - 1 : 1);
  return out;
}

std::vector<std::filesystem::path> write_power_outputs(const pipeline::ExperimentResult& r,
                                                       const std::filesystem::path& outdir,
                                                       const std::vector<ReportFigure>& extra) {
  // Render everything first: an error here leaves nothing behind.
  std::vector<NamedGrid> grids;
  for (const auto& c : r.classes)
    grids.push_back(NamedGrid{c.name, &c.binned.total, c.mass_kg, r.omega_rad_s, r.config.power.g});
  if (r.classes.size() > 1)
    grids.push_back(
        NamedGrid{"charge", &r.charge, r.charge_mass_kg, r.omega_rad_s, r.config.power.g});
  const std::vector<std::pair<std::string, std::string>> files{
      {"summary.json", summary_json(r)},
      {"report.html", render_report(r, extra)},
      {"estimators.csv", estimators_csv(r)},
      {"cells.csv", cell_fields_csv(grids)},
  };
  std::error_code ec;
  std::filesystem::create_directories(outdir, ec);
  if (ec) throw IoError("create directory", outdir.string(), ec.message());
  // All temporaries complete before any rename.
  std::vector<std::unique_ptr<AtomicOutput>> outs;
  for (const auto& [name, text] : files) {
    outs.push_back(std::make_unique<AtomicOutput>(outdir / name));
    std::FILE* f = std::fopen(outs.back()->temp_path().c_str(), "wb");
    if (!f) throw IoError("create", outs.back()->temp_path().string(), std::strerror(errno));
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok)
      throw IoError("write", outs.back()->temp_path().string(), std::strerror(errno));
  }
  std::vector<std::filesystem::path> paths;
  for (auto& o : outs) {
    o->commit();
    paths.push_back(o->target());
  }
  return paths;
}

}  // namespace peptflow::report
