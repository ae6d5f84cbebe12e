// Each class of an experiment: data -> mill-frame trajectories -> grids (pipeline/classes.hpp).
#include "peptflow/pipeline/classes.hpp"

#include <algorithm>
#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/dem/particles.hpp"
#include "peptflow/dem/virtual_pept.hpp"
#include "peptflow/grid/mill_frame.hpp"
#include "peptflow/io/memory.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/power/uncertainty.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/track/periodic.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::pipeline {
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

/// Tracks locations; the velocity window is [track]'s, else 1/20 of a revolution in time
/// (widened to kMinVelocityPoints where the location rate is too low), else 11 points.
LocationBatch track_locations(const LocationBatch& locations, const config::TrackConfig& tc,
                              ClassTracking& tracking) {
  track::TrackOptions to = tc.options;
  if (!tc.velocity_window_given && tracking.mill_speed_rpm > 0.0) {
    to.velocity.window_ms = config::kVelocityWindowRevolutions * 60000.0 / tracking.mill_speed_rpm;
    to.velocity.min_points = config::kMinVelocityPoints;
  }
  track::TrackResult r = track::track(locations, to);
  tracking.velocity_window_ms = to.velocity.window_ms;
  tracking.rows += r.velocity.rows_with_velocity;
  tracking.widened_rows += r.velocity.widened_rows;
  tracking.widened_span_ms += r.velocity.widened_span_ms;
  return std::move(r.trajectories);
}

