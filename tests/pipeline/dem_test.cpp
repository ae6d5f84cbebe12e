// DEM dumps as class data: the tiny LIGGGHTS mill of data-samples/dem/tiny against its own
// shell torque, and virtual PEPT of a DEM tracer whose path is known exactly.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <map>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/power/shell_power.hpp"
#include "pipeline/dem_slice.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using power::Estimator;

namespace {

constexpr double kPi = 3.14159265358979323846;

fs::path tiny() { return test::data_dir() / "dem" / "tiny"; }

/// The tiny case: dt = 2e-5 s, rotation from step 15000 at omega = 10.113 rad/s about +y
/// (case.json), glass beads of 2500 kg/m^3, type 1 = 4 mm, type 2 = 6 mm.
constexpr double kDt = 2e-5;
constexpr std::int64_t kOrigin = 15000;
constexpr double kOmega = 10.113084004649936;
constexpr double kRpm = kOmega * 60.0 / (2.0 * kPi);
constexpr double kDensity = 2500.0;

/// Mass (kg) of the beads of `type` in the dump's first step.
double class_mass(int type, double diameter_m) {
  io::DumpReadOptions o;
  o.dt_s = kDt;
  o.step_origin = kOrigin;
  o.select.types = {type};
  io::LiggghtsDumpReader r({tiny() / "dump.mill"}, o);
  LocationBatch b;
  io::DumpStep step;
  REQUIRE(r.next_step(b, step));
  return static_cast<double>(b.size()) * kDensity * kPi * diameter_m * diameter_m * diameter_m /
         6.0;
}

std::string tiny_ini(double m1, double m2) {
  const std::string dump = (tiny() / "dump.mill").string();
  return fmt::format(R"([mill]
centre = 0,6,0            # the DEM frame: axis +y through the origin, slice 0..12 mm
axis = 0,1,0
up = 0,0,1                # gravity -z
diameter = 100
length = 12
speed = {rpm}
rotation = ccw            # the shell turns +omega about +y
[charge]
bulk_density = 1500
[class]
name = 4mm
diameter = 4
mass = {m1}
data = {dump}
select_type = 1
dem_dt_s = 2e-5
dem_step_origin = 15000
[class]
name = 6mm
diameter = 6
mass = {m2}
data = {dump}
select_radius_mm = 2.9, 3.1   # the 6 mm beads, by radius this time
dem_dt_s = 2e-5
dem_step_origin = 15000
[measurement]
torque_log = {torque}
dem_dt_s = 2e-5
dem_step_origin = 15000
empty_torque = 0
[grid]
nr = 10
ntheta = 36
[blocks]
count = 7
[time]
begin = 0.5
end = 1.2
)",
                     fmt::arg("rpm", kRpm), fmt::arg("m1", m1), fmt::arg("m2", m2),
                     fmt::arg("dump", dump), fmt::arg("torque", (tiny() / "torque.txt").string()));
}

}  // namespace

TEST_CASE("a LIGGGHTS dump is recognised, probed and opened as locations", "[dem]") {
  const fs::path dump = tiny() / "dump.mill";
  CHECK(io::detect_format(dump) == io::Format::liggghts);
  CHECK(io::format_from_string("liggghts") == io::Format::liggghts);
  // Probing needs no time step (the header is enough).
  const io::SourceInfo info = io::probe(dump);
  CHECK(info.format == io::Format::liggghts);
  CHECK(info.kind == io::DataKind::locations);
  CHECK(std::find(info.columns.begin(), info.columns.end(), "tracer") != info.columns.end());
  // Opening does: without it the error says so; with it, t = (step - origin) dt.
  CHECK_THROWS_WITH(io::read_all_locations({dump}), Catch::Contains("dt_s"));
  io::ReadOptions o;
  o.dump.dt_s = kDt;
  o.dump.step_origin = kOrigin;
  o.dump.select.ids = {42};
  const LocationBatch b = io::read_all_locations({dump}, o);
  REQUIRE(b.size() == 61);  // 61 dump steps, one particle
  CHECK(b(0, LocationBatch::t) == 0.0);
  CHECK(b(60, LocationBatch::t) == Approx(1200.0));
  // LoRs are not what a dump holds.
  CHECK_THROWS_AS(io::open_lors({dump}), InputError);
}

