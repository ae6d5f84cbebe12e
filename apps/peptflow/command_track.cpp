// peptflow track IN... -o OUT : tracer ids, filters and velocities for locations.
#include <fmt/format.h>

#include <chrono>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/track/track.hpp"

namespace peptflow::cli {

int run_track(const std::vector<std::string>& args) {
  const auto& table = track::track_option_table();
  track::TrackOptions o;
  std::string output, format = "auto";
  bool no_velocity = false;
  po::options_description visible("options");
  auto add = visible.add_options();
  add("output,o", po::value(&output)->required(), "output file: .csv or .h5");
  add("format", po::value(&format)->default_value(format), io::format_help().c_str());
  add_table_flags(visible, table, o);
  visible.add_options()("no-velocity", po::bool_switch(&no_velocity), "only assign tracer ids");
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  const po::variables_map vm = parse_command_line(
      "track", "IN... -o OUT",
      "Gives every location a stable tracer id (multi-target tracking with optimal\n"
      "assignment, then re-linking after gaps and crossings), filters on error, LoR count\n"
      "and time, and adds velocities vx, vy, vz (mm/ms) from sliding local polynomial fits\n"
      "on the real times. Locations without enough neighbours for a fit are dropped and\n"
      "counted. Output columns: t,x,y,z,error,n_used, the input's extras, tracer,vx,vy,vz.",
      visible, hidden, pos, args);
  o.compute_velocity = !no_velocity;
  apply_table_flags("track", vm, table, o);  // before reading anything

  io::ReadOptions ropts;
  ropts.format = io::format_from_string(format);
  const std::vector<std::filesystem::path> paths(inputs.begin(), inputs.end());
  io::WriteOptions wopts;
  wopts.provenance.sources = inputs;
  wopts.provenance.command = "peptflow track";
  wopts.provenance.options = o.to_string();
  io::output_format(output, wopts);

  // Tracking needs the whole record (re-linking spans gaps): read it into memory.
  const auto start = std::chrono::steady_clock::now();
  auto reader = io::open_locations(paths, ropts);
  LocationBatch all, chunk;
  // The declared rows in one read straight into `all` (no chunk copied over); the rest,
  // if the files hold more, in chunks after.
  if (const auto n = reader->info().declared_rows; n && *n > 0)
    reader->next(all, static_cast<std::size_t>(std::min<std::uint64_t>(*n, 1u << 24)));
  while (reader->next(chunk, 1 << 16)) {
    check_interrupted();
    all.append(chunk);
  }
  const std::size_t n_read = all.size();
  // The records are read only to be tracked: the chain works in their memory.
  const track::TrackResult result = track::track(std::move(all), o);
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
             secs > 0 ? static_cast<double>(n_read) / secs : 0.0);
  return 0;
}

}  // namespace peptflow::cli
