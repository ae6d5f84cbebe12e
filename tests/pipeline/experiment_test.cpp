// The whole power chain on the bundled synthetic experiment (data-samples/mill/), whose
// generator (scripts/make-mill-sample.py) records the exact lever-arm power of its
// noiseless trajectories in truth.json, and made the torque log from that power.
#include "peptflow/config/experiment.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <regex>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "peptflow/report/html.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using power::Estimator;

namespace {

fs::path sample_ini() { return test::data_dir() / "mill" / "experiment.ini"; }

/// The number after `"key": ` following `after` in truth.json.
double truth_value(const std::string& after, const std::string& key) {
  const std::string text = test::read_file(test::data_dir() / "mill" / "truth.json");
  const auto start = after.empty() ? 0 : text.find("\"" + after + "\"");
  REQUIRE(start != std::string::npos);
  const std::regex re("\"" + key + "\": ([-0-9.eE+]+)");
  std::smatch m;
  const std::string tail = text.substr(start);
  REQUIRE(std::regex_search(tail, m, re));
  return std::stod(m[1]);
}

/// The total lever-arm power (the top-level key, indented by two spaces).
double truth_total() {
  const std::string text = test::read_file(test::data_dir() / "mill" / "truth.json");
  const std::regex re("\n  \"lever_arm_power_W\": ([-0-9.eE+]+)");
  std::smatch m;
  REQUIRE(std::regex_search(text, m, re));
  return std::stod(m[1]);
}

const pipeline::ExperimentResult& sample_result() {
  static const pipeline::ExperimentResult r =
      pipeline::run_experiment(config::load_experiment(sample_ini()));
  return r;
}

}  // namespace

TEST_CASE("lever-arm power of the sample agrees with the generator's exact power", "[experiment]") {
  const auto& r = sample_result();
  const double truth = truth_total();
  const auto& lever = r.power[Estimator::lever_arm];
  INFO("lever arm " << lever.value_w << " +- " << lever.stderr_w << " W, truth " << truth);
  REQUIRE(lever.stderr_w > 0.0);
  // Within one standard error (the binned lever arm is the time-average X of the samples;
  // only the 0.5 mm position noise and the sampling separate it from the integral).
  CHECK(std::abs(lever.value_w - truth) < lever.stderr_w);
  // Per class, within the class's standard error.
  REQUIRE(r.power.classes.size() == 2);
  for (const auto& c : r.power.classes) {
    const double t = truth_value(c.name, "lever_arm_power_W");
    INFO(c.name << ": " << c[Estimator::lever_arm].value_w << " vs " << t);
    CHECK(std::abs(c[Estimator::lever_arm].value_w - t) < c[Estimator::lever_arm].stderr_w);
  }
  // The measurement: torque log = P / Omega + T_empty + zero-mean ripple and noise
  // (sd 0.3 N m at 100 Hz), P the whole 30 s recording's lever arm: the whole-revolution mean
  // is that P within 3 standard errors.
  const double torque_truth = truth_value("", "torque_log_power_W");
  CHECK(std::abs(r.measured.net_power_w - torque_truth) < 3 * r.measured.stderr_w + 1e-9);
  CHECK(r.measured.revolutions == 27);  // 29.45 s of whole revolutions at 55 rpm
  // The PEPT data cover the same 27 revolutions as the torque log (the truth's span).
  CHECK(r.classes[0].binned.t_begin_ms == 0.0);
  CHECK(r.classes[0].binned.t_end_ms == Approx(27 * 60000.0 / 55.0).epsilon(1e-12));
  CHECK(r.agrees[static_cast<std::size_t>(Estimator::lever_arm)]);
  // Every class's recording is trajectories (with velocities), 3 tracers each.
  for (const auto& c : r.classes) {
    CHECK(c.source == pipeline::DataSource::trajectories);
    CHECK(c.binned.tracers == 3);
    CHECK(c.binned.total.fraction_outside() < 1e-3);
  }
}

