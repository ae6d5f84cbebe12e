// VTK XML writers (ASCII): trajectories as PolyData polylines, grids as UnstructuredGrid.
#include "peptflow/report/vtk.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <numeric>

#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"

namespace peptflow::report {
namespace {

/// Appends `v` in the shortest form that reads back to the same double.
void put(std::string& out, double v) {
  char tmp[32];
  const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
  out.append(tmp, static_cast<std::size_t>(r.ptr - tmp));
}

void check_finite(double v, const char* what, std::size_t row) {
  if (!std::isfinite(v))
    throw Error(fmt::format("VTK export: {} of row {} is not finite", what, row));
}

/// One <DataArray> of doubles with `components` values per tuple.
void data_array(std::string& out, const std::string& name, std::size_t components,
                const std::vector<double>& values) {
  out += fmt::format(
      "        <DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" "
      "format=\"ascii\">\n          ",
      name, components);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out.push_back(i % (6 * components) == 0 ? '\n' : ' ');
    put(out, values[i]);
  }
  out += "\n        </DataArray>\n";
}

void int_array(std::string& out, const char* type, const std::string& name,
               const std::vector<std::int64_t>& values) {
  out += fmt::format("        <DataArray type=\"{}\" Name=\"{}\" format=\"ascii\">\n          ",
                     type, name);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out.push_back(i % 12 == 0 ? '\n' : ' ');
    out += fmt::format("{}", values[i]);
  }
  out += "\n        </DataArray>\n";
}

}  // namespace

std::string trajectories_vtp(const LocationBatch& b) {
  const ExtraColumn* tracer = b.find_extra("tracer");
  const ExtraColumn* vel[3] = {b.find_extra("vx"), b.find_extra("vy"), b.find_extra("vz")};
  const int nvel = (vel[0] != nullptr) + (vel[1] != nullptr) + (vel[2] != nullptr);
  if (nvel != 0 && nvel != 3)
    throw Error("VTK export: the trajectories have only some of the columns vx, vy, vz");
  const bool with_velocity = nvel == 3;

  // Row order: by tracer, then time (stable, so equal times keep the file's order).
  std::vector<std::size_t> order(b.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto id = [&](std::size_t i) { return tracer ? tracer->values[i] : 0.0; };
  for (std::size_t i = 0; i < b.size(); ++i) {
    check_finite(id(i), "tracer", i);
    check_finite(b(i, LocationBatch::t), "t", i);
    for (std::size_t c = LocationBatch::x; c <= LocationBatch::error; ++c)
      check_finite(b(i, c), "a coordinate or error", i);
    if (with_velocity)
      for (const ExtraColumn* v : vel) check_finite(v->values[i], "a velocity", i);
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
    if (id(a) != id(c)) return id(a) < id(c);
    return b(a, LocationBatch::t) < b(c, LocationBatch::t);
  });

  std::vector<double> points, time, tracer_ids, error, velocity, speed, line_ids;
  std::vector<std::int64_t> connectivity, offsets;
  points.reserve(3 * b.size());
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t i = order[k];
    if (k > 0 && id(order[k - 1]) != id(i)) offsets.push_back(static_cast<std::int64_t>(k));
    if (k == 0 || id(order[k - 1]) != id(i)) line_ids.push_back(id(i));
    connectivity.push_back(static_cast<std::int64_t>(k));
    for (std::size_t c = LocationBatch::x; c <= LocationBatch::z; ++c) points.push_back(b(i, c));
    time.push_back(b(i, LocationBatch::t));
    tracer_ids.push_back(id(i));
    error.push_back(b(i, LocationBatch::error));
    if (with_velocity) {
      double s2 = 0.0;
      for (const ExtraColumn* v : vel) {
        velocity.push_back(v->values[i]);
        s2 += v->values[i] * v->values[i];
      }
      speed.push_back(std::sqrt(s2));
    }
  }
  if (!order.empty()) offsets.push_back(static_cast<std::int64_t>(order.size()));

  std::string out;
  out.reserve(64 * b.size() + 1024);
  out += "<?xml version=\"1.0\"?>\n";
  out += "<!-- peptflow trajectories: points in mm, time in ms, velocity and speed in m/s -->\n";
  out +=
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <PolyData>\n";
  out += fmt::format(
      "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"0\" NumberOfLines=\"{}\" "
      "NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n",
      order.size(), offsets.size());
  out += with_velocity ? "      <PointData Scalars=\"speed\" Vectors=\"velocity\">\n"
                       : "      <PointData Scalars=\"time\">\n";
  data_array(out, "time", 1, time);
  data_array(out, "tracer", 1, tracer_ids);
  data_array(out, "error", 1, error);
  if (with_velocity) {
    data_array(out, "velocity", 3, velocity);
    data_array(out, "speed", 1, speed);
  }
  out += "      </PointData>\n      <CellData Scalars=\"tracer\">\n";
  data_array(out, "tracer", 1, line_ids);
  out += "      </CellData>\n      <Points>\n";
  data_array(out, "Points", 3, points);
  out += "      </Points>\n      <Lines>\n";
  int_array(out, "Int64", "connectivity", connectivity);
  int_array(out, "Int64", "offsets", offsets);
  out += "      </Lines>\n    </Piece>\n  </PolyData>\n</VTKFile>\n";
  return out;
}

