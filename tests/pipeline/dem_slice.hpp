// tests/pipeline/dem_slice.hpp - the synthetic DEM slice of the virtual PEPT tests: a dump
// of a tracer circling in a 12 mm periodic slice, a constant torque log, and the [mill],
// [charge] and [class] head of its experiment file.
#pragma once

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

namespace peptflow::test {

/// Writes a dump of two particles every `every_ms` for `duration_ms`: id 7 on a circle of
/// `radius_mm` about the point (cx, y, 0) mm turning +omega about +y (like the shell of the
/// DEM frame), id 8 at rest at y = 6 mm. Particle 7's y is 6 mm plus `drift_mm_per_ms` times
/// the time, wrapped into the periodic [0, 12) mm of the slice as LIGGGHTS writes it. SI
/// units, steps 1000 + 50 k (dt 1e-5 s with every_ms = 0.5).
inline void write_slice_dump(const std::filesystem::path& path, double cx_mm, double radius_mm,
                             double omega, double every_ms, double duration_ms,
                             double drift_mm_per_ms = 0.0) {
  std::ofstream out(path);
  const auto steps = static_cast<long>(std::llround(duration_ms / every_ms));
  for (long k = 0; k <= steps; ++k) {
    const double t = 1e-3 * every_ms * static_cast<double>(k);
    const double a = omega * t;
    // Rotation about +y: d(x, z)/dt = omega (z, -x) about the centre.
    const double x = 1e-3 * (cx_mm + radius_mm * std::sin(a)), z = 1e-3 * radius_mm * std::cos(a);
    const double y = 1e-3 * std::fmod(6.0 + drift_mm_per_ms * 1e3 * t, 12.0);
    const double vx = 1e-3 * radius_mm * omega * std::cos(a),
                 vz = -1e-3 * radius_mm * omega * std::sin(a);
    out << "ITEM: TIMESTEP\n"
        << 1000 + 50 * k << "\nITEM: NUMBER OF ATOMS\n2\n"
        << "ITEM: BOX BOUNDS ff pp ff\n-0.06 0.06\n0 0.012\n-0.06 0.06\n"
        << "ITEM: ATOMS id type radius x y z vx vy vz\n"
        << fmt::format("7 1 0.002 {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}\n", x, y, z, vx,
                       drift_mm_per_ms, vz)
        << "8 1 0.002 0.01 0.006 -0.03 0 0 0\n";
  }
}

/// A torque log (time_s, torque_Nm) of `torque_nm`, every 10 ms for 4 s: a log needs at
/// least 2 samples per revolution of the slice's 60 rpm.
inline void write_constant_torque(const std::filesystem::path& path, double torque_nm) {
  std::ofstream t(path);
  t << "time_s,torque_Nm\n";
  for (int k = 0; k <= 400; ++k) t << 0.01 * k << "," << torque_nm << "\n";
}

/// [mill] (a 100 mm mill, 12 mm long, turning ccw at 60 rpm about +y through (0, 6, 0)),
/// [charge] and the head of one [class] `tracer` of 4 mm beads of `mass_kg`, with data
/// `data` = particle 7 of a slice dump (dem_dt_s 1e-5, dem_step_origin 1000). The test
/// adds the class's other keys and the sections after it.
inline std::string slice_ini_head(double mass_kg, const std::string& data) {
  return fmt::format(R"([mill]
centre = 0,6,0
axis = 0,1,0
up = 0,0,1
diameter = 100
length = 12
speed = 60
rotation = ccw
[charge]
bulk_density = 1500
[class]
name = tracer
diameter = 4
mass = {}
data = {}
tracer_ids = 7
dem_dt_s = 1e-5
dem_step_origin = 1000
)",
                     mass_kg, data);
}

}  // namespace peptflow::test
