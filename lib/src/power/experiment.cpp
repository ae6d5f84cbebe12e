// The `peptflow power` chain: recordings -> trajectories -> grids -> powers -> comparison.
#include "peptflow/power/experiment.hpp"

#include <algorithm>
#include <cmath>

#include "peptflow/core/cancel.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/io/memory.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/reconstruct/multi.hpp"
#include "peptflow/reconstruct/stream.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::power {
namespace {

bool has_velocity_columns(const LocationBatch& b) {
  return b.find_extra("vx") && b.find_extra("vy") && b.find_extra("vz");
}

/// Reconstructs a LoR recording streaming (memory bounded by the chunk size, whatever the
/// recording's length); only the locations (1 per sample) are kept in memory.
LocationBatch reconstruct_lors(const std::filesystem::path& path, const config::ReconstructConfig& rc,
                               std::uint64_t& lors_read, CancelFlag cancel) {
  auto reader = io::open_lors({path});
  io::MemoryWriter<LocationBatch> writer;
  if (rc.method == "multi") {
    reconstruct::MultiOptions mo;
    mo.sample_size = rc.sample_size;
    mo.overlap = rc.overlap;
    mo.threads = rc.threads;
    mo.cancel = cancel;
    lors_read += reconstruct::multi_tracer_stream(*reader, writer, mo).lors;
    return writer.take_rows();
  }
  reconstruct::BirminghamOptions bo;
  bo.method = reconstruct::method_from_string(rc.method, "reconstruct.method");
  bo.sample_size = rc.sample_size;
  bo.overlap = rc.overlap;
  bo.fopt = rc.fopt;
  bo.threads = rc.threads;
  bo.cancel = cancel;
  lors_read += reconstruct::reconstruct_stream(*reader, writer, bo).lors_read;
  return writer.take_rows();
}

LocationBatch track_locations(const LocationBatch& locations, const config::TrackConfig& tc) {
  track::TrackOptions to;
  if (tc.max_error_mm) to.filter.max_error_mm = *tc.max_error_mm;
  to.link.max_gap_ms = tc.max_gap_ms;
  to.link.max_speed_mm_per_ms = tc.max_speed_m_s;
  to.link.expected_tracers = tc.expected_tracers;
  to.velocity.window = tc.velocity_window;
  to.velocity.max_gap_ms = tc.max_gap_ms;
  return track::track(locations, to).trajectories;
}

/// Keeps rows with t (ms) in [begin, end].
LocationBatch in_time_range(const LocationBatch& b, std::optional<double> begin_s,
                            std::optional<double> end_s) {
  if (!begin_s && !end_s) return b;
  const double lo = begin_s ? 1000.0 * *begin_s : -INFINITY;
  const double hi = end_s ? 1000.0 * *end_s : INFINITY;
  LocationBatch out;
  for (const auto& e : b.extras()) out.add_extra(e.name);
  std::size_t run_start = 0;
  bool in_run = false;
  for (std::size_t i = 0; i <= b.size(); ++i) {
    const bool keep = i < b.size() && b(i, LocationBatch::t) >= lo && b(i, LocationBatch::t) <= hi;
    if (keep && !in_run) {
      run_start = i;
      in_run = true;
    } else if (!keep && in_run) {
      out.append(b, run_start, i - run_start);
      in_run = false;
    }
  }
  return out;
}

TimeSeries crop(const TimeSeries& ts, std::optional<double> begin_s, std::optional<double> end_s) {
  if (!begin_s && !end_s) return ts;
  TimeSeries out;
  out.source = ts.source;
  for (std::size_t i = 0; i < ts.t_s.size(); ++i) {
    if (begin_s && ts.t_s[i] < *begin_s) continue;
    if (end_s && ts.t_s[i] > *end_s) continue;
    out.t_s.push_back(ts.t_s[i]);
    out.value.push_back(ts.value[i]);
  }
  if (out.t_s.size() < 2)
    throw Error(ts.source + ": fewer than 2 samples inside the [time] range");
  return out;
}

}  // namespace

std::string_view to_string(DataSource s) noexcept {
  switch (s) {
    case DataSource::trajectories: return "trajectories";
    case DataSource::locations: return "locations";
    case DataSource::lors: return "lors";
  }
  return "?";
}

