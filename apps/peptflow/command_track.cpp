// peptflow track IN... -o OUT : tracer ids, filters and velocities for locations.
#include <fmt/format.h>

#include <chrono>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/core/huge_pages.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::cli {
namespace {

/// The flag of a TrackOptions field that validate() refuses: errors name what the user typed.
std::string track_flag(const std::string& field) {
  static const std::pair<const char*, const char*> flags[] = {
      {"max_error_mm", "--max-error"},
      {"min_n_used", "--min-n-used"},
      {"t_min_ms", "--t-min"},
      {"t_max_ms", "--t-max"},
      {"max_gap_ms", "--max-gap-ms"},
      {"max_speed_mm_per_ms", "--max-speed"},
      {"max_jump_mm", "--max-jump"},
      {"frame_ms", "--frame-ms"},
      {"crossing_mm", "--crossing-mm"},
      {"expected_tracers", "--tracers"},
      {"relink_max_gap_ms", "--relink-gap-ms"},
      {"min_segment_points", "--min-points"},
      {"prediction", "--prediction"},
      {"window", "--window"},
      {"window_ms", "--window-ms"},
      {"degree", "--degree"}};
  for (const auto& [name, flag] : flags)
    if (field == name) return flag;
  return field;
}

}  // namespace

int run_track(const std::vector<std::string>& args) {
  track::TrackOptions o;
  std::string output, format = "auto", prediction = "constant_velocity";
  double max_gap = o.link.max_gap_ms;
  bool no_velocity = false, weight = false;
  po::options_description visible("options");
  auto add = visible.add_options();
  add("output,o", po::value(&output)->required(), "output file: .csv or .h5");
  add("format", po::value(&format)->default_value(format), io::format_help().c_str());
  add("max-error", po::value(&o.filter.max_error_mm), "drop locations with error above this (mm)");
  add("min-n-used", po::value(&o.filter.min_n_used), "drop locations from fewer LoRs than this");
  add("t-min", po::value(&o.filter.t_min_ms), "drop locations before this time (ms)");
  add("t-max", po::value(&o.filter.t_max_ms), "drop locations after this time (ms)");
  add("max-gap-ms", po::value(&max_gap)->default_value(max_gap),
      "a longer gap ends a track and splits velocity windows (ms)");
  add("max-speed",
      po::value(&o.link.max_speed_mm_per_ms)->default_value(o.link.max_speed_mm_per_ms),
      "fastest plausible tracer speed (mm/ms = m/s)");
  add("max-jump", po::value(&o.link.max_jump_mm)->default_value(o.link.max_jump_mm),
      "noise allowance added to every gate (mm)");
  add("frame-ms", po::value(&o.link.frame_ms)->default_value(o.link.frame_ms),
      "locations this close in time are assigned jointly (ms; 0: equal times)");
  add("crossing-mm", po::value(&o.link.crossing_mm)->default_value(o.link.crossing_mm),
      "tracks closer than this coast through the crossing (mm; 0: off)");
  add("tracers", po::value(&o.link.expected_tracers)->default_value(0),
      "number of tracers if known (0: unknown)");
  add("relink-gap-ms",
      po::value(&o.link.relink_max_gap_ms)->default_value(o.link.relink_max_gap_ms),
      "longest gap that re-linking bridges (ms; 0: no re-linking)");
  add("min-points", po::value(&o.link.min_segment_points)->default_value(o.link.min_segment_points),
      "tracks with fewer locations are dropped as noise");
  add("prediction", po::value(&prediction)->default_value(prediction),
      "constant_velocity or constant_position");
  add("window", po::value(&o.velocity.window)->default_value(o.velocity.window),
      "points per velocity fit (odd)");
  add("window-ms", po::value(&o.velocity.window_ms)->default_value(0.0),
      "velocity fit window in ms instead of points (0: use --window)");
  add("degree", po::value(&o.velocity.degree)->default_value(o.velocity.degree),
      "degree of the local polynomial (1-3)");
  add("weight-by-error", po::bool_switch(&weight), "weight velocity fits by 1/error^2");
  add("no-velocity", po::bool_switch(&no_velocity), "only assign tracer ids");
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  parse_command_line(
      "track", "IN... -o OUT",
      "Gives every location a stable tracer id (multi-target tracking with optimal\n"
      "assignment, then re-linking after gaps and crossings), filters on error, LoR count\n"
      "and time, and adds velocities vx, vy, vz (mm/ms) from sliding local polynomial fits\n"
      "on the real times. Locations without enough neighbours for a fit are dropped and\n"
      "counted. Output columns: t,x,y,z,error,n_used, the input's extras, tracer,vx,vy,vz.",
      visible, hidden, pos, args);
  o.link.max_gap_ms = max_gap;
  o.velocity.max_gap_ms = max_gap;
  o.velocity.weight_by_error = weight;
  o.compute_velocity = !no_velocity;
  try {
    o.link.prediction = track::prediction_model_from_string(prediction);
    o.validate();  // before reading anything
  } catch (const OptionError& e) {
    throw UsageError{"track: option '" + track_flag(e.option()) + "': " + e.reason() +
                     " (see 'peptflow track --help')"};
  }

  io::ReadOptions ropts;
  ropts.format = io::format_from_string(format);
  const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());
  io::WriteOptions wopts;
  wopts.provenance.sources = inputs;
  wopts.provenance.command = "peptflow track";
  wopts.provenance.options = fmt::format(
      "max_error_mm={} min_n_used={} max_gap_ms={} max_speed_mm_per_ms={} max_jump_mm={} "
      "frame_ms={} crossing_mm={} expected_tracers={} relink_max_gap_ms={} min_segment_points={} "
      "prediction={} window={} window_ms={} degree={} weight_by_error={}",
      o.filter.max_error_mm, o.filter.min_n_used, max_gap, o.link.max_speed_mm_per_ms,
      o.link.max_jump_mm, o.link.frame_ms, o.link.crossing_mm, o.link.expected_tracers,
      o.link.relink_max_gap_ms, o.link.min_segment_points, track::to_string(o.link.prediction),
      o.velocity.window, o.velocity.window_ms, o.velocity.degree, weight);
  io::output_format(output, wopts);

  // Tracking needs the whole record (re-linking spans gaps): read it into memory.
  const auto start = std::chrono::steady_clock::now();
  auto reader = io::open_locations(paths, ropts);
  LocationBatch all, chunk;
  if (const auto n = reader->info().declared_rows)  // room for the rows: no regrowing
    detail::reserve_with_huge_pages(all.storage(), std::min<std::uint64_t>(*n, 1u << 24) * 6);
  while (reader->next(chunk, 1 << 16)) {
    check_interrupted();
    all.append(chunk);
  }
  const track::TrackResult result = track::track(all, o);
  check_interrupted();
  const double secs =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  auto writer = io::create_location_writer(output, wopts);
  writer->set_attribute("track_report", result.report());
  writer->write(result.trajectories);
  check_interrupted();
  writer->commit();
  fmt::print("{}", result.report());
  fmt::print("wrote {} locations of {} tracers to {} ({:.3g} s, {:.3g} locations/s)\n",
             result.trajectories.size(), result.link.tracers, output, secs,
             secs > 0 ? static_cast<double>(all.size()) / secs : 0.0);
  return 0;
}

}  // namespace peptflow::cli
