// DEM particles of a LIGGGHTS dump as trajectories or tracer paths (dem/particles.hpp).
#include "peptflow/dem/particles.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "peptflow/core/error.hpp"

namespace peptflow::dem {
namespace {

/// Drops the dump's `type` and `radius` columns (the binning does not use them; a DEM class
/// of thousands of particles is many rows).
void drop_dem_columns(LocationBatch& b) {
  auto& ex = b.extras();
  ex.erase(
      std::remove_if(ex.begin(), ex.end(),
                     [](const ExtraColumn& e) { return e.name == "type" || e.name == "radius"; }),
      ex.end());
}

bool has_velocity_columns(const LocationBatch& b) {
  return b.find_extra("vx") && b.find_extra("vy") && b.find_extra("vz");
}

}  // namespace

std::unique_ptr<io::LiggghtsDumpReader> open_dump(const std::vector<std::filesystem::path>& dumps,
                                                  const io::DumpReadOptions& options) {
  return std::make_unique<io::LiggghtsDumpReader>(dumps, options);
}

LocationBatch read_particles(io::LiggghtsDumpReader& dump, std::size_t every,
                             const std::filesystem::path& first_file, std::uint64_t& rows_read) {
  LocationBatch chunk, all;
  // Step by step, keeping every `every`-th step (the first one included).
  io::DumpStep step;
  for (std::size_t k = 0; dump.next_step(chunk, step); ++k) {
    if (k % every != 0) continue;
    // A copy: next_step refills `chunk` in place by column position, so its own columns
    // must stay as the reader laid them out.
    LocationBatch rows = chunk;
    drop_dem_columns(rows);
    rows_read += rows.size();
    all.append(rows);
  }
  if (!has_velocity_columns(all) && !all.empty())
    throw InputError::in_file(first_file.string(),
                              "the dump has no vx, vy, vz columns (dump custom ... vx vy vz)");
  return all;
}

std::map<std::int64_t, sim::Trajectory> read_tracer_paths(io::LocationReader& dump) {
  std::map<std::int64_t, sim::Trajectory> paths;
  LocationBatch chunk;
  while (dump.next(chunk, 1 << 16)) {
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
  return paths;
}

std::map<std::int64_t, sim::Trajectory> read_tracer_paths(io::LiggghtsDumpReader& dump,
                                                          PeriodicBox& box) {
  box = PeriodicBox{};
  std::map<std::int64_t, sim::Trajectory> paths;
  LocationBatch chunk;
  io::DumpStep step;
  bool first = true;
  while (dump.next_step(chunk, step)) {
    for (int a = 0; a < 3; ++a) {
      const double period = step.hi_mm[a] - step.lo_mm[a];
      if (first) {
        box.periodic[a] = step.periodic[a] && period > 0.0;
        box.lo_mm[a] = step.lo_mm[a];
        box.period_mm[a] = period;
      } else if (box.periodic[a] && (std::abs(step.lo_mm[a] - box.lo_mm[a]) > 1e-9 * period ||
                                     std::abs(period - box.period_mm[a]) > 1e-9 * period)) {
        throw InputError::at_line(step.path.string(), step.line,
                                  "the periodic box bounds along " + std::string(1, "xyz"[a]) +
                                      " change between steps: the paths cannot be unwrapped");
      }
    }
    first = false;
    const ExtraColumn* id = chunk.find_extra("tracer");
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      sim::Trajectory& tr = paths[static_cast<std::int64_t>(id->values[i])];
      const double t = chunk(i, LocationBatch::t);
      if (!tr.times_ms.empty() && t <= tr.times_ms.back()) continue;  // a repeated seam step
      tr.times_ms.push_back(t);
      tr.positions.emplace_back(chunk(i, LocationBatch::x), chunk(i, LocationBatch::y),
                                chunk(i, LocationBatch::z));
    }
  }
  return paths;
}

}  // namespace peptflow::dem
