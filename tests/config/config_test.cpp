// Experiment configuration: values, relative paths, and errors that name file, line and key.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using peptflow::InputError;
using peptflow::config::load_experiment;
using peptflow::config::parse_experiment;

namespace {

const std::string kMinimal =
    "[mill]\n"
    "centre = 1,2,3\n"
    "axis = 0,0,1\n"
    "up = 0,1,0\n"
    "diameter = 300\n"
    "length = 280\n"
    "speed = 55\n"
    "rotation = ccw\n"
    "[charge]\n"
    "bulk_density = 4650\n"
    "[class]\n"
    "name = small\n"
    "diameter = 3\n"
    "mass = 2.5\n"
    "data = small.csv\n"
    "[measurement]\n"
    "torque_log = torque.csv\n"
    "empty_torque = 0.35\n";

/// Replaces the first occurrence of `from` in kMinimal.
std::string with(const std::string& from, const std::string& to) {
  std::string s = kMinimal;
  const auto pos = s.find(from);
  REQUIRE(pos != std::string::npos);
  s.replace(pos, from.size(), to);
  return s;
}

/// The InputError message of parsing `text` as /cfg/exp.ini.
std::string error_of(const std::string& text) {
  try {
    parse_experiment(text, "/cfg/exp.ini");
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace

TEST_CASE("a minimal configuration parses, relative paths from the file's folder", "[config]") {
  const auto cfg = parse_experiment(kMinimal, "/cfg/sub/exp.ini");
  CHECK(cfg.mill.centre.isApprox(Eigen::Vector3d(1, 2, 3)));
  CHECK(cfg.mill.diameter_mm == 300.0);
  CHECK(cfg.mill.length_mm == 280.0);
  CHECK(*cfg.speed_rpm == 55.0);
  REQUIRE(cfg.classes.size() == 1);
  CHECK(cfg.classes[0].name == "small");
  CHECK(cfg.classes[0].mass_kg == 2.5);
  REQUIRE(cfg.classes[0].data.size() == 1);
  CHECK(cfg.classes[0].data[0] == fs::path("/cfg/sub/small.csv"));
  CHECK(cfg.measurement.torque_log == fs::path("/cfg/sub/torque.csv"));
  CHECK(*cfg.measurement.empty_torque_nm == 0.35);
  // Grid extent comes from the mill; layout defaults.
  CHECK(cfg.grid.radius_mm == 150.0);
  CHECK(cfg.grid.length_mm == 280.0);
  CHECK(cfg.grid.kind == peptflow::grid::GridKind::polar);
}

TEST_CASE("the bundled sample experiment parses", "[config]") {
  const fs::path ini = peptflow::test::data_dir() / "mill" / "experiment.ini";
  const auto cfg = load_experiment(ini);
  CHECK(cfg.mill.rotation == peptflow::grid::Rotation::cw);
  CHECK(cfg.mill.axis.isApprox(Eigen::Vector3d(0.2, 0, 1)));
  REQUIRE(cfg.classes.size() == 2);
  CHECK(cfg.classes[1].name == "6mm");
  CHECK(fs::exists(cfg.classes[0].data[0]));
  CHECK(fs::exists(cfg.measurement.torque_log));
  CHECK(cfg.grid.nr == 15);
  CHECK(cfg.grid.ntheta == 36);
  CHECK(cfg.blocks.count == 10);
  CHECK(cfg.headline_cell_set == peptflow::power::CellSet::en_masse);
  CHECK(*cfg.t_end_s == 29.454545454545);  // 27 whole revolutions at 55 rpm
}

TEST_CASE("repeated class sections and a comma list of recordings", "[config]") {
  std::string text =
      kMinimal + "[class]\nname = big\ndiameter = 6\nmass = 4\ndata = a.csv, b/c.csv\n";
  const auto cfg = parse_experiment(text, "/cfg/exp.ini");
  REQUIRE(cfg.classes.size() == 2);
  REQUIRE(cfg.classes[1].data.size() == 2);
  CHECK(cfg.classes[1].data[1] == fs::path("/cfg/b/c.csv"));
  // The same class name twice is an error naming the line of the second name.
  std::string twice = kMinimal + "[class]\nname = small\ndiameter = 6\nmass = 4\ndata = a.csv\n";
  CHECK_THAT(error_of(twice),
             Catch::Contains("/cfg/exp.ini:20:") && Catch::Contains("'class.name'"));
}

TEST_CASE("errors name the file, the line and the key", "[config]") {
  using Catch::Contains;
  // Unknown key on line 2.
  CHECK_THAT(error_of(with("centre = 1,2,3", "colour = red")),
             Contains("/cfg/exp.ini:2:") && Contains("unknown key 'mill.colour'"));
  // A vector of two numbers.
  CHECK_THAT(error_of(with("axis = 0,0,1", "axis = 1,2")),
             Contains("/cfg/exp.ini:3:") && Contains("'mill.axis'") && Contains("'1,2'"));
  // Not a number.
  CHECK_THAT(error_of(with("length = 280", "length = long")), Contains("/cfg/exp.ini:6:") &&
                                                                  Contains("'mill.length'") &&
                                                                  Contains("expected a number"));
  // Negative mass.
  CHECK_THAT(error_of(with("mass = 2.5", "mass = -2.5")),
             Contains("/cfg/exp.ini:14:") && Contains("'class.mass'") && Contains("> 0"));
  // Unknown rotation.
  CHECK_THAT(error_of(with("rotation = ccw", "rotation = left")),
             Contains("/cfg/exp.ini:8:") && Contains("'mill.rotation'") && Contains("left"));
  // Repeated key.
  CHECK_THAT(error_of(with("speed = 55", "speed = 55\nspeed = 60")),
             Contains("/cfg/exp.ini:8:") && Contains("'mill.speed' given twice"));
  // Unknown section.
  CHECK_THAT(error_of(kMinimal + "[grit]\nnr = 3\n"),
             Contains("/cfg/exp.ini:19:") && Contains("unknown section [grit]"));
  // Bad grid value (the grid's own parser) is still named with the key and line.
  CHECK_THAT(error_of(kMinimal + "[grid]\nkind = hexagonal\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'grid.kind'"));
  // Missing keys.
  CHECK_THAT(error_of(with("diameter = 300\n", "")),
             Contains("/cfg/exp.ini") && Contains("missing key 'mill.diameter'"));
  CHECK_THAT(error_of(with("data = small.csv\n", "")), Contains("missing key 'class.data'"));
  CHECK_THAT(error_of(with("centre = 1,2,3\n", "")),
             Contains("/cfg/exp.ini:1:") && Contains("missing key 'mill.centre'"));
  CHECK_THAT(error_of(with("empty_torque = 0.35\n", "")), Contains("measurement.empty_torque"));
  // Both speed and speed_log.
  CHECK_THAT(error_of(with("speed = 55", "speed = 55\nspeed_log = s.csv")),
             Contains("/cfg/exp.ini:8:") && Contains("either speed or speed_log"));
  // up parallel to the axis: the mill's own check, attributed to the file.
  CHECK_THAT(error_of(with("up = 0,1,0", "up = 0,0,2")),
             Contains("/cfg/exp.ini") && Contains("mill.up"));
  // A line that is not key = value.
  CHECK_THAT(error_of(with("speed = 55", "speed 55")), Contains("/cfg/exp.ini:7:"));
}

TEST_CASE("[track] velocity window: points or ms, not both", "[config]") {
  using Catch::Contains;
  // Neither: the chain's default of 1/20 revolution (pipeline/classes.hpp).
  const auto none = parse_experiment(kMinimal, "/cfg/exp.ini");
  CHECK(!none.track.velocity_window_given);
  const auto ms = parse_experiment(kMinimal + "[track]\nvelocity_window_ms = 40\n", "/cfg/exp.ini");
  CHECK(ms.track.velocity_window_given);
  CHECK(ms.track.options.velocity.window_ms == 40.0);
  // The keys are track's option table: its names and the older spellings.
  const auto named = parse_experiment(
      kMinimal + "[track]\ntracers = 2\nmax_speed = 3\nwindow = 7\nframe_ms = 1.5\n",
      "/cfg/exp.ini");
  CHECK(named.track.options.link.expected_tracers == 2);
  CHECK(named.track.options.link.max_speed_mm_per_ms == 3.0);
  CHECK(named.track.options.velocity.window == 7);
  CHECK(named.track.options.link.frame_ms == 1.5);
  CHECK(named.track.velocity_window_given);
  CHECK_THAT(error_of(kMinimal + "[track]\nvelocity_window = 7\nvelocity_window_ms = 40\n"),
             Contains("/cfg/exp.ini:21:") && Contains("not both"));
  CHECK_THAT(error_of(kMinimal + "[track]\nvelocity_window = 8\n"),
             Contains("'track.velocity_window'") && Contains("odd"));
  CHECK_THAT(error_of(kMinimal + "[track]\nvelocity_window_ms = 20000\n"),
             Contains("'track.velocity_window_ms'") && Contains("10 s"));
}

TEST_CASE("[grid] and [blocks] are read through the grid's option tables", "[config]") {
  using Catch::Contains;
  const auto cfg =
      parse_experiment(kMinimal +
                           "[grid]\nkind = cartesian\nnx = 12\nny = 8\nweighting = by_time\n"
                           "[blocks]\nblock_s = 0.5\n",
                       "/cfg/exp.ini");
  CHECK(cfg.grid.kind == peptflow::grid::GridKind::cartesian);
  CHECK(cfg.grid.nx == 12);
  CHECK(cfg.grid.ny == 8);
  CHECK(cfg.grid.weighting == peptflow::grid::TracerWeighting::by_time);
  CHECK(cfg.blocks.block_ms == 500.0);  // seconds in the file, ms in BlockOptions
  // Each value is checked at its line by the table's check, naming the key.
  CHECK_THAT(error_of(kMinimal + "[grid]\nnr = 4\nntheta = 2\n"),
             Contains("/cfg/exp.ini:21:") && Contains("'grid.ntheta'") && Contains("[4, 100000]"));
  CHECK_THAT(error_of(kMinimal + "[grid]\nthreads = 5000\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'grid.threads'"));
  CHECK_THAT(error_of(kMinimal + "[blocks]\ncount = 0\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'blocks.count'") && Contains(">= 1"));
  CHECK_THAT(error_of(kMinimal + "[blocks]\nblock_s = -1\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'blocks.block_s'") && Contains("> 0"));
  CHECK_THAT(error_of(kMinimal + "[grid]\nrings = 4\n"),
             Contains("/cfg/exp.ini:20:") && Contains("unknown key 'grid.rings'"));
}

TEST_CASE("comments after values and blank lines are ignored", "[config]") {
  const auto cfg = parse_experiment(
      with("speed = 55", "\n   # a comment line\nspeed = 42   # rpm ; really"), "/cfg/exp.ini");
  CHECK(*cfg.speed_rpm == 42.0);
}

TEST_CASE("a missing configuration file is an IoError naming it", "[config]") {
  CHECK_THROWS_AS(load_experiment("/nonexistent/exp.ini"), peptflow::IoError);
  CHECK_THROWS_WITH(load_experiment("/nonexistent/exp.ini"),
                    Catch::Contains("/nonexistent/exp.ini"));
}

TEST_CASE("DEM keys of a class and the [virtual_pept] camera", "[config]") {
  const std::string dem = kMinimal +
                          "[class]\nname = dem\ndiameter = 4\nmass = 0.02\ndata = dump.mill\n"
                          "select_type = 1,2\nselect_radius_mm = 1.5, 2.5\ntracer_ids = 41,241\n"
                          "dem_dt_s = 2e-5\ndem_step_origin = 15000\ndem_length_to_mm = 1\n"
                          "virtual_pept = true\n"
                          "[virtual_pept]\noffset_mm = 300,250,300\nseparation_mm = 500\n"
                          "blur_fwhm_mm = 6\nlor_rate_per_s = 8000\nscatter_fraction = 0.2\n"
                          "random_fraction = 0.05\nseed = 5\n";
  const auto cfg = parse_experiment(dem, "/cfg/exp.ini");
  REQUIRE(cfg.classes.size() == 2);
  const auto& c = cfg.classes[1];
  CHECK(cfg.classes[0].dem_key_line == 0);
  CHECK(c.dem_key_line == 24);  // the line of select_type
  CHECK(c.dump.select.types == std::vector<int>{1, 2});
  CHECK(c.dump.select.radius_min_mm == 1.5);
  CHECK(c.dump.select.radius_max_mm == 2.5);
  CHECK(c.dump.select.ids == std::vector<std::int64_t>{41, 241});
  CHECK(c.dump.dt_s == 2e-5);
  CHECK(c.dump.step_origin == 15000);
  CHECK(c.dump.length_to_mm == 1.0);
  CHECK(c.virtual_pept);
  CHECK(!cfg.classes[0].virtual_pept);
  CHECK(cfg.classes[0].dump.length_to_mm == 1000.0);  // default: SI dumps
  const auto& vp = cfg.virtual_pept;
  REQUIRE(vp.offset_mm);
  CHECK(vp.offset_mm->isApprox(Eigen::Vector3d(300, 250, 300)));
  CHECK(vp.camera.separation_mm == 500.0);
  CHECK(vp.camera.face_width_mm == 600.0);  // sim::CameraOptions default
  CHECK(vp.camera.blur_fwhm_mm == 6.0);
  CHECK(vp.camera.lor_rate_per_s == 8000.0);
  CHECK(vp.camera.scatter_fraction == 0.2);
  CHECK(vp.seed == 5u);
  // Defaults of the section when it is absent.
  const auto plain = parse_experiment(kMinimal, "/cfg/exp.ini");
  CHECK(!plain.virtual_pept.offset_mm);
  CHECK(plain.virtual_pept.camera.lor_rate_per_s == 10000.0);
  CHECK(plain.virtual_pept.seed == 1u);

  using Catch::Contains;
  const std::string kDem =
      kMinimal + "[class]\nname = dem\ndiameter = 4\nmass = 0.02\ndata = d.mill\n";
  // virtual_pept needs tracer_ids (line 24 of this text).
  CHECK_THAT(error_of(kDem + "virtual_pept = true\n"), Contains("/cfg/exp.ini:24:") &&
                                                           Contains("'class.virtual_pept'") &&
                                                           Contains("tracer_ids"));
  CHECK_THAT(error_of(kDem + "tracer_ids = 3,0\n"),
             Contains("/cfg/exp.ini:24:") && Contains("'class.tracer_ids'") && Contains(">= 1"));
  CHECK_THAT(error_of(kDem + "tracer_ids = 3,3\n"), Contains("listed twice"));
  CHECK_THAT(
      error_of(kDem + "select_radius_mm = 3,1\n"),
      Contains("/cfg/exp.ini:24:") && Contains("'class.select_radius_mm'") && Contains("'3,1'"));
  CHECK_THAT(error_of(kDem + "dem_step_origin = 1.5\n"),
             Contains("'class.dem_step_origin'") && Contains("whole number"));
  CHECK_THAT(error_of(kDem + "virtual_pept = maybe\n"), Contains("true or false"));
  // The camera's own check (fractions summing above 1), named with the key and its line.
  CHECK_THAT(error_of(kMinimal + "[virtual_pept]\nscatter_fraction = 0.6\nrandom_fraction = 0.6\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'virtual_pept.scatter_fraction'"));
  // The ring camera of a Cape Town experiment: HR++ defaults, keys of sim::CameraOptions.
  const auto ring = parse_experiment(
      kMinimal + "[virtual_pept]\ngeometry = ring\nring_fov_radius_mm = 250\n", "/cfg/exp.ini");
  CHECK(ring.virtual_pept.camera.geometry == peptflow::sim::CameraGeometry::ring);
  CHECK(ring.virtual_pept.camera.ring_radius_mm == 419.0);
  CHECK(ring.virtual_pept.camera.ring_fov_radius_mm == 250.0);
  CHECK_THAT(error_of(kMinimal + "[virtual_pept]\ngeometry = cylinder\n"),
             Contains("/cfg/exp.ini:20:") && Contains("'virtual_pept.geometry'") &&
                 Contains("faces or ring"));
  CHECK_THAT(error_of(kMinimal + "[virtual_pept]\ngeometry = ring\nring_fov_radius_mm = 500\n"),
             Contains("'virtual_pept.ring_fov_radius_mm'") && Contains("exceeds"));
  CHECK_THAT(error_of(kMinimal + "[virtual_pept]\nlor_rate = 5\n"),
             Contains("/cfg/exp.ini:20:") && Contains("unknown key 'virtual_pept.lor_rate'") &&
                 Contains("lor_rate_per_s"));
  // A repeated key inside a repeated [class] section: the line of the second one.
  CHECK_THAT(error_of(kDem + "select_type = 1\nselect_type = 2\n"),
             Contains("/cfg/exp.ini:25:") && Contains("'class.select_type' given twice"));
}

TEST_CASE("the LIGGGHTS torque-log keys of [measurement]", "[config]") {
  const auto cfg =
      parse_experiment(with("empty_torque = 0.35",
                            "empty_torque = 0\ntorque_column = f_shell[4]\ndem_dt_s = 1e-5\n"
                            "dem_step_origin = 400"),
                       "/cfg/exp.ini");
  CHECK(cfg.measurement.torque_column == "f_shell[4]");
  CHECK(cfg.measurement.dem_dt_s == 1e-5);
  CHECK(cfg.measurement.dem_step_origin == 400);
  const auto plain = parse_experiment(kMinimal, "/cfg/exp.ini");
  CHECK(plain.measurement.torque_column == "f_shell[5]");
}

TEST_CASE("[reconstruct] keys are the reconstruction table's, checked by it", "[config][options]") {
  // kMinimal has 18 lines: [reconstruct] is line 19, its keys lines 20, 21, ...
  const std::string base = kMinimal + "[reconstruct]\n";
  const auto cfg = parse_experiment(base +
                                        "method = multi\nsample_size = 1e3\ntime_window_ms = 20\n"
                                        "cell_mm = 4\nfopt = 0.25\nsplit_levels = 0.3, 0.6\n",
                                    "/cfg/exp.ini");
  using peptflow::reconstruct::ReconstructMethod;
  CHECK(cfg.reconstruct.method == ReconstructMethod::multi);
  CHECK(cfg.reconstruct.sample_size == 1000);
  CHECK(cfg.reconstruct.time_window_ms == 20.0);
  CHECK(cfg.reconstruct.multi_options().cell_mm == 4.0);
  CHECK(cfg.reconstruct.birmingham_options().fopt == 0.25);
  CHECK(cfg.reconstruct.multi.split_levels == std::vector<double>{0.3, 0.6});

  struct Bad {
    std::string keys, expect;
  };
  const Bad cases[] = {
      {"fopt = 2\n", "exp.ini:20: key 'reconstruct.fopt': must be in (0, 1], got '2'"},
      {"sample_size = 200x\n",
       "exp.ini:20: key 'reconstruct.sample_size': expected a whole number >= 0, got '200x'"},
      {"method = multi\ntime_window_ms = nan\n",
       "exp.ini:21: key 'reconstruct.time_window_ms': expected a finite number, got 'nan'"},
      {"method = kalman\n", "exp.ini:20: key 'reconstruct.method': unknown method 'kalman'"},
      {"colour = red\n",
       "exp.ini:20: unknown key 'reconstruct.colour' (known in [reconstruct]: method, "
       "sample_size,"},
      {"overlap = 3\noverlap = 4\n", "exp.ini:21: key 'reconstruct.overlap': given twice"},
      // Across keys: validate() names the option, at its line.
      {"sample_size = 50\noverlap = 60\n",
       "exp.ini:21: key 'reconstruct.overlap': must be less than sample_size (50), got 60"},
  };
  for (const auto& c : cases) {
    INFO(c.keys);
    CHECK_THAT(error_of(base + c.keys), Catch::StartsWith("/cfg/" + c.expect));
  }
}