double ExperimentResult::combined_stderr_w(Estimator e) const {
  const Estimate& est = power[e];
  return std::sqrt(est.stderr_w * est.stderr_w + measured.stderr_w * measured.stderr_w);
}

LocationBatch class_trajectories(const config::ExperimentConfig& config,
                                 const config::ClassConfig& cls, DataSource* source,
                                 std::uint64_t* rows_read, CancelFlag cancel) {
  LocationBatch all;
  double next_tracer = 0.0;
  DataSource kind = DataSource::trajectories;
  std::uint64_t read = 0;
  for (const auto& path : cls.data) {
    throw_if_cancelled(cancel);
    const io::SourceInfo info = io::probe(path);
    LocationBatch traj;
    if (info.kind == io::DataKind::lors) {
      const LocationBatch locs = reconstruct_lors(path, config.reconstruct, read, cancel);
      if (locs.empty())
        throw InputError::in_file(path.string(), "reconstruction gave no location");
      traj = track_locations(locs, config.track);
      kind = DataSource::lors;
    } else {
      LocationBatch locs = io::read_all_locations({path});
      read += locs.size();
      if (has_velocity_columns(locs)) {
        traj = std::move(locs);
      } else {
        traj = track_locations(locs, config.track);
        if (kind != DataSource::lors) kind = DataSource::locations;
      }
    }
    if (traj.empty()) throw InputError::in_file(path.string(), "no trajectory rows");
    // Tracer ids of separate files are separate tracers.
    ExtraColumn* tracer = traj.find_extra("tracer");
    if (!tracer) {
      traj.add_extra("tracer", 0.0);
      tracer = traj.find_extra("tracer");
    }
    double max_id = 0.0;
    for (double& id : tracer->values) {
      id += next_tracer;
      max_id = std::max(max_id, id);
    }
    next_tracer = max_id + 1.0;
    all.append(traj);
  }
  if (source) *source = kind;
  if (rows_read) *rows_read = read;
  LocationBatch ranged = in_time_range(all, config.t_begin_s, config.t_end_s);
  if (ranged.empty())
    throw Error("class '" + cls.name + "': no trajectory rows inside the [time] range");
  grid::MillFrame frame(config.mill);
  frame.to_mill(ranged);
  return ranged;
}