TEST_CASE("operating regime of the sample from the formulas", "[experiment]") {
  const auto& r = sample_result();
  const double omega = 55.0 * 2 * M_PI / 60;
  CHECK(r.regime.froude == Approx(omega * omega * 0.15 / 9.81).epsilon(1e-6));
  // N_c for the smallest bead (3 mm) in a 300 mm mill.
  const double nc = 60 / (2 * M_PI) * std::sqrt(2 * 9.81 / (0.3 - 0.003));
  CHECK(r.regime.critical_speed_rpm == Approx(nc).epsilon(1e-9));
  CHECK(r.regime.fraction_of_critical == Approx(55.0 / nc).epsilon(1e-6));
  CHECK(r.regime.filling == Approx(27.0 / 4650.0 / (M_PI * 0.15 * 0.15 * 0.28)).epsilon(1e-9));
  // Fr = 0.51, f = 0.29: cataracting in Mellmann's table.
  REQUIRE(r.regime.regimes.size() == 1);
  CHECK(r.regime.regimes[0] == power::MotionRegime::cataracting);
  // The scene's charge rides the shell about half of the time.
  REQUIRE(r.state);
  CHECK(r.state->en_masse > 0.3);
  CHECK(r.state->en_masse < 0.8);
  // Descriptors of the whole charge: a contact arc with the shoulder above the toe.
  REQUIRE(r.charge_descriptors);
  CHECK(r.charge_descriptors->has_contact_arc);
  CHECK(r.charge_descriptors->shoulder_y_mm > r.charge_descriptors->toe_y_mm);
}

TEST_CASE("summary.json carries the documented keys and no NaN", "[experiment]") {
  const std::string j = report::summary_json(sample_result());
  for (const char* key : {"\"measured\"", "\"net_power_W\"", "\"stderr_W\"", "\"estimators\"",
                          "\"lever_arm\"", "\"cellwise_en_masse\"", "\"energy\"", "\"power_W\"",
                          "\"per_class\"", "\"3mm\"", "\"6mm\"", "\"agrees\"", "\"froude\"",
                          "\"fraction_of_critical\"", "\"filling_degree\"", "\"mellmann\""})
    CHECK_THAT(j, Catch::Contains(key));
  CHECK_THAT(j, !Catch::Contains("nan") && !Catch::Contains("inf"));
}

TEST_CASE("a time range crops both the PEPT data and the torque log", "[experiment]") {
  auto cfg = config::load_experiment(sample_ini());
  cfg.t_begin_s = 0.0;
  cfg.t_end_s = 15.0;
  const auto r = pipeline::run_experiment(cfg);
  // 15 s at 55 rpm = 13.75 revolutions: 13 whole ones.
  CHECK(r.measured.revolutions == 13);
  CHECK(r.measured.t_end_s <= 15.0);
  // The PEPT data over the same 13 revolutions, not the whole 15 s.
  for (const auto& c : r.classes) {
    CHECK(c.binned.t_end_ms == Approx(13 * 60000.0 / 55.0).epsilon(1e-12));
    CHECK(c.binned.total.observed_time_s() <= 3 * 13 * 60.0 / 55.0 + 1e-6);
  }
  CHECK(r.power[Estimator::lever_arm].value_w ==
        Approx(truth_total()).margin(4 * r.power[Estimator::lever_arm].stderr_w));
}

TEST_CASE("a cartesian grid gives the same lever-arm power", "[experiment]") {
  auto cfg = config::load_experiment(sample_ini());
  cfg.grid.kind = grid::GridKind::cartesian;
  cfg.grid.nx = 20;
  cfg.grid.ny = 20;
  const auto r = pipeline::run_experiment(cfg);
  // The lever arm sums f_i X_i with X_i each cell's mean position: independent of the layout.
  CHECK(r.power[Estimator::lever_arm].value_w ==
        Approx(sample_result().power[Estimator::lever_arm].value_w).epsilon(1e-9));
  CHECK(!r.charge_descriptors);
  CHECK_NOTHROW(report::render_report(r));
}

