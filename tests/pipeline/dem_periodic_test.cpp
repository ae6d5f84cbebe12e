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
#include "pipeline/dem_slice.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;

constexpr double kPi = 3.14159265358979323846;

TEST_CASE("virtual PEPT unwraps the periodic DEM boundary before tracking", "[dem][periodic]") {
  const fs::path dir = test::fresh_dir("dem_periodic");
  const double drift = 0.01;  // mm/ms: 40 mm in 4 s, 3 crossings of the 12 mm slice
  // Particle 7 circles at 1 rev/s, radius 20 mm, about (-15, y, 0) mm and drifts along the
  // periodic y of the 12 mm slice.
  test::write_slice_dump(dir / "drift.dump", -15.0, 20.0, 2.0 * kPi, 0.5, 4000.0, drift);
  test::write_constant_torque(dir / "torque.csv", 0.01);
  test::write_file(dir / "vp.ini", test::slice_ini_head(0.01, "drift.dump") + R"(virtual_pept = true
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
