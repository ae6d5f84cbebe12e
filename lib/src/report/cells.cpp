// The per-cell table of a binned class, and its CSV and HDF5 forms.
#include "peptflow/report/cells.hpp"

#include <fmt/format.h>

#include <array>
#include <cstdint>
#include <iterator>

#include "peptflow/core/error.hpp"
#include "peptflow/core/version.hpp"
#include "peptflow/io/hdf5_columns.hpp"
#include "peptflow/power/estimators.hpp"

namespace peptflow::report {
namespace {

/// Name, unit and text digits of every column, in table order (cell_power_W last).
struct ColumnSpec {
  const char* name;
  const char* unit;
  int digits;
};
constexpr ColumnSpec kColumns[] = {
    {"cell", "1", 0},   {"ir", "1", 0},           {"it", "1", 0},        {"x_mm", "mm", 6},
    {"y_mm", "mm", 6},  {"area_mm2", "mm2", 6},   {"f", "1", 8},         {"mass_kg", "kg", 6},
    {"vx", "m/s", 6},   {"vy", "m/s", 6},         {"vz", "m/s", 6},      {"vt", "m/s", 6},
    {"vr", "m/s", 6},   {"speed", "m/s", 6},      {"omega", "rad/s", 6}, {"samples", "1", 0},
    {"passes", "1", 0}, {"cell_power_W", "W", 6},
};
constexpr std::size_t kPowerColumn = std::size(kColumns) - 1;

/// The values of one cell, in kColumns order.
std::array<double, std::size(kColumns)> cell_row(const NamedGrid& ng, std::size_t i) {
  const grid::ClassGrid& g = *ng.grid;
  const auto& o = g.options();
  const grid::CellField f = g.field(i);
  const grid::CellGeometry geo = g.geometry(i);
  const bool polar = o.kind == grid::GridKind::polar;
  const std::size_t a = polar ? i / o.ntheta : i % o.nx, b = polar ? i % o.ntheta : i / o.nx;
  const auto d = [](std::size_t v) { return static_cast<double>(v); };
  return {d(i),
          d(a),
          d(b),
          f.occupied ? f.x_mm : geo.x_mm,
          f.occupied ? f.y_mm : geo.y_mm,
          geo.area_mm2,
          f.f,
          ng.mass_kg * f.f,
          f.vx,
          f.vy,
          f.vz,
          f.vt,
          f.vr,
          f.speed,
          f.omega,
          static_cast<double>(f.samples),
          static_cast<double>(f.passes),
          power::cell_power_w(f, ng.mass_kg, ng.g)};
}

/// Appends ",VALUE" of cell `i` of `c`.
void put_csv_value(std::string& out, const CellColumn& c, std::size_t i) {
  if (c.digits == 0)
    fmt::format_to(std::back_inserter(out), ",{}", static_cast<std::uint64_t>(c.values[i]));
  else
    fmt::format_to(std::back_inserter(out), ",{:.{}g}", c.values[i], c.digits);
}

}  // namespace

std::string csv_quote(const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) return text;
  std::string q = "\"";
  for (char ch : text) {
    if (ch == '"') q += '"';
    q += ch;
  }
  return q + '"';
}

const CellColumn* CellTable::find(std::string_view column) const noexcept {
  for (const auto& c : columns)
    if (c.name == column) return &c;
  return nullptr;
}

std::vector<std::string> cell_column_names(bool with_power) {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < std::size(kColumns); ++k)
    if (k != kPowerColumn || with_power) out.emplace_back(kColumns[k].name);
  return out;
}

CellTable cell_table(const NamedGrid& ng) {
  if (ng.grid == nullptr) throw Error("cell table: grid '" + ng.name + "' is missing");
  const std::size_t n = ng.grid->cell_count();
  const bool with_power = ng.omega_rad_s > 0.0;
  CellTable t{ng.name, {}};
  for (std::size_t k = 0; k < std::size(kColumns); ++k)
    if (k != kPowerColumn || with_power)
      t.columns.push_back(
          {kColumns[k].name, kColumns[k].unit, kColumns[k].digits, std::vector<double>(n)});
  for (std::size_t i = 0; i < n; ++i) {
    const auto row = cell_row(ng, i);
    for (std::size_t k = 0; k < t.columns.size(); ++k) t.columns[k].values[i] = row[k];
  }
  return t;
}

std::string cell_fields_csv(const std::vector<NamedGrid>& grids) {
  bool with_power = !grids.empty();
  for (const auto& g : grids) with_power = with_power && g.omega_rad_s > 0.0;
  std::string out = "class";
  for (const auto& name : cell_column_names(with_power)) {
    out += ',';
    out += name;
  }
  out += '\n';
  for (const auto& ng : grids) {
    const CellTable t = cell_table(ng);
    const std::size_t width = with_power ? t.columns.size() : kPowerColumn;
    const std::string name = csv_quote(ng.name);
    for (std::size_t i = 0; i < ng.grid->cell_count(); ++i) {
      out += name;
      for (std::size_t k = 0; k < width; ++k) put_csv_value(out, t.columns[k], i);
      out += '\n';
    }
  }
  return out;
}

void write_cell_fields_hdf5(const std::vector<NamedGrid>& grids,
                            const std::filesystem::path& path) {
  if (grids.empty() || grids.front().grid == nullptr)
    throw Error("write_cell_fields_hdf5: no grids");
  const auto& o = grids.front().grid->options();
  const bool polar = o.kind == grid::GridKind::polar;
  io::Hdf5ColumnFile file;
  file.text_attributes = {
      {"peptflow_version", std::string(version())},
      {"grid_kind", std::string(grid::to_string(o.kind))},
      {"frame", "mill frame: X horizontal (+ where the charge rises), Y up, Z along the axis"}};
  file.number_attributes = {{"radius_mm", o.radius_mm},
                            {"length_mm", o.length_mm},
                            {"n1", static_cast<double>(polar ? o.nr : o.nx)},
                            {"n2", static_cast<double>(polar ? o.ntheta : o.ny)}};
  for (const auto& ng : grids) {
    CellTable t = cell_table(ng);
    io::Hdf5ColumnGroup group{ng.name,
                              {{"mass_kg", ng.mass_kg},
                               {"observed_s", ng.grid->observed_time_s()},
                               {"fraction_outside", ng.grid->fraction_outside()}},
                              {}};
    for (auto& c : t.columns)
      group.columns.push_back({std::move(c.name), std::move(c.unit), std::move(c.values)});
    file.groups.push_back(std::move(group));
  }
  io::write_hdf5_columns(file, path);
}

}  // namespace peptflow::report