/// Adds the column `physical_tracer` (grid/eulerian.hpp): `one` for every row (the file's
/// tracker fragments are pieces of one tracer), or each row's `tracer` id.
void set_physical_tracers(LocationBatch& b, std::optional<double> one) {
  const std::size_t c = b.add_extra("physical_tracer");
  const ExtraColumn* tracer = b.find_extra("tracer");
  std::vector<double>& v = b.extras()[c].values;
  for (std::size_t i = 0; i < b.size(); ++i) v[i] = one ? *one : tracer->values[i];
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

/// A DEM class: all selected particles as trajectories (the dump's vx, vy, vz), or each of
/// tracer_ids through the simulated camera, reconstruction and tracking (virtual PEPT).
/// Returns camera-frame (= DEM-frame) trajectories with `tracer` = particle id.
LocationBatch dem_trajectories(const config::ExperimentConfig& config,
                               const config::ClassConfig& cls, DataSource& kind,
                               std::uint64_t& read, CancelFlag cancel, ClassTracking& tracking) {
  std::unique_ptr<io::LiggghtsDumpReader> reader;
  try {
    reader = dem::open_dump(cls.data, cls.dump);
  } catch (const InputError& e) {
    if (!(cls.dump.dt_s > 0.0) && e.reason().find("ITEM: TIME") != std::string::npos)
      throw InputError::at_line(config.source.string(), cls.line,
                                "class '" + cls.name + "': " + e.path() +
                                    " has no ITEM: TIME: give its time step as class.dem_dt_s");
    throw;
  }
  if (!cls.virtual_pept) {
    kind = DataSource::dem;
    return dem::read_particles(*reader, cls.dem_every, cls.data.front(), read);
  }
  kind = DataSource::virtual_pept;
  const auto& vp = config.virtual_pept;
  dem::VirtualPeptOptions vo;
  vo.camera = vp.camera;
  vo.offset_mm =
      vp.offset_mm ? *vp.offset_mm : Eigen::Vector3d(vp.camera.centre() - config.mill.centre);
  vo.seed = vp.seed;
  config::TrackConfig tc = config.track;
  tc.options.link.expected_tracers = 1;  // one tracer per run
  dem::VirtualPeptStages stages;
  stages.reconstruct = [&](io::LorReader& lors) {
    return reconstruct_lors(lors, config.reconstruct, read, cancel);
  };
  stages.track = [&](const LocationBatch& locs) { return track_locations(locs, tc, tracking); };
  // Periodic boundaries: the camera and the tracker follow the unwrapped paths; the tracked
  // rows are wrapped back into the slice for binning.
  dem::PeriodicBox box;
  auto paths = dem::read_tracer_paths(*reader, box);
  for (auto& [id, path] : paths)
    for (int a = 0; a < 3; ++a)
      if (box.periodic[a])
        tracking.periodic_jumps += track::unwrap_periodic(path.positions, a, box.period_mm[a]);
  LocationBatch traj = dem::virtual_pept(std::move(paths), cls.dump.select.ids, vo, stages,
                                         "class '" + cls.name + "'", cls.data.front().string());
  for (int a = 0; a < 3; ++a)
    if (box.periodic[a]) track::wrap_periodic(traj, a, box.lo_mm[a], box.period_mm[a]);
  return traj;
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

LocationBatch class_trajectories(const config::ExperimentConfig& config,
                                 const config::ClassConfig& cls, DataSource* source,
                                 std::uint64_t* rows_read, CancelFlag cancel,
                                 ClassTracking* tracking_out) {
  ClassTracking tracking;
  if (tracking_out) tracking.mill_speed_rpm = tracking_out->mill_speed_rpm;
  if (!(tracking.mill_speed_rpm > 0.0)) tracking.mill_speed_rpm = config.speed_rpm.value_or(0.0);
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
    all = dem_trajectories(config, cls, kind, read, cancel, tracking);
    if (all.empty())
      throw InputError::in_file(cls.data.front().string(),
                                "class '" + cls.name + "': the selection keeps no particle");
    set_physical_tracers(all, std::nullopt);  // DEM: one particle id = one physical tracer
  }
  for (const auto& path : cls.data) {
    if (dumps > 0) break;
    throw_if_cancelled(cancel);
    const io::SourceInfo info = io::probe(path);
    LocationBatch traj;
    // The tracker's ids are fragments of the file's tracer(s) unless it merged them into
    // the known count ([track] tracers); ids that came with trajectories are the data's own.
    bool ids_physical = config.track.options.link.expected_tracers > 0;
    if (info.kind == io::DataKind::lors) {
      const LocationBatch locs = reconstruct_lors(path, config.reconstruct, read, cancel);
      if (locs.empty()) throw InputError::in_file(path.string(), "reconstruction gave no location");
      traj = track_locations(locs, config.track, tracking);
      kind = DataSource::lors;
    } else {
      LocationBatch locs = io::read_all_locations({path});
      read += locs.size();
      if (has_velocity_columns(locs)) {
        ids_physical = locs.find_extra("tracer") != nullptr;
        traj = std::move(locs);
      } else {
        traj = track_locations(locs, config.track, tracking);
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
    set_physical_tracers(traj, ids_physical ? std::nullopt : std::optional(next_tracer));
    next_tracer = max_id + 1.0;
    all.append(traj);
  }
  if (source) *source = kind;
  if (rows_read) *rows_read = read;
  if (tracking_out) *tracking_out = tracking;
  LocationBatch ranged = in_time_range(all, config.t_begin_s, config.t_end_s);
  if (ranged.empty())
    throw Error("class '" + cls.name + "': no trajectory rows inside the [time] range");
  grid::MillFrame frame(config.mill);
  frame.to_mill(ranged);
  return ranged;
}

grid::BlockOptions experiment_blocks(const config::ExperimentConfig& config) {
  grid::BlockOptions blocks = config.blocks;
  if (config.t_begin_s) blocks.t_begin_ms = 1000.0 * *config.t_begin_s;
  if (config.t_end_s) blocks.t_end_ms = 1000.0 * *config.t_end_s;
  return blocks;
}

std::vector<ClassRun> bin_classes(const config::ExperimentConfig& config, const BinOptions& options,
                                  CancelFlag cancel) {
  std::vector<ClassRun> runs;
  for (const auto& cls : config.classes) {
    ClassRun run;
    run.name = cls.name;
    run.mass_kg = cls.mass_kg;
    run.diameter_mm = cls.diameter_mm;
    run.tracking.mill_speed_rpm = options.mill_speed_rpm;
    const LocationBatch traj =
        class_trajectories(config, cls, &run.source, &run.rows_read, cancel, &run.tracking);
    throw_if_cancelled(cancel);
    run.locations = traj.size();
    if (options.on_trajectories) options.on_trajectories(cls, traj);
    try {
      run.binned = grid::bin_class(traj, config.grid, options.blocks);
      if (options.tracer_groups) run.tracer_groups = power::tracer_group_grids(traj, config.grid);
      if (options.memory_window_ms > 0.0)
        run.memory_ms =
            power::memory_time_ms(traj, options.memory_window_ms, config.grid.max_gap_ms);
    } catch (const OptionError&) {
      throw;
    } catch (const Error& e) {
      throw Error("class '" + cls.name + "': " + e.what());
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

}  // namespace peptflow::pipeline
