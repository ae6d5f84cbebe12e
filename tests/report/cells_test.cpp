// The cell table: one builder, the same column names in CSV, HDF5 and VTK.
#include "peptflow/report/cells.hpp"

#include <hdf5.h>

#include <catch2/catch.hpp>
#include <string>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"
#include "peptflow/report/vtk.hpp"
#include "report/polar_grid.hpp"
#include "test_util.hpp"

using namespace peptflow;

namespace {

/// A polar grid of 2 rings x 4 sectors with one occupied cell: ring 1, sector 1 (cell 5)
/// holds half of the time at X = 60 mm, Y = 20 mm, omega = 1.5 rad/s.
grid::ClassGrid one_cell_grid() {
  grid::ClassGrid g(test::small_polar_grid());
  grid::CellSums& s = g.sums()[5];
  s.w = 2.0;
  s.x = 2.0 * 60.0;
  s.y = 2.0 * 20.0;
  s.omega = 2.0 * 1.5;
  s.samples = 3;
  s.passes = 1;
  g.add_totals(4.0, 0.0, 4.0, true);
  return g;
}

}  // namespace

TEST_CASE("cell table: columns, values and the cell power", "[report][cells]") {
  const grid::ClassGrid g = one_cell_grid();
  const report::CellTable t = report::cell_table({"a", &g, 2.0, 5.0, 9.81});
  std::vector<std::string> names;
  for (const auto& c : t.columns) names.push_back(c.name);
  CHECK(names == report::cell_column_names(true));
  CHECK(names.back() == "cell_power_W");
  // Cell 5: f = 2/4, m = 2 kg * 0.5, torque arm X = 0.06 m: P = 1 kg 9.81 0.06 m 1.5 rad/s.
  CHECK(t.find("f")->values[5] == Approx(0.5).epsilon(1e-15));
  CHECK(t.find("mass_kg")->values[5] == Approx(1.0).epsilon(1e-15));
  CHECK(t.find("cell_power_W")->values[5] == Approx(9.81 * 0.06 * 1.5).epsilon(1e-12));
  CHECK(t.find("ir")->values[5] == 1.0);
  CHECK(t.find("it")->values[5] == 1.0);
  CHECK(t.find("x_mm")->values[5] == Approx(60.0).epsilon(1e-15));
  // An empty cell shows its centroid, no power.
  CHECK(t.find("x_mm")->values[0] == Approx(g.geometry(0).x_mm).epsilon(1e-15));
  CHECK(t.find("cell_power_W")->values[0] == 0.0);
  // The one formula: the table shows what the estimator sums.
  CHECK(t.find("cell_power_W")->values[5] == power::cell_power_w(g.field(5), 2.0, 9.81));
  // No mill speed: no power column.
  CHECK(report::cell_table({"a", &g, 2.0, 0.0, 9.81}).find("cell_power_W") == nullptr);
  CHECK_THROWS_AS(report::cell_table({"a", nullptr, 2.0, 0.0, 9.81}), Error);
}

TEST_CASE("cell table: the same names in CSV, HDF5 and VTK", "[report][cells]") {
  const grid::ClassGrid g = one_cell_grid();
  const std::vector<report::NamedGrid> grids{{"a,b", &g, 2.0, 5.0, 9.81}};
  const std::vector<std::string> names = report::cell_column_names(true);

  const std::string csv = report::cell_fields_csv(grids);
  std::string header = "class";
  for (const auto& n : names) header += "," + n;
  CHECK(csv.substr(0, csv.find('\n')) == header);
  CHECK(csv.find("\n\"a,b\",5,1,1,60,20,") != std::string::npos);  // quoted class name

  const std::string vtu = report::grids_vtu(grids);
  for (const auto& n : names) CHECK(vtu.find("Name=\"a,b_" + n + "\"") != std::string::npos);

  const auto path = test::fresh_dir("cells_hdf5") / "fields.h5";
  report::write_cell_fields_hdf5(grids, path);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(file >= 0);
  const report::CellTable t = report::cell_table(grids.front());
  for (const auto& c : t.columns) {
    const std::string ds = "/fields/a,b/" + c.name;
    const hid_t set = H5Dopen2(file, ds.c_str(), H5P_DEFAULT);
    REQUIRE(set >= 0);
    std::vector<double> v(g.cell_count());
    REQUIRE(H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
    H5Dclose(set);
    CHECK(v == c.values);  // doubles stored exactly
  }
  H5Fclose(file);
  CHECK_THROWS_AS(report::write_cell_fields_hdf5({}, path), Error);
}
