// VTK XML export: structure and values of small hand-made inputs (the Python tests parse
// the files of the real chain with an XML parser).
#include "peptflow/report/vtk.hpp"

#include <catch2/catch.hpp>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "report/polar_grid.hpp"

using namespace peptflow;

namespace {
/// The text of the DataArray named `name` (inside its tags, trimmed of the indentation).
std::string array_text(const std::string& doc, const std::string& name) {
  const auto a = doc.find("Name=\"" + name + "\"");
  if (a == std::string::npos) return "<missing>";
  const auto b = doc.find('>', a) + 1, e = doc.find("</DataArray>", b);
  std::string t = doc.substr(b, e - b);
  std::string out;
  bool space = false;
  for (char c : t) {
    if (c == ' ' || c == '\n') {
      space = !out.empty();
    } else {
      if (space) out.push_back(' ');
      out.push_back(c);
      space = false;
    }
  }
  return out;
}
}  // namespace

TEST_CASE("trajectories: one polyline per tracer, in time order, with speed", "[report][vtk]") {
  LocationBatch b;
  b.add_extra("tracer");
  b.add_extra("vx");
  b.add_extra("vy");
  b.add_extra("vz");
  // Rows out of order: tracer 2 first, times shuffled.
  auto row = [&](double t, double x, double tracer, double vx, double vy) {
    b.push_back({t, x, 0.5, -1.0, 0.25, 100});
    b.extras()[0].values.back() = tracer;
    b.extras()[1].values.back() = vx;
    b.extras()[2].values.back() = vy;
    b.extras()[3].values.back() = 0.0;
  };
  row(2, 20, 2, 3, 4);  // speed 5
  row(1, 10, 2, 0, 1);
  row(5, 50, 1, 0, 1);
  row(4, 40, 1, 0, 0);
  row(6, 60, 1, 0, 2);
  const std::string doc = report::trajectories_vtp(b);
  CHECK(doc.find("type=\"PolyData\"") != std::string::npos);
  CHECK(doc.find("NumberOfPoints=\"5\" NumberOfVerts=\"0\" NumberOfLines=\"2\"") !=
        std::string::npos);
  CHECK(array_text(doc, "time") == "4 5 6 1 2");
  CHECK(array_text(doc, "tracer") == "1 1 1 2 2");
  CHECK(array_text(doc, "speed") == "0 1 2 1 5");
  CHECK(array_text(doc, "velocity") == "0 0 0 0 1 0 0 2 0 0 1 0 3 4 0");
  CHECK(array_text(doc, "Points") == "40 0.5 -1 50 0.5 -1 60 0.5 -1 10 0.5 -1 20 0.5 -1");
  CHECK(array_text(doc, "connectivity") == "0 1 2 3 4");
  CHECK(array_text(doc, "offsets") == "3 5");

  b.extras().pop_back();  // vx, vy without vz
  CHECK_THROWS_AS(report::trajectories_vtp(b), Error);
}

TEST_CASE("grids: one polygon per cell, fields per class, layouts must match", "[report][vtk]") {
  const grid::GridOptions o = test::small_polar_grid();
  grid::ClassGrid g(o);
  const std::string doc = report::grids_vtu({{"a", &g, 0.0, 0.0, 9.81}}, {.arc_segments = 2});
  CHECK(doc.find("NumberOfCells=\"8\"") != std::string::npos);
  // Inner ring: 3 outer-arc points + the centre; outer ring: 3 + 3 points.
  CHECK(doc.find("NumberOfPoints=\"" + std::to_string(4 * 4 + 4 * 6) + "\"") != std::string::npos);
  CHECK(array_text(doc, "types") == "7 7 7 7 7 7 7 7");
  CHECK(array_text(doc, "a_f") == "0 0 0 0 0 0 0 0");
  CHECK(array_text(doc, "a_cell") == "0 1 2 3 4 5 6 7");
  CHECK(array_text(doc, "a_ir") == "0 0 0 0 1 1 1 1");
  CHECK(doc.find("a_cell_power_W") == std::string::npos);  // no speed

  grid::GridOptions other = o;
  other.nr = 3;
  grid::ClassGrid h(other);
  CHECK_THROWS_AS(report::grids_vtu({{"a", &g, 1, 1, 9.81}, {"b", &h, 1, 1, 9.81}}), Error);
  CHECK_THROWS_AS(report::grids_vtu({}), Error);
  CHECK_THROWS_AS(report::grids_vtu({{"a", &g, 0, 0, 9.81}}, {.arc_segments = 0}), OptionError);
}
