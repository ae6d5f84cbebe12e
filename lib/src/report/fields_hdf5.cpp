// Cell fields as HDF5: one group per class under /fields, one 1-D dataset per quantity.
#include <hdf5.h>

#include <string>
#include <vector>

#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/report/html.hpp"

namespace peptflow::report {
namespace {

/// Closes an HDF5 id with `close` when it goes out of scope.
struct Id {
  hid_t id;
  herr_t (*close)(hid_t);
  Id(hid_t i, herr_t (*c)(hid_t), const std::string& what, const std::string& path)
      : id(i), close(c) {
    if (id < 0) throw IoError(what, path, "HDF5 call failed");
  }
  ~Id() {
    if (id >= 0) close(id);
  }
  Id(const Id&) = delete;
  Id& operator=(const Id&) = delete;
};

void check(herr_t status, const std::string& what, const std::string& path) {
  if (status < 0) throw IoError(what, path, "HDF5 call failed");
}

void string_attribute(hid_t object, const char* name, const std::string& value,
                      const std::string& path) {
  Id type(H5Tcopy(H5T_C_S1), H5Tclose, "write attribute", path);
  check(H5Tset_size(type.id, value.empty() ? 1 : value.size()), "write attribute", path);
  Id space(H5Screate(H5S_SCALAR), H5Sclose, "write attribute", path);
  Id attr(H5Acreate2(object, name, type.id, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
          "write attribute", path);
  check(H5Awrite(attr.id, type.id, value.empty() ? "" : value.c_str()), "write attribute", path);
}

void double_attribute(hid_t object, const char* name, double value, const std::string& path) {
  Id space(H5Screate(H5S_SCALAR), H5Sclose, "write attribute", path);
  Id attr(H5Acreate2(object, name, H5T_IEEE_F64LE, space.id, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
          "write attribute", path);
  check(H5Awrite(attr.id, H5T_NATIVE_DOUBLE, &value), "write attribute", path);
}

void dataset(hid_t group, const char* name, const std::vector<double>& values, const char* units,
             const std::string& path) {
  const hsize_t n = values.size();
  Id space(H5Screate_simple(1, &n, nullptr), H5Sclose, "write dataset", path);
  // No object times: the same fields give the same bytes (docs/robustness.md).
  Id dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, "write dataset", path);
  check(H5Pset_obj_track_times(dcpl.id, 0), "write dataset", path);
  Id set(H5Dcreate2(group, name, H5T_IEEE_F64LE, space.id, H5P_DEFAULT, dcpl.id, H5P_DEFAULT),
         H5Dclose, "write dataset", path);
  check(H5Dwrite(set.id, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
        "write dataset", path);
  string_attribute(set.id, "units", units, path);
}

}  // namespace

void write_cell_fields_hdf5(const std::vector<NamedGrid>& grids,
                            const std::filesystem::path& target) {
  if (grids.empty()) throw Error("write_cell_fields_hdf5: no grids");
  AtomicOutput out(target);
  const std::string path = out.temp_path().string();
  {
    Id file(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create",
            path);
    const auto& o = grids.front().grid->options();
    string_attribute(file.id, "peptflow_version", std::string(version()), path);
    string_attribute(file.id, "grid_kind", std::string(grid::to_string(o.kind)), path);
    string_attribute(file.id, "frame",
                     "mill frame: X horizontal (+ where the charge rises), Y up, Z along the axis",
                     path);
    double_attribute(file.id, "radius_mm", o.radius_mm, path);
    double_attribute(file.id, "length_mm", o.length_mm, path);
    double_attribute(file.id, "n1",
                     static_cast<double>(o.kind == grid::GridKind::polar ? o.nr : o.nx), path);
    double_attribute(file.id, "n2",
                     static_cast<double>(o.kind == grid::GridKind::polar ? o.ntheta : o.ny), path);
    Id gcpl(H5Pcreate(H5P_GROUP_CREATE), H5Pclose, "create group", path);
    check(H5Pset_obj_track_times(gcpl.id, 0), "create group", path);
    Id fields(H5Gcreate2(file.id, "fields", H5P_DEFAULT, gcpl.id, H5P_DEFAULT), H5Gclose,
              "create group", path);
    for (const auto& ng : grids) {
      const grid::ClassGrid& g = *ng.grid;
      Id group(H5Gcreate2(fields.id, ng.name.c_str(), H5P_DEFAULT, gcpl.id, H5P_DEFAULT), H5Gclose,
               "create group", path);
      double_attribute(group.id, "mass_kg", ng.mass_kg, path);
      double_attribute(group.id, "observed_s", g.observed_time_s(), path);
      double_attribute(group.id, "fraction_outside", g.fraction_outside(), path);
      const std::size_t n = g.cell_count();
      std::vector<double> f(n), x(n), y(n), area(n), vx(n), vy(n), vz(n), vt(n), vr(n), speed(n),
          omega(n), samples(n), passes(n);
      for (std::size_t i = 0; i < n; ++i) {
        const grid::CellField c = g.field(i);
        const grid::CellGeometry geo = g.geometry(i);
        f[i] = c.f;
        x[i] = c.occupied ? c.x_mm : geo.x_mm;
        y[i] = c.occupied ? c.y_mm : geo.y_mm;
        area[i] = geo.area_mm2;
        vx[i] = c.vx;
        vy[i] = c.vy;
        vz[i] = c.vz;
        vt[i] = c.vt;
        vr[i] = c.vr;
        speed[i] = c.speed;
        omega[i] = c.omega;
        samples[i] = static_cast<double>(c.samples);
        passes[i] = static_cast<double>(c.passes);
      }
      dataset(group.id, "f", f, "1", path);
      dataset(group.id, "x", x, "mm", path);
      dataset(group.id, "y", y, "mm", path);
      dataset(group.id, "area", area, "mm2", path);
      dataset(group.id, "vx", vx, "m/s", path);
      dataset(group.id, "vy", vy, "m/s", path);
      dataset(group.id, "vz", vz, "m/s", path);
      dataset(group.id, "vt", vt, "m/s", path);
      dataset(group.id, "vr", vr, "m/s", path);
      dataset(group.id, "speed", speed, "m/s", path);
      dataset(group.id, "omega", omega, "rad/s", path);
      dataset(group.id, "samples", samples, "1", path);
      dataset(group.id, "passes", passes, "1", path);
    }
    check(H5Fflush(file.id, H5F_SCOPE_GLOBAL), "write", path);
  }
  out.commit();
}

}  // namespace peptflow::report