TEST_CASE("locations without velocities are tracked first", "[experiment]") {
  // The 6 mm class's rows with the velocity columns removed, as a location file.
  const fs::path dir = test::fresh_dir("experiment_locations");
  auto cfg = config::load_experiment(sample_ini());
  LocationBatch b = io::read_all_locations({cfg.classes[1].data[0]});
  LocationBatch stripped;
  // Keep one tracer only (its rows sorted by time): tracking then has nothing to confuse.
  const auto* tracer = b.find_extra("tracer");
  for (std::size_t i = 0; i < b.size(); ++i)
    if (tracer->values[i] == 0.0) stripped.append(b, i, 1);
  stripped.extras().clear();  // no tracer, vx, vy, vz
  const fs::path path = dir / "loc.csv";
  {
    auto w = io::create_location_writer(path);
    w->write(stripped);
    w->commit();
  }
  cfg.classes.resize(1);
  cfg.classes[0].data = {path};
  const auto r = pipeline::run_experiment(cfg);
  CHECK(r.classes[0].source == pipeline::DataSource::locations);
  CHECK(r.power.has_velocity);
  // One tracer of 15 kg: its own time-average X. Tracking drops a few rows at the ends of
  // velocity windows only, so the lever arm stays within its standard error of the same
  // tracer binned with the given velocities.
  auto cfg2 = cfg;
  const fs::path given = dir / "given.csv";
  LocationBatch with_v;
  for (std::size_t i = 0; i < b.size(); ++i)
    if (tracer->values[i] == 0.0) with_v.append(b, i, 1);
  {
    auto w = io::create_location_writer(given);
    w->write(with_v);
    w->commit();
  }
  cfg2.classes[0].data = {given};
  const auto r2 = pipeline::run_experiment(cfg2);
  const auto& a = r.power[Estimator::lever_arm];
  const auto& e = r2.power[Estimator::lever_arm];
  CHECK(std::abs(a.value_w - e.value_w) < e.stderr_w);
  // Tracked velocities give cell-wise powers close to those of the exact velocities.
  CHECK(r.power[Estimator::cellwise_en_masse].value_w ==
        Approx(r2.power[Estimator::cellwise_en_masse].value_w).epsilon(0.05));
}

#include "peptflow/sim/scene.hpp"
#include "peptflow/sim/simulator.hpp"

TEST_CASE("LoR recordings are reconstructed and tracked: same lever arm", "[experiment]") {
  // One 6 mm tracer's camera-frame path for 10 s, seen by the simulated standard camera
  // (20,000 LoRs/s, 4 mm blur, 20 % scattered and random LoRs).
  const fs::path dir = test::fresh_dir("experiment_lors");
  auto cfg = config::load_experiment(sample_ini());
  const LocationBatch all = io::read_all_locations({cfg.classes[1].data[0]});
  const auto* tracer = all.find_extra("tracer");
  LocationBatch one;
  for (std::size_t i = 0; i < all.size(); ++i)
    if (tracer->values[i] == 0.0 && all(i, LocationBatch::t) <= 10000.0) one.append(all, i, 1);
  const fs::path given = dir / "given.csv";
  {
    auto w = io::create_location_writer(given);
    w->write(one);
    w->commit();
  }
  one.extras().clear();
  sim::Scene scene;
  scene.tracers.push_back(sim::Tracer{sim::trajectories_from_locations(one).at(0), 1.0});
  sim::SimulationOptions so;
  so.seed = 7;
  so.duration_ms = 10000.0;
  sim::Simulator simulator(scene, so);
  const fs::path lors_path = dir / "lors.h5";
  {
    auto w = io::create_lor_writer(lors_path);
    LorBatch chunk;
    while (simulator.next(chunk, 1 << 16)) w->write(chunk);
    w->commit();
  }
  cfg.classes.resize(1);
  cfg.classes[0].data = {lors_path};
  cfg.t_end_s = 10.0;
  cfg.reconstruct.sample_size = 100;
  cfg.track.options.link.expected_tracers = 1;
  cfg.blocks.count = 5;
  const auto r = pipeline::run_experiment(cfg);
  REQUIRE(r.classes[0].source == pipeline::DataSource::lors);
  CHECK(r.classes[0].rows_read == simulator.summary().lors());
  // One location per 100 LoRs; tracking drops the few at the ends of velocity windows and
  // the outliers that scattered and random LoRs pull away.
  INFO("LoRs " << r.classes[0].rows_read << ", trajectory rows " << r.classes[0].locations);
  CHECK(r.classes[0].rows_read > 100000);
  CHECK(static_cast<double>(r.classes[0].locations) >
        0.8 * static_cast<double>(r.classes[0].rows_read) / 100.0);
  auto cfg2 = cfg;
  cfg2.classes[0].data = {given};
  const auto r2 = pipeline::run_experiment(cfg2);
  const auto& a = r.power[Estimator::lever_arm];
  const auto& b = r2.power[Estimator::lever_arm];
  INFO("from LoRs " << a.value_w << " +- " << a.stderr_w << ", from the path " << b.value_w
                    << " +- " << b.stderr_w);
  // The same path: the reconstruction's ~1-2 mm noise moves the mean X of ~1,400 locations by
  // ~0.05 mm, 0.1 % of X_cm (tolerance 0.5 %). One tracer over a run too short to tell its
  // memory: one time block, so the error is not determined (power/uncertainty.hpp).
  CHECK(std::abs(a.value_w - b.value_w) < 5e-3 * b.value_w);
  CHECK_FALSE(a.determined);
}