void write_trajectories_vtp(const LocationBatch& trajectories, const std::filesystem::path& path) {
  write_file_atomic(path, trajectories_vtp(trajectories));
}

void VtkGridOptions::validate() const {
  if (arc_segments < 1) throw OptionError("arc_segments", "must be >= 1");
}

std::string grids_vtu(const std::vector<NamedGrid>& grids, const VtkGridOptions& options) {
  options.validate();
  if (grids.empty() || grids.front().grid == nullptr) throw Error("VTK export: no grid to write");
  const grid::ClassGrid& first = *grids.front().grid;
  const grid::GridOptions& go = first.options();
  for (const auto& g : grids) {
    if (g.grid == nullptr) throw Error("VTK export: grid '" + g.name + "' is missing");
    const grid::GridOptions& o = g.grid->options();
    if (g.grid->cell_count() != first.cell_count() || o.kind != go.kind || o.nr != go.nr ||
        o.ntheta != go.ntheta || o.nx != go.nx || o.ny != go.ny || o.radius_mm != go.radius_mm)
      throw Error("VTK export: grid '" + g.name + "' has another layout than '" +
                  grids.front().name + "'");
  }
  const std::size_t cells = first.cell_count();

  // Geometry: every cell gets its own outline points (cells share no points, so a cell's
  // polygon is independent of its neighbours' arc subdivision).
  std::vector<double> points;
  std::vector<std::int64_t> connectivity, offsets;
  std::vector<std::int64_t> types;
  auto add_point = [&](double x, double y) {
    points.push_back(x);
    points.push_back(y);
    points.push_back(0.0);
    connectivity.push_back(static_cast<std::int64_t>(points.size() / 3 - 1));
  };
  const std::size_t m = options.arc_segments;
  for (std::size_t i = 0; i < cells; ++i) {
    const grid::CellGeometry c = first.geometry(i);
    if (go.kind == grid::GridKind::polar) {
      // Outer arc counter-clockwise, then the inner arc back (a single point at r = 0).
      for (std::size_t k = 0; k <= m; ++k) {
        const double th =
            c.theta0 + (c.theta1 - c.theta0) * static_cast<double>(k) / static_cast<double>(m);
        add_point(c.r1_mm * std::cos(th), c.r1_mm * std::sin(th));
      }
      if (c.r0_mm <= 0.0) {
        add_point(0.0, 0.0);
      } else {
        for (std::size_t k = 0; k <= m; ++k) {
          const double th =
              c.theta1 + (c.theta0 - c.theta1) * static_cast<double>(k) / static_cast<double>(m);
          add_point(c.r0_mm * std::cos(th), c.r0_mm * std::sin(th));
        }
      }
    } else {
      add_point(c.x0_mm, c.y0_mm);
      add_point(c.x1_mm, c.y0_mm);
      add_point(c.x1_mm, c.y1_mm);
      add_point(c.x0_mm, c.y1_mm);
    }
    offsets.push_back(static_cast<std::int64_t>(connectivity.size()));
    types.push_back(7);  // VTK_POLYGON
  }

  std::string out;
  out += "<?xml version=\"1.0\"?>\n";
  out += fmt::format(
      "<!-- peptflow Eulerian grid ({}): mill frame, mm, Z = 0 plane; fields integrated over "
      "the mill length; velocities m/s, omega rad/s, power W -->\n",
      grid::to_string(go.kind));
  out +=
      "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <UnstructuredGrid>\n";
  out += fmt::format("    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n", points.size() / 3,
                     cells);
  out += fmt::format("      <CellData Scalars=\"{}_f\" Vectors=\"{}_velocity\">\n",
                     grids.front().name, grids.front().name);
  for (const auto& ng : grids) {
    const CellTable t = cell_table(ng);
    for (const auto& c : t.columns)
      for (std::size_t i = 0; i < cells; ++i) check_finite(c.values[i], "a cell field", i);
    for (const auto& c : t.columns) data_array(out, ng.name + "_" + c.name, 1, c.values);
    if (ng.grid->has_velocity()) {
      // The velocity as one 3-component array too, for glyphs.
      std::vector<double> vel(3 * cells);
      const CellColumn* v[3] = {t.find("vx"), t.find("vy"), t.find("vz")};
      for (std::size_t i = 0; i < cells; ++i)
        for (std::size_t k = 0; k < 3; ++k) vel[3 * i + k] = v[k]->values[i];
      data_array(out, ng.name + "_velocity", 3, vel);
    }
  }
  out += "      </CellData>\n      <Points>\n";
  data_array(out, "Points", 3, points);
  out += "      </Points>\n      <Cells>\n";
  int_array(out, "Int64", "connectivity", connectivity);
  int_array(out, "Int64", "offsets", offsets);
  int_array(out, "UInt8", "types", types);
  out += "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n";
  return out;
}

void write_grids_vtu(const std::vector<NamedGrid>& grids, const std::filesystem::path& path,
                     const VtkGridOptions& options) {
  write_file_atomic(path, grids_vtu(grids, options));
}

}  // namespace peptflow::report