TEST_CASE("DEM classes: lever-arm power of the tiny mill equals the shell power -T_y omega",
          "[dem]") {
  const double m1 = class_mass(1, 0.004), m2 = class_mass(2, 0.006);
  // The case put equal masses into the two classes (0.0424 kg in all, to bead granularity).
  CHECK(m1 + m2 == Approx(0.0424).epsilon(0.05));
  const fs::path dir = test::fresh_dir("dem_tiny");
  test::write_file(dir / "tiny.ini", tiny_ini(m1, m2));
  const auto cfg = config::load_experiment(dir / "tiny.ini");
  REQUIRE(cfg.classes.size() == 2);
  CHECK(cfg.classes[0].dump.select.types == std::vector<int>{1});
  CHECK(cfg.classes[1].dump.select.radius_min_mm == 2.9);
  const auto r = pipeline::run_experiment(cfg);
  for (const auto& c : r.classes) {
    CHECK(c.source == pipeline::DataSource::dem);
    CHECK(c.binned.total.fraction_outside() < 1e-9);  // every bead centre is inside the shell
  }
  // Every particle of a class in every step: the selected rows of the 61 steps.
  CHECK(r.classes[0].rows_read % 61 == 0);
  CHECK(r.classes[0].binned.tracers + r.classes[1].binned.tracers == 329);

  // The truth: the mean torque of the contact forces on the shell after the start-up
  // transient, with the standard error of 0.1 s block means (20 torque rows each; the
  // torque's correlation time is that of the charge's surges, a few tens of ms).
  io::TorqueReadOptions to;
  to.dt_s = kDt;
  to.step_origin = kOrigin;
  const io::TorqueSeries torque = io::read_torque_log(tiny() / "torque.txt", to);
  const power::ShellPower shell = power::shell_power(torque, kOmega, 0.5, 1.2, 0.1);
  REQUIRE(shell.blocks == 7);
  REQUIRE(shell.power_W > 3.0 * shell.stderr_W);

  const auto& lever = r.power[Estimator::lever_arm];
  const double tol = 2.0 * std::hypot(shell.stderr_W, lever.stderr_w);
  INFO("shell power " << shell.power_W << " +- " << shell.stderr_W << " W, lever arm "
                      << lever.value_w << " +- " << lever.stderr_w << " W");
  CHECK(lever.stderr_w > 0.0);
  CHECK(std::abs(lever.value_w - shell.power_W) < tol);
  // The same torque log read as the [measurement] (drive torque = -T_y): positive, and the
  // mean over its whole revolution agrees with the shell power within the noise.
  INFO("measured " << r.measured.net_power_w << " W over " << r.measured.revolutions << " rev");
  CHECK(r.measured.net_power_w > 0.0);
  CHECK(std::abs(r.measured.net_power_w - shell.power_W) < 2.0 * 2.0 * shell.stderr_W);

  // Every 3rd dump step (steps 0, 3, ..., 60: 21 of 61): a third of the rows, the same
  // lever arm within the noise (the 60 ms sampling still resolves the 621 ms revolution).
  std::string every3 = tiny_ini(m1, m2);
  every3.replace(every3.find("select_type = 1\n"), 16, "select_type = 1\ndem_every = 3\n");
  every3.replace(every3.find("select_radius_mm"), 0, "dem_every = 3\n");
  test::write_file(dir / "every3.ini", every3);
  const auto r3 = pipeline::run_experiment(config::load_experiment(dir / "every3.ini"));
  CHECK(r3.classes[0].rows_read * 61 == r.classes[0].rows_read * 21);
  const auto& lever3 = r3.power[Estimator::lever_arm];
  INFO("every 3rd step: lever arm " << lever3.value_w << " +- " << lever3.stderr_w << " W");
  CHECK(std::abs(lever3.value_w - shell.power_W) <
        2.0 * std::hypot(shell.stderr_W, lever3.stderr_w));
}