#include <hdf5.h>

TEST_CASE("cell fields as HDF5 read back equal to the grid", "[experiment]") {
  const auto& r = sample_result();
  const fs::path path = test::fresh_dir("fields_hdf5") / "fields.h5";
  std::vector<report::NamedGrid> grids;
  for (const auto& c : r.classes) grids.push_back({c.name, &c.binned.total, c.mass_kg, 0.0, 9.81});
  report::write_cell_fields_hdf5(grids, path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  for (const auto& c : r.classes) {
    for (const char* name : {"f", "vt", "omega"}) {
      const std::string ds = "/fields/" + c.name + "/" + name;
      const hid_t set = H5Dopen2(file, ds.c_str(), H5P_DEFAULT);
      REQUIRE(set >= 0);
      std::vector<double> v(c.binned.total.cell_count());
      REQUIRE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
      H5Dclose(set);
      for (std::size_t i = 0; i < v.size(); ++i) {
        const grid::CellField f = c.binned.total.field(i);
        const double want = name[0] == 'f' ? f.f : name[0] == 'v' ? f.vt : f.omega;
        REQUIRE(v[i] == want);  // doubles stored exactly
      }
    }
  }
  H5Fclose(file);
}

TEST_CASE("a tachometer log and an empty-mill torque log", "[experiment]") {
  const fs::path dir = test::fresh_dir("experiment_logs");
  // Speed 55 rpm +- 0.5 rpm ripple (zero mean over whole periods), empty torque 0.35 N m
  // +- 0.02 ripple: the measured power must stay that of the constant-signal run.
  std::string speed = "time_s,speed_rpm\n", empty = "time_s,torque_Nm\n";
  for (int i = 0; i <= 3000; ++i) {
    const double t = 0.01 * i;
    speed += std::to_string(t) + "," + std::to_string(55.0 + 0.5 * std::sin(2 * M_PI * t)) + "\n";
    empty +=
        std::to_string(t) + "," + std::to_string(0.35 + 0.02 * std::sin(2 * M_PI * 3 * t)) + "\n";
  }
  test::write_file(dir / "speed.csv", speed);
  test::write_file(dir / "empty.csv", empty);
  std::string ini = test::read_file(sample_ini());
  const std::string mill = (test::data_dir() / "mill").string() + "/";
  for (const char* f : {"class_3mm.csv", "class_6mm.csv", "torque.csv"}) {
    const auto pos = ini.find(std::string("= ") + f);
    REQUIRE(pos != std::string::npos);
    ini.replace(pos, 2 + std::string(f).size(), "= " + mill + f);
  }
  ini.replace(ini.find("speed = 55"), 10, "speed_log = speed.csv");
  ini.replace(ini.find("empty_torque = 0.35"), 19, "empty_torque_log = empty.csv");
  test::write_file(dir / "exp.ini", ini);
  const auto cfg = config::load_experiment(dir / "exp.ini");
  CHECK(cfg.speed_log == dir / "speed.csv");
  CHECK(cfg.measurement.empty_torque_log == dir / "empty.csv");
  const auto r = pipeline::run_experiment(cfg);
  CHECK(r.empty_torque_nm == Approx(0.35).margin(0.003));
  CHECK(r.speed_rpm == Approx(55.0).margin(0.05));
  const auto& ref = sample_result();
  // The speed ripple correlates with nothing in the torque: the power moves by at most
  // (ripple / N) x P ~ 1 % within a revolution, far less on average.
  CHECK(r.measured.net_power_w == Approx(ref.measured.net_power_w).epsilon(0.005));
}
