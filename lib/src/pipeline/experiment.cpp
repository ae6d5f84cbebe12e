// The `peptflow power` chain: recordings -> trajectories -> grids -> powers -> comparison.
#include "peptflow/pipeline/experiment.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "peptflow/core/cancel.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "peptflow/reconstruct/options.hpp"

namespace peptflow::pipeline {
namespace {

using power::MeasuredOptions;
using power::MeasuredPower;
using power::Signal;
using power::TimeSeries;

/// The samples in [begin, end] and the first one after end: the log is linear between
/// samples, so a revolution that ends at `end` between two samples is whole.
TimeSeries crop(const TimeSeries& ts, std::optional<double> begin_s, std::optional<double> end_s) {
  if (!begin_s && !end_s) return ts;
  TimeSeries out;
  out.source = ts.source;
  for (std::size_t i = 0; i < ts.t_s.size(); ++i) {
    if (begin_s && ts.t_s[i] < *begin_s) continue;
    if (end_s && ts.t_s[i] > *end_s && (i == 0 || ts.t_s[i - 1] > *end_s)) continue;
    out.t_s.push_back(ts.t_s[i]);
    out.value.push_back(ts.value[i]);
  }
  if (out.t_s.size() < 2) throw Error(ts.source + ": fewer than 2 samples inside the [time] range");
  return out;
}

/// A torque log of the experiment (CSV, or a LIGGGHTS fix ave/time log with the
/// [measurement] dem_* keys): io's one torque reader, its option errors under the keys.
TimeSeries read_torque(const std::filesystem::path& log, const config::MeasurementConfig& mc) {
  io::TorqueReadOptions o;
  o.dt_s = mc.dem_dt_s;
  o.step_origin = mc.dem_step_origin;
  o.column = mc.torque_column;
  try {
    return io::read_drive_torque_log(log, o);
  } catch (const OptionError& e) {
    if (e.option() == "dt_s") throw OptionError("measurement.dem_dt_s", e.reason());
    if (e.option() == "column") throw OptionError("measurement.torque_column", e.reason());
    throw;
  }
}

/// The measured net power; it fixes the mean speed (res.speed_rpm, res.omega_rad_s).
void measure(const config::ExperimentConfig& config, ExperimentResult& res) {
  const auto& mc = config.measurement;
  const TimeSeries torque = crop(read_torque(mc.torque_log, mc), config.t_begin_s, config.t_end_s);
  Signal speed;
  double speed_guess_rpm = 0.0;
  if (config.speed_rpm) {
    speed = Signal::of(*config.speed_rpm);
    speed_guess_rpm = *config.speed_rpm;
  } else {
    TimeSeries log = power::read_speed_log(config.speed_log);
    for (double v : log.value) speed_guess_rpm += v / static_cast<double>(log.value.size());
    speed = Signal::of(std::move(log));
  }
  MeasuredOptions mo;
  mo.revolutions_per_block = mc.revolutions_per_block;
  if (mc.empty_torque_nm) {
    res.empty_torque_nm = *mc.empty_torque_nm;
    res.empty_torque_stderr_nm = mc.empty_torque_stderr_nm;
  } else {
    const TimeSeries empty = read_torque(mc.empty_torque_log, mc);
    MeasuredOptions eo;
    eo.revolutions_per_block = mc.revolutions_per_block;
    const MeasuredPower e =
        power::measured_power(empty, Signal::of(speed_guess_rpm), Signal::of(0.0), eo);
    res.empty_torque_nm = e.mean_net_torque_nm;
    res.empty_torque_stderr_nm = e.net_torque_stderr_nm;
  }
  mo.empty_torque_stderr_nm = res.empty_torque_stderr_nm;
  res.measured = power::measured_power(torque, speed, Signal::of(res.empty_torque_nm), mo);
  res.speed_rpm = res.measured.mean_speed_rpm;
  res.omega_rad_s = power::rpm_to_rad_s(res.speed_rpm);
}

/// Time blocks long enough for the longest class memory (power/uncertainty.hpp): the binned
/// blocks are merged into fewer, longer ones; a note says so.
void merge_to_memory(ExperimentResult& res) {
  std::optional<double> memory = 0.0;
  for (const auto& c : res.classes)
    memory = c.memory_ms && memory ? std::optional(std::max(*memory, *c.memory_ms)) : std::nullopt;
  const grid::BinnedClass& b = res.classes.front().binned;
  const std::size_t fine = b.blocks.size();
  const double span = b.t_end_ms - b.t_begin_ms;
  const std::size_t nb = power::memory_block_count(fine, span, memory);
  for (auto& c : res.classes) power::merge_blocks(c.binned, nb);
  if (!memory)
    res.notes.push_back(fmt::format(
        "the run is too short to tell the charge's memory (fewer than 8 windows of two "
        "revolutions): one time block; standard errors only from 3 or more physical tracers"));
  else if (nb < fine)
    res.notes.push_back(fmt::format(
        "time blocks: {} of {:.2f} s instead of {} (the charge's memory is {:.2f} s; blocks are at "
        "least {:g} memories long)",
        nb, 1e-3 * span / static_cast<double>(nb), fine, 1e-3 * *memory, power::kMemoryBlocks));
}

/// The charge grid, every estimator (jackknife over tracers where there are 3 or more) and
/// its agreement.
void estimate(const power::PowerOptions& po, ExperimentResult& res) {
  std::vector<const grid::ClassGrid*> grids;
  std::vector<double> masses;
  std::vector<power::SizeClass> sizes;
  std::vector<std::vector<grid::ClassGrid>> tracer_groups;
  for (auto& c : res.classes) {
    grids.push_back(&c.binned.total);
    masses.push_back(c.mass_kg);
    sizes.push_back(power::SizeClass{c.name, c.mass_kg, &c.binned});
    tracer_groups.push_back(std::move(c.tracer_groups));
    c.tracer_groups.clear();
  }
  res.charge = grid::charge_grid(grids, masses);
  res.power = power::estimate_power(sizes, po);
  for (auto& note : power::apply_tracer_jackknife(res.power, tracer_groups, grids, po))
    res.notes.push_back(std::move(note));
  // t agreement with the measurement (power/uncertainty.hpp): B - 1 dof of its blocks.
  const double measured_dof = res.measured_dof();
  for (std::size_t k = 0; k < power::kEstimators.size(); ++k) {
    const power::Estimator e = power::kEstimators[k];
    if (!res.power.has_velocity && e != power::Estimator::lever_arm) continue;
    const power::Estimate& p = res.power[e];
    res.agrees[k] = p.determined &&
                    power::in_agreement_t(p.value_w, p.stderr_w, p.dof, res.measured.net_power_w,
                                          res.measured.stderr_w, measured_dof);
  }
  if (!res.power.has_velocity)
    res.notes.push_back("some class has no velocities: only the lever-arm estimator is computed");
}

/// Descriptors and the state of the charge (polar grids with velocities).
void describe(const config::ExperimentConfig& config, const power::PowerOptions& po,
              ExperimentResult& res) {
  const bool polar = config.grid.kind == grid::GridKind::polar;
  if (polar && res.power.has_velocity) {
    for (auto& c : res.classes) {
      try {
        c.descriptors = grid::describe_charge(c.binned.total, config.descriptors);
      } catch (const Error& e) {
        res.notes.push_back("class '" + c.name + "': no charge descriptors (" + e.what() + ")");
      }
    }
    try {
      res.charge_descriptors = grid::describe_charge(res.charge, config.descriptors);
    } catch (const Error& e) {
      res.notes.push_back(std::string("charge: no descriptors (") + e.what() + ")");
    }
  } else if (!polar) {
    res.notes.push_back("cartesian grid: charge descriptors need a polar grid");
  }
  if (res.power.has_velocity)
    res.state = power::charge_state(res.charge, config.descriptors.charge_fraction, po);
}

/// A note for each class whose location rate could not fill the velocity window.
void note_velocity_windows(ExperimentResult& res) {
  for (const auto& c : res.classes) {
    const ClassTracking& t = c.tracking;
    if (t.rows == 0 || t.velocity_window_ms <= 0.0) continue;
    const double share = static_cast<double>(t.widened_rows) / static_cast<double>(t.rows);
    if (share < 0.01) continue;
    const double span = t.widened_span_ms / static_cast<double>(t.widened_rows);
    res.notes.push_back(fmt::format(
        "class '{}': the location rate cannot support the velocity window of {:.0f} ms (1/20 "
        "revolution): {:.0f} % of the velocities are fitted on the {} nearest locations "
        "instead, on average {:.0f} ms = {:.0f} degrees of rotation (velocities smoothed over "
        "that span; set [track] velocity_window_ms or velocity_window to choose)",
        c.name, t.velocity_window_ms, 100.0 * share, config::kMinVelocityPoints, span,
        360.0 * span * res.speed_rpm / 60000.0));
  }
}

}  // namespace

double ExperimentResult::combined_stderr_w(power::Estimator e) const {
  const power::Estimate& est = power[e];
  return std::sqrt(est.stderr_w * est.stderr_w + measured.stderr_w * measured.stderr_w);
}

double ExperimentResult::measured_dof() const {
  return measured.blocks >= 2 ? static_cast<double>(measured.blocks - 1) : 1.0;
}

double ExperimentResult::agreement_interval95_w(power::Estimator e) const {
  const power::Estimate& est = power[e];
  if (!est.determined) return std::numeric_limits<double>::quiet_NaN();
  return power::agreement_interval95_w(est.stderr_w, est.dof, measured.stderr_w, measured_dof());
}

ExperimentResult run_experiment(const config::ExperimentConfig& config, CancelFlag cancel) {
  ExperimentResult res;
  res.config = config;
  measure(config, res);

  // The PEPT data over the same whole revolutions as the measured power.
  config::ExperimentConfig span = config;
  span.t_begin_s = res.measured.t_begin_s;
  span.t_end_s = res.measured.t_end_s;
  const double rev_s = 60.0 / res.speed_rpm;
  if (std::abs(span.t_begin_s.value() - config.t_begin_s.value_or(-INFINITY)) > 0.01 * rev_s ||
      std::abs(span.t_end_s.value() - config.t_end_s.value_or(INFINITY)) > 0.01 * rev_s)
    res.notes.push_back(fmt::format(
        "the PEPT data are analysed over the torque log's {} whole revolutions, {:.3f}-{:.3f} s, "
        "like the measured power",
        res.measured.revolutions, *span.t_begin_s, *span.t_end_s));
  BinOptions bo;
  bo.blocks = experiment_blocks(span);
  bo.tracer_groups = true;
  bo.memory_window_ms = 2.0 * 60000.0 / res.speed_rpm;  // two revolutions
  bo.mill_speed_rpm = res.speed_rpm;
  res.classes = bin_classes(span, bo, cancel);
  note_velocity_windows(res);
  for (const auto& c : res.classes) res.charge_mass_kg += c.mass_kg;
  // Every class on the same time blocks: the block count must match.
  for (const auto& c : res.classes)
    if (c.binned.blocks.size() != res.classes.front().binned.blocks.size())
      throw Error("classes '" + res.classes.front().name + "' and '" + c.name +
                  "' have different numbers of time blocks: give [time] begin/end or "
                  "[blocks] count so that every class covers the same time line");

  merge_to_memory(res);

  power::PowerOptions po = config.power;
  po.mill_speed_rad_s = res.omega_rad_s;
  po.axis_tilt_rad = grid::MillFrame(config.mill).axis_tilt_rad();  // only g across the axis
  estimate(po, res);
  describe(config, po, res);
  for (const auto& ignored : reconstruct::ignored_options(config.reconstruct))
    res.notes.push_back("[reconstruct] key '" + ignored.name + "' " + ignored.reason);

  // Regime from the nominal state; the smallest bead decides the critical speed.
  double d_min = config.classes.front().diameter_mm;
  for (const auto& c : config.classes) d_min = std::min(d_min, c.diameter_mm);
  res.regime = power::operating_regime(res.speed_rpm, 1e-3 * config.mill.diameter_mm,
                                       1e-3 * config.mill.length_mm, res.charge_mass_kg,
                                       config.bulk_density_kg_m3, 1e-3 * d_min, config.power.g);
  return res;
}

}  // namespace peptflow::pipeline