TEST_CASE("DEM classes carry the dump's velocities, turned into the mill frame, in every step",
          "[dem]") {
  // Regression: the rows of later steps once had their velocity columns filled from the
  // dump's type and radius. Check every row against the dump itself: the mill frame of
  // this config maps DEM (x, y, z) to mill (X, Y, Z) = (x, z, -y) up to the centre, so the
  // velocities must be (vx, vz, -vy) of the same particle at the same time.
  const fs::path dir = test::fresh_dir("dem_tiny_velocities");
  test::write_file(dir / "tiny.ini", tiny_ini(0.02, 0.02));
  const auto cfg = config::load_experiment(dir / "tiny.ini");
  const LocationBatch mill = pipeline::class_trajectories(cfg, cfg.classes[0]);
  io::DumpReadOptions o;
  o.dt_s = kDt;
  o.step_origin = kOrigin;
  o.select.types = {1};
  io::LiggghtsDumpReader r({tiny() / "dump.mill"}, o);
  std::map<std::pair<long long, long long>, std::array<double, 3>> truth;  // (t us, id) -> v
  LocationBatch b;
  io::DumpStep step;
  while (r.next_step(b, step)) {
    const auto* id = b.find_extra("tracer");
    const auto *vx = b.find_extra("vx"), *vy = b.find_extra("vy"), *vz = b.find_extra("vz");
    for (std::size_t i = 0; i < b.size(); ++i)
      truth[{std::llround(1000.0 * b(i, LocationBatch::t)), std::llround(id->values[i])}] = {
          vx->values[i], vy->values[i], vz->values[i]};
  }
  const auto* id = mill.find_extra("tracer");
  const auto *vx = mill.find_extra("vx"), *vy = mill.find_extra("vy"), *vz = mill.find_extra("vz");
  REQUIRE(id);
  REQUIRE(vx);
  REQUIRE(mill.size() > 1000);
  std::size_t checked = 0, steps_late = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < mill.size(); ++i) {
    const auto it =
        truth.find({std::llround(1000.0 * mill(i, LocationBatch::t)), std::llround(id->values[i])});
    REQUIRE(it != truth.end());
    const auto& v = it->second;
    // Mill axes: X horizontal (rising side), Y up = DEM +z, Z along the axis = DEM +y.
    const double speed_dem = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    const double speed_mill =
        std::sqrt(vx->values[i] * vx->values[i] + vy->values[i] * vy->values[i] +
                  vz->values[i] * vz->values[i]);
    worst = std::max({worst, std::abs(speed_mill - speed_dem), std::abs(vy->values[i] - v[2]),
                      std::abs(std::abs(vz->values[i]) - std::abs(v[1]))});
    if (mill(i, LocationBatch::t) > 100.0) ++steps_late;
    ++checked;
  }
  INFO(checked << " rows, " << steps_late << " after 0.1 s; worst velocity difference " << worst
               << " m/s");
  CHECK(steps_late > checked / 2);
  CHECK(worst < 1e-12);
}

TEST_CASE("DEM keys need a dump; a dump without a time step names the key", "[dem]") {
  const fs::path dir = test::fresh_dir("dem_keys");
  std::string ini = tiny_ini(0.02, 0.02);
  // The first class's data is a CSV of locations: its DEM keys are an error at their line.
  test::write_file(dir / "loc.csv", "t,x,y,z\n0,0,0,0\n1,1,1,1\n");
  std::string csv = ini;
  csv.replace(csv.find("data = "), csv.find('\n', csv.find("data = ")) - csv.find("data = "),
              "data = loc.csv");
  test::write_file(dir / "csv.ini", csv);
  CHECK_THROWS_WITH(pipeline::run_experiment(config::load_experiment(dir / "csv.ini")),
                    Catch::Contains("csv.ini:16:") && Catch::Contains("need LIGGGHTS dumps"));
  // No dem_dt_s: the dump has no ITEM: TIME, the message names class.dem_dt_s.
  std::string no_dt = ini;
  no_dt.erase(no_dt.find("dem_dt_s = 2e-5\n"), 16);
  test::write_file(dir / "nodt.ini", no_dt);
  CHECK_THROWS_WITH(pipeline::run_experiment(config::load_experiment(dir / "nodt.ini")),
                    Catch::Contains("nodt.ini:11:") && Catch::Contains("class.dem_dt_s"));
}

