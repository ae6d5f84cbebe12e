// The `peptflow power` chain: recordings -> trajectories -> grids -> powers -> comparison.
#include "peptflow/power/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>

#include "peptflow/core/cancel.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/io/memory.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/sim/scene.hpp"
#include "peptflow/sim/simulator.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::power {
namespace {

bool has_velocity_columns(const LocationBatch& b) {
  return b.find_extra("vx") && b.find_extra("vy") && b.find_extra("vz");
}

/// Reconstructs a LoR stream (memory bounded by the chunk size, whatever the recording's
/// length); only the locations (1 per sample) are kept in memory.
LocationBatch reconstruct_lors(io::LorReader& source, const config::ReconstructConfig& rc,
                               std::uint64_t& lors_read, CancelFlag cancel) {
  io::MemoryWriter<LocationBatch> writer;
  reconstruct::ReconstructOptions o = rc;
  o.cancel = cancel;
  lors_read += reconstruct::reconstruct(source, writer, o).lors();
  return writer.take_rows();
}

LocationBatch reconstruct_lors(const std::filesystem::path& path,
                               const config::ReconstructConfig& rc, std::uint64_t& lors_read,
                               CancelFlag cancel) {
  auto reader = io::open_lors({path});
  return reconstruct_lors(*reader, rc, lors_read, cancel);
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
  if (out.t_s.size() < 2) throw Error(ts.source + ": fewer than 2 samples inside the [time] range");
  return out;
}

/// The camera simulator as a LoR stream. LoR times are moved by t0_ms (the simulation
/// starts at 0, the DEM tracer's time line at t0_ms).
class SimulatedLors final : public io::LorReader {
 public:
  SimulatedLors(sim::Scene scene, sim::SimulationOptions options, double t0_ms)
      : sim_(std::move(scene), options), t0_ms_(t0_ms) {
    info_.format = io::Format::automatic;
    info_.kind = io::DataKind::lors;
    info_.separation_mm = options.camera.separation_mm;
    info_.columns = {"t", "x1", "y1", "z1", "x2", "y2", "z2", sim::kOriginColumn};
  }
  const io::SourceInfo& info() const noexcept override { return info_; }
  bool next(LorBatch& out, std::size_t max_rows) override {
    if (!sim_.next(out, max_rows)) return false;
    for (std::size_t i = 0; i < out.size(); ++i) out(i, LorBatch::t) += t0_ms_;
    return true;
  }
  const sim::SimulationSummary& summary() const noexcept { return sim_.summary(); }

