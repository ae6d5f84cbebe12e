// peptflow info FILE... : what a recording holds.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cli_options.hpp"
#include "commands.hpp"
#include "interrupt.hpp"
#include "peptflow/io/gate_options.hpp"
#include "peptflow/io/reader.hpp"
#include "progress.hpp"
#include "read_flags.hpp"

namespace peptflow::cli {

namespace {

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

template <class Batch>
struct Stats {
  std::uint64_t rows = 0;
  Range t;
  Range x, y, z;  // both endpoints for LoRs
};

void print_common(const io::SourceInfo& info, std::uint64_t rows, const Range& t) {
  fmt::print("  format      {}\n", io::to_string(info.format));
  fmt::print("  holds       {}\n", io::to_string(info.kind));
  if (info.paths.size() > 1) {
    fmt::print("  parts       {}\n", info.paths.size());
    for (const auto& p : info.paths) fmt::print("                {}\n", p.string());
  }
  fmt::print("  columns     {}\n", fmt::join(info.columns, ","));
  fmt::print("  rows        {}\n", rows);
  if (t.valid()) {
    const double span = t.hi - t.lo;
    fmt::print("  time        {} .. {} ms (span {:.4g} s)\n", t.lo, t.hi, span / 1000.0);
    if (span > 0)
      fmt::print("  rate        {:.6g} {}/s\n", static_cast<double>(rows) / (span / 1000.0),
                 info.kind == io::DataKind::lors ? "LoRs" : "locations");
  }
  if (info.separation_mm) fmt::print("  separation  {} mm\n", *info.separation_mm);
  // What a reader kept from a header (f(opt), ADAC clock, GATE width); HDF5 provenance is
  // longer and read with h5dump.
  if (info.format != io::Format::hdf5)
    for (const auto& [name, value] : info.attributes)
      fmt::print("  attribute   {} = {}\n", name, value);
}

void print_range(const char* name, const Range& r) {
  if (r.valid()) fmt::print("  {:<11} {:.6g} .. {:.6g} mm\n", name, r.lo, r.hi);
}

}  // namespace

int run_info(const std::vector<std::string>& args) {
  po::options_description visible("options");
  std::string format = "auto", gate_axes = "xyz";
  io::ReadOptions options;
  visible.add_options()("format", po::value(&format)->default_value("auto"),
                        io::format_help().c_str())(
      "gate-axes", po::value(&gate_axes)->default_value(gate_axes),
      "GATE coincidences: GATE axes as camera x, y, z (xyz; yzx puts GATE x, the Forte heads' "
      "normal, on camera z)")(
      "dem-dt", po::value(&options.dump.dt_s),
      "LIGGGHTS dumps: the simulation time step (s); t = (step - origin) * dt. Needed unless "
      "the dump has ITEM: TIME")("dem-step-origin",
                                 po::value(&options.dump.step_origin)->default_value(0),
                                 "LIGGGHTS dumps: the timestep taken as t = 0")(
      "dem-length-to-mm", po::value(&options.dump.length_to_mm)->default_value(1000.0),
      "LIGGGHTS dumps: mm per dump length unit (1000 for SI)");
  ModularFlags modular;
  add_modular_flags(visible, modular);
  po::options_description hidden;
  std::vector<std::string> inputs;
  const po::positional_options_description pos = positional_inputs(hidden, inputs);
  parse_command_line("info", "FILE... [--format F]",
                     "Reads each recording to its end and prints its format, rows, time span,\n"
                     "spatial bounds, LoR rate and detector separation where known. Several\n"
                     "parts of one ADAC recording (x.da01 x.da02 ...) are one recording. A\n"
                     "LIGGGHTS dump (first line ITEM: TIMESTEP) is described as particle\n"
                     "locations (in mm and ms; give --dem-dt) with its step count.",
                     visible, hidden, pos, args);
  options.format = io::format_from_string(format);
  options.gate_axes = io::gate_axes_from_string(gate_axes);
  apply_modular_flags(modular, options);

  // Each argument is its own recording, except that ADAC parts come in as one.
  for (const auto& input : inputs) {
    const io::SourceInfo probed = io::probe(input, options);
    if (probed.kind == io::DataKind::lors) {
      auto reader = io::open_lors({input}, options);
      LorBatch batch;
      Stats<LorBatch> s;
      Progress progress("info");
      while (reader->next(batch, 1 << 16)) {
        check_interrupted();
        s.rows += batch.size();
        progress.add(batch.size());
        for (std::size_t i = 0; i < batch.size(); ++i) {
          s.t.add(batch(i, LorBatch::t));
          s.x.add(batch(i, LorBatch::x1)), s.x.add(batch(i, LorBatch::x2));
          s.y.add(batch(i, LorBatch::y1)), s.y.add(batch(i, LorBatch::y2));
          s.z.add(batch(i, LorBatch::z1)), s.z.add(batch(i, LorBatch::z2));
        }
      }
      progress.finish();
      fmt::print("{}\n", input);
      print_common(reader->info(), s.rows, s.t);
      print_range("x", s.x), print_range("y", s.y), print_range("z", s.z);
      for (const auto& [name, count] : reader->counters())
        fmt::print("  counted     {}: {}\n", name, count);
    } else {
      std::unique_ptr<io::LocationReader> reader;
      try {
        reader = io::open_locations({input}, options);
      } catch (const InputError& e) {
        if (probed.format == io::Format::liggghts && !(options.dump.dt_s > 0.0) &&
            e.reason().find("ITEM: TIME") != std::string::npos)
          throw InputError::in_file(e.path(),
                                    "a dump without ITEM: TIME: give its time step with --dem-dt");
        throw;
      }
      LocationBatch batch;
      Stats<LocationBatch> s;
      while (reader->next(batch, 1 << 16)) {
        check_interrupted();
        s.rows += batch.size();
        for (std::size_t i = 0; i < batch.size(); ++i) {
          s.t.add(batch(i, LocationBatch::t));
          s.x.add(batch(i, LocationBatch::x));
          s.y.add(batch(i, LocationBatch::y));
          s.z.add(batch(i, LocationBatch::z));
        }
      }
      fmt::print("{}\n", input);
      print_common(reader->info(), s.rows, s.t);
      print_range("x", s.x), print_range("y", s.y), print_range("z", s.z);
      for (const auto& [name, count] : reader->counters())
        fmt::print("  counted     {}: {}\n", name, count);
    }
  }
  return 0;
}

}  // namespace peptflow::cli
