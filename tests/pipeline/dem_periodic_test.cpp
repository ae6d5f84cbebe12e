// Virtual PEPT of a DEM tracer that crosses the periodic boundary of its slice: the camera and
// the tracker see the unwrapped path, the binning the slice.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/pipeline/classes.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;

namespace {

constexpr double kPi = 3.14159265358979323846;

/// Particle 7 circles at 1 rev/s, radius 20 mm, about (-15, y, 0) mm and drifts along the
/// periodic y of a 12 mm slice at `drift` mm/ms, its y wrapped into [0, 12) mm as LIGGGHTS
/// writes it. SI units, a step every 0.5 ms.
void write_drifting_dump(const fs::path& path, double drift, double duration_ms) {
  std::ofstream out(path);
  const double omega = 2.0 * kPi;
  const auto steps = static_cast<long>(std::llround(duration_ms / 0.5));
  for (long k = 0; k <= steps; ++k) {
    const double t = 5e-4 * static_cast<double>(k);
    const double a = omega * t;
    const double x = 1e-3 * (-15.0 + 20.0 * std::sin(a)), z = 1e-3 * 20.0 * std::cos(a);
    const double y = 1e-3 * std::fmod(6.0 + drift * 1e3 * t, 12.0);
    out << "ITEM: TIMESTEP\n"
        << 1000 + 50 * k << "\nITEM: NUMBER OF ATOMS\n1\n"
        << "ITEM: BOX BOUNDS ff pp ff\n-0.06 0.06\n0 0.012\n-0.06 0.06\n"
        << "ITEM: ATOMS id type radius x y z vx vy vz\n"
        << fmt::format("7 1 0.002 {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g}\n", x, y, z,
                       0.02 * omega * std::cos(a), drift, -0.02 * omega * std::sin(a));
  }
}

}  // namespace

TEST_CASE("virtual PEPT unwraps the periodic DEM boundary before tracking", "[dem][periodic]") {
  const fs::path dir = test::fresh_dir("dem_periodic");
  const double drift = 0.01;  // mm/ms: 40 mm in 4 s, 3 crossings of the 12 mm slice
  write_drifting_dump(dir / "drift.dump", drift, 4000.0);
  {
    std::ofstream t(dir / "torque.csv");
    t << "time_s,torque_Nm\n";
    for (int k = 0; k <= 400; ++k) t << 0.01 * k << ",0.01\n";
  }
  test::write_file(dir / "vp.ini", R"([mill]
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
mass = 0.01
data = drift.dump
tracer_ids = 7
dem_dt_s = 1e-5
dem_step_origin = 1000
virtual_pept = true
[measurement]
torque_log = torque.csv
empty_torque = 0
[reconstruct]
sample_size = 200
[virtual_pept]
seed = 3
)");
  const auto cfg = config::load_experiment(dir / "vp.ini");
  pipeline::ClassTracking tracking;
  const LocationBatch traj =
      pipeline::class_trajectories(cfg, cfg.classes[0], nullptr, nullptr, nullptr, &tracking);
  CHECK(tracking.periodic_jumps == 3);
  REQUIRE(traj.size() > 100);
  // Mill frame: Z = y - 6 mm, back inside the slice; the axial velocity is the drift. A
  // crossing seen wrapped would put a jump of -12 mm into the velocity windows around it: the
  // mean axial velocity would drop by 3 x 12 mm / 4000 ms = 0.009 mm/ms, to about 0.001.
  double mean_vz = 0.0;
  const auto& vz = traj.find_extra("vz")->values;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    CHECK(std::abs(traj(i, LocationBatch::z)) <= 6.0);
    mean_vz += vz[i] / static_cast<double>(traj.size());
  }
  INFO(traj.size() << " rows, mean axial velocity " << mean_vz << " mm/ms");
  CHECK(std::abs(mean_vz - drift) < 0.002);
  // All of it is binned inside the mill's length.
  const auto r = pipeline::run_experiment(cfg);
  CHECK(r.classes[0].binned.total.fraction_outside() < 0.01);
}