TEST_CASE("virtual PEPT of a DEM tracer: locations on its path, lever arm of the particle",
          "[dem]") {
  // Particle 7 circles at 1 rev/s, radius 20 mm, about a point 15 mm on the rising side
  // (x = -15 mm in the DEM frame, X = +15 mm in the mill frame): its time-mean X is 15 mm
  // exactly, so the lever-arm power is Omega M g X = 2 pi (1/s) * 0.01 kg * 9.81 * 0.015 m.
  const fs::path dir = test::fresh_dir("dem_virtual");
  const double omega = 2.0 * kPi;  // 1 rev/s; dt 1e-5 s, one dump per 50 steps = 0.5 ms
  test::write_slice_dump(dir / "circle.dump", -15.0, 20.0, omega, 0.5, 4000.0);
  const double mass = 0.01, g = 9.81;
  const double exact = omega * mass * g * 0.015;
  // A torque log of exactly that power (for the measurement part of the chain).
  test::write_constant_torque(dir / "torque.csv", exact / omega);
  const std::string base =
      test::slice_ini_head(mass, "circle.dump") + fmt::format(R"([measurement]
torque_log = torque.csv
empty_torque = 0
revolutions_per_block = 1
[blocks]
count = 4
[power]
g = {g}
[reconstruct]
sample_size = 200
)",
                                                              fmt::arg("g", g));
  test::write_file(dir / "dem.ini", base);
  const std::string vp = base;
  test::write_file(dir / "vp.ini",
                   std::string(vp).replace(vp.find("dem_step_origin = 1000\n"), 23,
                                           "dem_step_origin = 1000\nvirtual_pept = true\n") +
                       "[virtual_pept]\nseed = 11\n");

  const auto dem = pipeline::run_experiment(config::load_experiment(dir / "dem.ini"));
  const auto cfg_vp = config::load_experiment(dir / "vp.ini");
  REQUIRE(cfg_vp.classes[0].virtual_pept);
  const auto vpt = pipeline::run_experiment(cfg_vp);
  REQUIRE(dem.classes[0].source == pipeline::DataSource::dem);
  REQUIRE(vpt.classes[0].source == pipeline::DataSource::virtual_pept);
  CHECK(dem.classes[0].binned.tracers == 1);
  CHECK(vpt.classes[0].binned.tracers == 1);

  // All-particle (the dump's own path): the exact lever arm to the sampling's precision.
  const auto& a = dem.power[Estimator::lever_arm];
  CHECK(a.value_w == Approx(exact).epsilon(1e-3));

  // Virtual PEPT: 10,000 LoRs/s at the centre of the default camera, 200 per location:
  // ~40 locations/s. Each location's error is a few mm at most (sigma 4 mm blur over
  // ~100 kept LoRs: ~0.5-1 mm per axis, worse along the camera's z).
  const LocationBatch traj = pipeline::class_trajectories(cfg_vp, cfg_vp.classes[0]);
  REQUIRE(traj.size() > 100);
  double sq = 0.0;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    // Mill frame: X = -x_dem, Y = z_dem; the truth at the location's time.
    const double ang = omega * 1e-3 * traj(i, LocationBatch::t);
    const double X = 15.0 - 20.0 * std::sin(ang), Y = 20.0 * std::cos(ang);
    sq += std::pow(traj(i, LocationBatch::x) - X, 2) + std::pow(traj(i, LocationBatch::y) - Y, 2);
  }
  const double rms = std::sqrt(sq / static_cast<double>(traj.size()));
  INFO("virtual PEPT: " << traj.size() << " trajectory rows, RMS distance " << rms << " mm");
  CHECK(rms < 3.0);
  // Lever arm: the mean X of ~160 locations has a statistical error of rms / sqrt(160) <
  // 0.25 mm; allow 1 mm (the time weighting of unevenly spaced locations adds a little).
  const auto& b = vpt.power[Estimator::lever_arm];
  const double per_mm = omega * mass * g * 1e-3;  // W per mm of X
  INFO("lever arm: all-particle " << a.value_w << " W, virtual PEPT " << b.value_w << " W");
  CHECK(std::abs(b.value_w - a.value_w) < 1.0 * per_mm);
  // Seeded: the same configuration gives the same answer, bit for bit.
  CHECK(pipeline::run_experiment(cfg_vp).power[Estimator::lever_arm].value_w == b.value_w);
}