 private:
  sim::Simulator sim_;
  double t0_ms_;
  io::SourceInfo info_;
};

/// Whether `path` is a LIGGGHTS fix ave/time log (a '#' comment first, as scripts/dem
/// writes torque.txt) rather than a CSV with a header row.
bool is_liggghts_torque_log(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char c = 0;
  while (in.get(c))
    if (c != ' ' && c != '\t' && c != '\r' && c != '\n') return c == '#';
  return false;
}

/// The loaded-mill torque log: CSV (time_s, torque_Nm), or a LIGGGHTS fix ave/time log whose
/// column is the charge's torque on the shell; the drive supplies minus that (P = -T omega).
TimeSeries read_loaded_torque(const config::MeasurementConfig& mc) {
  if (!is_liggghts_torque_log(mc.torque_log)) return read_torque_log(mc.torque_log);
  if (!(mc.dem_dt_s > 0.0))
    throw OptionError(
        "measurement.dem_dt_s",
        mc.torque_log.string() + " is a LIGGGHTS fix ave/time log: give its time step (s)");
  io::TorqueReadOptions o;
  o.dt_s = mc.dem_dt_s;
  o.step_origin = mc.dem_step_origin;
  o.column = mc.torque_column;
  const io::TorqueSeries dem = io::read_torque_log(mc.torque_log, o);
  TimeSeries ts;
  ts.source = mc.torque_log.string();
  ts.t_s = dem.time_s;
  ts.value.reserve(dem.torque_Nm.size());
  for (double v : dem.torque_Nm) ts.value.push_back(-v);
  return ts;
}

/// Drops the dump's `type` and `radius` columns (the binning does not use them; a DEM class
/// of thousands of particles is many rows).
void drop_dem_columns(LocationBatch& b) {
  auto& ex = b.extras();
  ex.erase(
      std::remove_if(ex.begin(), ex.end(),
                     [](const ExtraColumn& e) { return e.name == "type" || e.name == "radius"; }),
      ex.end());
}

/// A DEM class: all selected particles as trajectories (the dump's vx, vy, vz), or each of
/// tracer_ids through the simulated camera, reconstruction and tracking (virtual PEPT).
/// Returns camera-frame (= DEM-frame) trajectories with `tracer` = particle id.
LocationBatch dem_trajectories(const config::ExperimentConfig& config,
                               const config::ClassConfig& cls, DataSource& kind,
                               std::uint64_t& read, CancelFlag cancel) {
  io::ReadOptions ro;
  ro.format = io::Format::liggghts;
  ro.dump = cls.dump;
  std::unique_ptr<io::LocationReader> reader;
  try {
    reader = io::open_locations(cls.data, ro);
  } catch (const InputError& e) {
    if (!(cls.dump.dt_s > 0.0) && e.reason().find("ITEM: TIME") != std::string::npos)
      throw InputError::at_line(config.source.string(), cls.line,
                                "class '" + cls.name + "': " + e.path() +
                                    " has no ITEM: TIME: give its time step as class.dem_dt_s");
    throw;
  }
  LocationBatch chunk;
  if (!cls.virtual_pept) {
    kind = DataSource::dem;
    LocationBatch all;
    // Step by step, keeping every dem_every-th step (the first one included).
    auto* dump = dynamic_cast<io::LiggghtsDumpReader*>(reader.get());
    if (!dump) throw Error("io::open_locations did not return the dump reader for a dump");
    io::DumpStep step;
    for (std::size_t k = 0; dump->next_step(chunk, step); ++k) {
      if (k % cls.dem_every != 0) continue;
      // A copy: next_step refills `chunk` in place by column position, so its own columns
      // must stay as the reader laid them out.
      LocationBatch rows = chunk;
      drop_dem_columns(rows);
      read += rows.size();
      all.append(rows);
    }
    if (!has_velocity_columns(all) && !all.empty())
      throw InputError::in_file(cls.data.front().string(),
                                "the dump has no vx, vy, vz columns (dump custom ... vx vy vz)");
    return all;
  }

  // Virtual PEPT: gather each tracer's DEM path (small: one row per dump step and tracer).
  kind = DataSource::virtual_pept;
  std::map<std::int64_t, sim::Trajectory> paths;
  while (reader->next(chunk, 1 << 16)) {
    const ExtraColumn* id = chunk.find_extra("tracer");
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      sim::Trajectory& tr = paths[static_cast<std::int64_t>(id->values[i])];
      const double t = chunk(i, LocationBatch::t);
      // A step repeated at the seam of two dump files is the same state: keep the first.
      if (!tr.times_ms.empty() && t <= tr.times_ms.back()) continue;
      tr.times_ms.push_back(t);
      tr.positions.emplace_back(chunk(i, LocationBatch::x), chunk(i, LocationBatch::y),
                                chunk(i, LocationBatch::z));
    }
  }
  const auto& vp = config.virtual_pept;
  const Eigen::Vector3d offset =
      vp.offset_mm ? *vp.offset_mm : Eigen::Vector3d(vp.camera.centre() - config.mill.centre);
  config::TrackConfig tc = config.track;
  tc.expected_tracers = 1;  // one tracer per run
  LocationBatch all;
  for (const std::int64_t id : cls.dump.select.ids) {
    auto it = paths.find(id);
    if (it == paths.end() || it->second.times_ms.size() < 2)
      throw InputError::in_file(cls.data.front().string(),
                                "class '" + cls.name + "': tracer id " + std::to_string(id) +
                                    " is in fewer than two dump steps (or not selected)");
    sim::Trajectory tr = std::move(it->second);
    const double t0 = tr.times_ms.front();
    const double duration = tr.times_ms.back() - t0;
    for (double& t : tr.times_ms) t -= t0;
    for (auto& p : tr.positions) p += offset;
    sim::Scene scene;
    scene.tracers.push_back(sim::Tracer{std::move(tr), 1.0});
    sim::SimulationOptions so;
    so.camera = vp.camera;
    so.seed = vp.seed + static_cast<std::uint64_t>(id);
    so.duration_ms = duration;
    SimulatedLors lors(std::move(scene), so, t0);
    LocationBatch locs = reconstruct_lors(lors, config.reconstruct, read, cancel);
    if (locs.empty())
      throw Error("class '" + cls.name + "': virtual PEPT of tracer " + std::to_string(id) +
                  " gave no location (is it inside the camera's field of view? see "
                  "virtual_pept.offset_mm)");
    for (std::size_t i = 0; i < locs.size(); ++i) {
      locs(i, LocationBatch::x) -= offset.x();
      locs(i, LocationBatch::y) -= offset.y();
      locs(i, LocationBatch::z) -= offset.z();
    }
    LocationBatch traj = track_locations(locs, tc);
    if (traj.empty())
      throw Error("class '" + cls.name + "': tracking the virtual PEPT locations of tracer " +
                  std::to_string(id) + " gave no trajectory");
    // One virtual tracer = one id, whatever pieces tracking cut the path into.
    traj.add_extra("tracer");
    for (double& v : traj.find_extra("tracer")->values) v = static_cast<double>(id);
    all.append(traj);
  }
  return all;
}

}  // namespace

