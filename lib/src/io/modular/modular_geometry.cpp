// Modular camera: options, geometry files and pept's example set-up.
#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "peptflow/core/error.hpp"
#include "peptflow/io/modular.hpp"

namespace peptflow::io {

namespace {

bool unit(const std::array<double, 3>& a) {
  const double n = std::hypot(a[0], a[1], a[2]);
  return std::isfinite(n) && std::abs(n - 1.0) < 1e-9;
}

std::array<double, 3> normalised(std::array<double, 3> a) {
  const double n = std::hypot(a[0], a[1], a[2]);
  for (double& x : a) x /= n;
  return a;
}

}  // namespace

void ModularOptions::validate() const {
  if (!(tick_ms > 0) || !std::isfinite(tick_ms))
    throw OptionError("modular.tick_ms",
                      "is required: the length of one time tick in ms, which the file does not "
                      "say (--modular-tick-ms on the command line)");
  if (buckets.empty())
    throw OptionError("modular.geometry",
                      "is required: where the modules stand, which the file does not say "
                      "(--modular-geometry FILE on the command line; docs/formats-modular.md)");
  std::array<bool, 32> seen{};
  for (const auto& b : buckets) {
    if (b.bucket > 31) throw OptionError("modular.geometry", "a bucket number is above 31");
    if (seen[b.bucket])
      throw OptionError("modular.geometry", fmt::format("bucket {} is given twice", b.bucket));
    seen[b.bucket] = true;
    for (double x : b.origin)
      if (!std::isfinite(x))
        throw OptionError("modular.geometry",
                          fmt::format("bucket {}: the origin is not finite", b.bucket));
    if (!unit(b.u_axis) || !unit(b.v_axis))
      throw OptionError("modular.geometry",
                        fmt::format("bucket {}: the axes must be unit vectors", b.bucket));
  }
  for (const auto& [name, v] : {std::pair{"modular.block_pitch_mm", block_pitch_mm},
                                {"modular.segment_width_mm", segment_width_mm},
                                {"modular.plane_height_mm", plane_height_mm}})
    if (!(v > 0) || !std::isfinite(v)) throw OptionError(name, "must be a positive length (mm)");
  if (!std::isfinite(u_offset_mm)) throw OptionError("modular.u_offset_mm", "must be finite");
}

std::vector<ModularBucket> read_modular_geometry(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError("open", path.string(), "cannot open the geometry file");
  std::vector<ModularBucket> out;
  std::array<bool, 32> seen{};
  std::string line;
  for (std::uint64_t n = 1; std::getline(in, line); ++n) {
    if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream row(line);
    double v[10];
    int k = 0;
    while (k < 10 && row >> v[k]) ++k;
    std::string rest;
    if (k != 10 || (row.clear(), row >> rest))
      throw InputError::at_line(path.string(), n,
                                "expected 10 numbers: bucket ox oy oz ux uy uz vx vy vz");
    if (!(v[0] >= 0 && v[0] <= 31) || v[0] != std::floor(v[0]))
      throw InputError::at_line(path.string(), n, "the bucket must be a whole number 0..31");
    ModularBucket b;
    b.bucket = static_cast<std::uint32_t>(v[0]);
    if (seen[b.bucket])
      throw InputError::at_line(path.string(), n, fmt::format("bucket {} given twice", b.bucket));
    seen[b.bucket] = true;
    b.origin = {v[1], v[2], v[3]};
    b.u_axis = {v[4], v[5], v[6]};
    b.v_axis = {v[7], v[8], v[9]};
    for (const double x : v)
      if (!std::isfinite(x)) throw InputError::at_line(path.string(), n, "a value is not finite");
    for (auto* a : {&b.u_axis, &b.v_axis}) {
      if (std::hypot((*a)[0], (*a)[1], (*a)[2]) == 0)
        throw InputError::at_line(path.string(), n, "an axis is the zero vector");
      *a = normalised(*a);
    }
    out.push_back(b);
  }
  if (in.bad()) throw IoError("read", path.string(), "read error");
  if (out.empty()) throw InputError::in_file(path.string(), "no bucket in the geometry file");
  return out;
}

std::vector<ModularBucket> modular_pept_geometry() {
  std::vector<ModularBucket> g;
  for (std::uint32_t b = 0; b < 4; ++b) {
    const double y = (3.0 - b) * 95.0;
    g.push_back({b, {250, y, 0}, {0, 0, 1}, {0, 1, 0}});
    g.push_back({8 + b, {-250, y, 0}, {0, 0, -1}, {0, 1, 0}});
    g.push_back({16 + b, {0, y, -250}, {1, 0, 0}, {0, 1, 0}});
    g.push_back({24 + b, {0, y, 250}, {-1, 0, 0}, {0, 1, 0}});
  }
  return g;
}

}  // namespace peptflow::io
