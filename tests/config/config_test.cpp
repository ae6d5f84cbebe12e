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
  CHECK(*cfg.t_end_s == 30.0);
}

TEST_CASE("repeated class sections and a comma list of recordings", "[config]") {
  std::string text = kMinimal +
                     "[class]\nname = big\ndiameter = 6\nmass = 4\ndata = a.csv, b/c.csv\n";
  const auto cfg = parse_experiment(text, "/cfg/exp.ini");
  REQUIRE(cfg.classes.size() == 2);
  REQUIRE(cfg.classes[1].data.size() == 2);
  CHECK(cfg.classes[1].data[1] == fs::path("/cfg/b/c.csv"));
  // The same class name twice is an error naming the line of the second name.
  std::string twice = kMinimal + "[class]\nname = small\ndiameter = 6\nmass = 4\ndata = a.csv\n";
  CHECK_THAT(error_of(twice), Catch::Contains("/cfg/exp.ini:20:") &&
                                  Catch::Contains("'class.name'"));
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
  CHECK_THAT(error_of(with("length = 280", "length = long")),
             Contains("/cfg/exp.ini:6:") && Contains("'mill.length'") && Contains("expected a number"));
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