std::string_view to_string(DataSource s) noexcept {
  switch (s) {
    case DataSource::trajectories:
      return "trajectories";
    case DataSource::locations:
      return "locations";
    case DataSource::lors:
      return "lors";
    case DataSource::dem:
      return "dem";
    case DataSource::virtual_pept:
      return "virtual_pept";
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
  // DEM dumps: all files of the class are one run (io::LiggghtsDumpReader reads them in order).
  std::size_t dumps = 0;
  for (const auto& path : cls.data) dumps += io::detect_format(path) == io::Format::liggghts;
  if (dumps > 0 && dumps < cls.data.size())
    throw InputError::at_line(
        config.source.string(), cls.line,
        "class '" + cls.name + "': data mixes LIGGGHTS dumps with other files");
  if (dumps == 0 && cls.dem_key_line > 0)
    throw InputError::at_line(config.source.string(), cls.dem_key_line,
                              "class '" + cls.name +
                                  "': DEM keys (select_*, tracer_ids, dem_*, "
                                  "virtual_pept) need LIGGGHTS dumps as data, but " +
                                  cls.data.front().string() + " is " +
                                  std::string(io::to_string(io::detect_format(cls.data.front()))));
  if (dumps > 0) {
    all = dem_trajectories(config, cls, kind, read, cancel);
    if (all.empty())
      throw InputError::in_file(cls.data.front().string(),
                                "class '" + cls.name + "': the selection keeps no particle");
  }
  for (const auto& path : cls.data) {
    if (dumps > 0) break;
    throw_if_cancelled(cancel);
    const io::SourceInfo info = io::probe(path);
    LocationBatch traj;
    if (info.kind == io::DataKind::lors) {
      const LocationBatch locs = reconstruct_lors(path, config.reconstruct, read, cancel);
      if (locs.empty()) throw InputError::in_file(path.string(), "reconstruction gave no location");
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

namespace {

/// Tracer groups for the scatter between tracers: at most this many, tracer rank mod G.
constexpr std::size_t kTracerGroups = 16;

/// A class's tracers in G = min(tracers, kTracerGroups) groups (by the rank of the tracer
/// id, modulo G), each binned on its own over the whole time line: independent repeats of
/// the experiment with fewer tracers. Empty for a class of one tracer. Groups that give no
/// usable grid (too few samples) are left out.
std::vector<grid::ClassGrid> tracer_group_grids(const LocationBatch& traj,
                                                const grid::GridOptions& go,
                                                const grid::BlockOptions& blocks) {
  std::vector<grid::ClassGrid> out;
  const ExtraColumn* tr = traj.find_extra("tracer");
  if (!tr) return out;
  std::vector<double> ids(tr->values.begin(), tr->values.end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (ids.size() < 2) return out;
  const std::size_t groups = std::min(ids.size(), kTracerGroups);
  std::vector<LocationBatch> rows(groups);
  for (auto& g : rows)
    for (const auto& e : traj.extras()) g.add_extra(e.name);
  for (std::size_t i = 0; i < traj.size();) {
    const double id = tr->values[i];
    std::size_t j = i + 1;
    while (j < traj.size() && tr->values[j] == id) ++j;  // a run of one tracer's rows
    const auto rank =
        static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
    rows[rank % groups].append(traj, i, j - i);
    i = j;
  }
  grid::BlockOptions one = blocks;
  one.count = 1;
  one.block_ms = 0.0;
  for (auto& g : rows) {
    try {
      out.push_back(grid::bin_class(g, go, one).total);
    } catch (const OptionError&) {
      throw;
    } catch (const Error&) {
      // A group without usable samples is no repeat of the experiment: leave it out.
    }
  }
  if (out.size() < 2) out.clear();
  return out;
}

/// Raises each class's standard errors to the scatter between its tracer groups where that
/// is larger (a tracer keeps to its layer of the charge for longer than a time block, so
/// time blocks alone understate the uncertainty of a class seen through a few tracers),
/// then recombines the totals in quadrature. Returns the notes to report.
std::vector<std::string> apply_tracer_scatter(
    PowerResult& power, const std::vector<std::vector<grid::ClassGrid>>& groups,
    const grid::ClassGrid& charge, const PowerOptions& po) {
  std::vector<std::string> notes;
  std::array<std::vector<char>, 3> masks;
  if (power.has_velocity) {
    masks[0] = cell_set(charge, CellSet::all, po);
    masks[1] = cell_set(charge, CellSet::rising, po);
    masks[2] = cell_set(charge, CellSet::en_masse, po);
  }
  for (std::size_t k = 0; k < power.classes.size(); ++k) {
    if (groups[k].size() < 2) continue;
    ClassPower& cp = power.classes[k];
    std::string raised;
    for (std::size_t e = 0; e < kEstimators.size(); ++e) {
      const Estimator est = kEstimators[e];
      if (!power.has_velocity && est != Estimator::lever_arm) continue;
      std::vector<double> v;
      for (const grid::ClassGrid& g : groups[k]) {
        switch (est) {
          case Estimator::cellwise_all:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[0], po));
            break;
          case Estimator::cellwise_rising:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[1], po));
            break;
          case Estimator::cellwise_en_masse:
            v.push_back(cellwise_power(g, cp.mass_kg, masks[2], po));
            break;
          case Estimator::lever_arm:
            v.push_back(lever_arm_power(g, cp.mass_kg, po));
            break;
          case Estimator::energy:
            v.push_back(energy_power(g, cp.mass_kg, masks[1], po).total());
            break;
        }
      }
      const double se = block_stderr(v);
      if (se > cp.estimates[e].stderr_w) {
        cp.estimates[e].stderr_w = se;
        raised += (raised.empty() ? "" : ", ") + std::string(to_string(est));
      }
    }
    if (!raised.empty())
      notes.push_back("class '" + cp.name + "': the scatter between " +
                      std::to_string(groups[k].size()) +
                      " groups of its tracers is larger than the time-block standard error of " +
                      raised + "; the larger is reported");
  }
  for (std::size_t e = 0; e < kEstimators.size(); ++e) {
    double ss = 0.0;
    for (const ClassPower& cp : power.classes)
      ss += cp.estimates[e].stderr_w * cp.estimates[e].stderr_w;
    power.total[e].stderr_w = std::sqrt(ss);
  }
  return notes;
}

}  // namespace

ExperimentResult run_experiment(const config::ExperimentConfig& config, CancelFlag cancel) {
  ExperimentResult res;
  res.config = config;

  // Measured power first: it fixes the mean speed.
  const auto& mc = config.measurement;
  const TimeSeries torque = crop(read_loaded_torque(mc), config.t_begin_s, config.t_end_s);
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
  std::vector<std::vector<grid::ClassGrid>> tracer_groups;  // per class, see tracer_group_grids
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
      tracer_groups.push_back(tracer_group_grids(traj, config.grid, blocks));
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
  for (auto& note : apply_tracer_scatter(res.power, tracer_groups, res.charge, po))
    res.notes.push_back(std::move(note));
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
  res.regime =
      operating_regime(res.speed_rpm, 1e-3 * config.mill.diameter_mm, 1e-3 * config.mill.length_mm,
                       res.charge_mass_kg, config.bulk_density_kg_m3, 1e-3 * d_min, config.power.g);
  return res;
}

}  // namespace peptflow::power