ExperimentResult run_experiment(const config::ExperimentConfig& config, CancelFlag cancel) {
  ExperimentResult res;
  res.config = config;

  // Measured power first: it fixes the mean speed.
  const auto& mc = config.measurement;
  const TimeSeries torque = crop(read_torque_log(mc.torque_log), config.t_begin_s, config.t_end_s);
  Signal speed;
  double speed_guess_rpm = 0.0;
  if (config.speed_rpm) {
    speed = Signal::of(*config.speed_rpm);
    speed_guess_rpm = *config.speed_rpm;
  } else {
    TimeSeries log = read_speed_log(config.speed_log);
    for (double v : log.value) speed_guess_rpm += v / static_cast<double>(log.value.size());
    speed = Signal::of(std::move(log));
  }
  MeasuredOptions mo;
  mo.revolutions_per_block = mc.revolutions_per_block;
  if (mc.empty_torque_nm) {
    res.empty_torque_nm = *mc.empty_torque_nm;
    res.empty_torque_stderr_nm = mc.empty_torque_stderr_nm;
  } else {
    const TimeSeries empty = read_torque_log(mc.empty_torque_log);
    MeasuredOptions eo;
    eo.revolutions_per_block = mc.revolutions_per_block;
    const MeasuredPower e = measured_power(empty, Signal::of(speed_guess_rpm), Signal::of(0.0), eo);
    res.empty_torque_nm = e.mean_net_torque_nm;
    res.empty_torque_stderr_nm = e.net_torque_stderr_nm;
  }
  mo.empty_torque_stderr_nm = res.empty_torque_stderr_nm;
  res.measured = measured_power(torque, speed, Signal::of(res.empty_torque_nm), mo);
  res.speed_rpm = res.measured.mean_speed_rpm;
  res.omega_rad_s = rpm_to_rad_s(res.speed_rpm);

  // Per class: trajectories -> grids.
  grid::BlockOptions blocks = config.blocks;
  if (config.t_begin_s) blocks.t_begin_ms = 1000.0 * *config.t_begin_s;
  if (config.t_end_s) blocks.t_end_ms = 1000.0 * *config.t_end_s;
  for (const auto& cls : config.classes) {
    ClassRun run;
    run.name = cls.name;
    run.mass_kg = cls.mass_kg;
    run.diameter_mm = cls.diameter_mm;
    const LocationBatch traj = class_trajectories(config, cls, &run.source, &run.rows_read, cancel);
    throw_if_cancelled(cancel);
    run.locations = traj.size();
    try {
      run.binned = grid::bin_class(traj, config.grid, blocks);
    } catch (const OptionError&) {
      throw;
    } catch (const Error& e) {
      throw Error("class '" + cls.name + "': " + e.what());
    }
    res.charge_mass_kg += cls.mass_kg;
    res.classes.push_back(std::move(run));
  }
  // Every class on the same time blocks: the block count must match.
  for (const auto& c : res.classes)
    if (c.binned.blocks.size() != res.classes.front().binned.blocks.size())
      throw Error("classes '" + res.classes.front().name + "' and '" + c.name +
                  "' have different numbers of time blocks: give [time] begin/end or "
                  "[blocks] count so that every class covers the same time line");

  std::vector<const grid::ClassGrid*> grids;
  std::vector<double> masses;
  std::vector<SizeClass> sizes;
  for (const auto& c : res.classes) {
    grids.push_back(&c.binned.total);
    masses.push_back(c.mass_kg);
    sizes.push_back(SizeClass{c.name, c.mass_kg, &c.binned});
  }
  res.charge = grid::charge_grid(grids, masses);

  PowerOptions po = config.power;
  po.mill_speed_rad_s = res.omega_rad_s;
  res.power = estimate_power(sizes, po);
  for (std::size_t k = 0; k < kEstimators.size(); ++k) {
    const Estimator e = kEstimators[k];
    if (!res.power.has_velocity && e != Estimator::lever_arm) continue;
    res.agrees[k] = in_agreement(res.power[e].value_w, res.power[e].stderr_w,
                                 res.measured.net_power_w, res.measured.stderr_w);
  }
  if (!res.power.has_velocity)
    res.notes.push_back("some class has no velocities: only the lever-arm estimator is computed");

  // Descriptors and the state of the charge (polar grids with velocities).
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
  if (res.power.has_velocity) {
    ChargeState st;
    const auto en_masse = cell_set(res.charge, CellSet::en_masse, po);
    double max_density = 0.0, inside = 0.0;
    for (std::size_t i = 0; i < res.charge.cell_count(); ++i) {
      const double a = res.charge.geometry(i).area_mm2;
      if (a > 0.0) max_density = std::max(max_density, res.charge.occupancy(i) / a);
      inside += res.charge.occupancy(i);
    }
    for (std::size_t i = 0; i < res.charge.cell_count() && inside > 0.0; ++i) {
      const double f = res.charge.occupancy(i) / inside;
      if (f <= 0.0) continue;
      const double a = res.charge.geometry(i).area_mm2;
      const bool dense = a > 0.0 && res.charge.occupancy(i) / a >=
                                        config.descriptors.charge_fraction * max_density;
      if (!dense) st.free_flight += f;
      if (en_masse[i]) st.en_masse += f;
      if (dense && res.charge.field(i).vt <= 0.0) st.cascading += f;
    }
    res.state = st;
  }

  // Regime from the nominal state; the smallest bead decides the critical speed.
  double d_min = config.classes.front().diameter_mm;
  for (const auto& c : config.classes) d_min = std::min(d_min, c.diameter_mm);
  res.regime = operating_regime(res.speed_rpm, 1e-3 * config.mill.diameter_mm,
                                1e-3 * config.mill.length_mm, res.charge_mass_kg,
                                config.bulk_density_kg_m3, 1e-3 * d_min, config.power.g);
  return res;
}

}  // namespace peptflow::power
