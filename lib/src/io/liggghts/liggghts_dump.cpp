// LIGGGHTS / LAMMPS `dump custom` reader: a state machine over lines, one step header at a
// time, rows converted to peptflow units as they are read (memory: one line).
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "io/text_source.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"

namespace peptflow::io {

namespace {

constexpr std::size_t kMaxColumns = 256;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

bool parse_int(std::string_view s, std::int64_t& v) {
  s = trim(s);
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && !s.empty();
}

// Indices of the columns the reader uses, -1 when absent.
enum Col : std::size_t { c_id, c_type, c_radius, c_x, c_y, c_z, c_vx, c_vy, c_vz, c_count };
constexpr std::array<std::string_view, c_count> kColNames{"id", "type", "radius", "x", "y",
                                                          "z",  "vx",   "vy",     "vz"};

}  // namespace

void DumpReadOptions::validate() const {
  if (!(dt_s >= 0.0) || !std::isfinite(dt_s))
    throw OptionError("dt_s",
                      fmt::format("must be a time step >= 0 s (0: take ITEM: TIME), got {}", dt_s));
  if (!(length_to_mm > 0.0) || !std::isfinite(length_to_mm))
    throw OptionError("length_to_mm",
                      fmt::format("must be > 0 (1000 for metres), got {}", length_to_mm));
  if (!(velocity_to_m_per_s > 0.0) || !std::isfinite(velocity_to_m_per_s))
    throw OptionError("velocity_to_m_per_s",
                      fmt::format("must be > 0, got {}", velocity_to_m_per_s));
  if (!(time_to_s > 0.0) || !std::isfinite(time_to_s))
    throw OptionError("time_to_s", fmt::format("must be > 0, got {}", time_to_s));
  if (std::isnan(select.radius_min_mm) || std::isnan(select.radius_max_mm) ||
      select.radius_min_mm > select.radius_max_mm)
    throw OptionError("select.radius_min_mm",
                      fmt::format("radius range [{}, {}] mm is empty", select.radius_min_mm,
                                  select.radius_max_mm));
}

struct LiggghtsDumpReader::Impl {
  std::vector<std::filesystem::path> paths;
  std::size_t next_file = 0;
  std::unique_ptr<detail::TextSource> src;
  DumpReadOptions opt;
  SourceInfo info;
  std::vector<std::int64_t> ids_sorted;

  // Current step.
  DumpStep step;
  bool step_open = false;
  std::uint64_t rows_left = 0;
  std::uint64_t rows_done = 0;
  std::array<long, c_count> col{};  // field index of each used column, -1 if absent
  std::size_t ncol = 0;
  std::array<bool, c_count> first_present{};
  bool have_layout = false;
  std::vector<std::string> extra_names;  // in the order they are added to batches
  std::int64_t last_timestep = std::numeric_limits<std::int64_t>::min();
  std::uint64_t n_steps = 0, n_atoms = 0, n_selected = 0;

  const std::string& path() const { return src->path(); }
  std::uint64_t line() const { return src->line_number(); }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError::at_line(path(), line(), what);
  }

  // Next line of the current file; at its end, throws naming what was expected.
  std::string_view need_line(const char* what) {
    std::string_view s;
    if (!src->next_line(s)) fail(fmt::format("file ends inside a step header: expected {}", what));
    return trim(s);
  }

  // Reads the next step header, opening the next file at the end of one. False at the end.
  bool read_header() {
    std::string_view s;
    for (;;) {
      if (!src) {
        if (next_file >= paths.size()) return false;
        src = std::make_unique<detail::TextSource>(paths[next_file++]);
      }
      if (!src->next_line(s)) {
        src.reset();
        continue;
      }
      if (!detail::is_blank(s)) break;
    }
    step = DumpStep{};
    step.path = path();
    step.line = line();
    bool have_ts = false, have_n = false, have_time = false;
    double time_value = 0.0;
    std::uint64_t ts_line = 0;
    for (;;) {
      s = trim(s);
      if (s.substr(0, 6) != "ITEM: ")
        fail(fmt::format("expected an 'ITEM:' line of a dump custom step, found '{}'",
                         excerpt(s, 60)));
      const std::string_view item = trim(s.substr(6));
      if (item == "TIMESTEP") {
        const std::string_view v = need_line("the timestep");
        if (!parse_int(v, step.timestep))
          fail(fmt::format("timestep '{}' is not an integer", v.substr(0, 40)));
        have_ts = true;
        ts_line = line();
      } else if (item == "TIME") {
        const std::string_view v = need_line("the time");
        if (!detail::parse_double(v, time_value) || !std::isfinite(time_value))
          fail(fmt::format("time '{}' is not a finite number", v.substr(0, 40)));
        have_time = true;
      } else if (item == "NUMBER OF ATOMS") {
        const std::string_view v = need_line("the number of atoms");
        std::int64_t n = 0;
        if (!parse_int(v, n) || n < 0)
          fail(fmt::format("number of atoms '{}' is not a count", v.substr(0, 40)));
        step.atoms = static_cast<std::uint64_t>(n);
        have_n = true;
      } else if (item.substr(0, 10) == "BOX BOUNDS") {
        // Flags are the last three words ("ff pp ff"; triclinic boxes put "xy xz yz" first).
        std::array<std::string_view, 16> w;
        const std::size_t nw = detail::split_fields(item, ' ', w.data(), w.size());
        for (std::size_t a = 0; a < 3; ++a) {
          step.periodic[a] = nw >= 5 && nw <= w.size() && w[nw - 3 + a] == "pp";
          const std::string_view b = need_line("a box bounds line");
          std::array<std::string_view, 4> f;
          const std::size_t nf = detail::split_fields(b, ' ', f.data(), f.size());
          double lo = 0, hi = 0;
          if (nf < 2 || !detail::parse_double(f[0], lo) || !detail::parse_double(f[1], hi) ||
              !std::isfinite(lo) || !std::isfinite(hi) || !(hi > lo))
            fail(fmt::format("box bounds '{}' are not 'lo hi' with lo < hi", b.substr(0, 60)));
          step.lo_mm[a] = lo * opt.length_to_mm;
          step.hi_mm[a] = hi * opt.length_to_mm;
        }
      } else if (item == "UNITS") {
        need_line("the units");
      } else if (item.substr(0, 5) == "ATOMS") {
        parse_columns(item.substr(5));
        break;
      } else {
        fail(fmt::format("unknown block 'ITEM: {}'", item.substr(0, 40)));
      }
      s = need_line("the next ITEM line");
    }
    if (!have_ts) fail("step has no ITEM: TIMESTEP");
    if (!have_n) fail("step has no ITEM: NUMBER OF ATOMS");
    if (step.timestep < last_timestep)
      throw InputError::at_line(step.path.string(), ts_line,
                                fmt::format("timestep {} after {}: timesteps run backwards",
                                            step.timestep, last_timestep));
    last_timestep = step.timestep;
    if (have_time) {
      step.time_ms = time_value * opt.time_to_s * 1e3;
    } else if (opt.dt_s > 0.0) {
      step.time_ms = static_cast<double>(step.timestep - opt.step_origin) * opt.dt_s * 1e3;
    } else {
      throw InputError::at_line(step.path.string(), ts_line,
                                "the dump has no ITEM: TIME; set the time step (option dt_s)");
    }
    rows_left = step.atoms;
    rows_done = 0;
    step_open = true;
    ++n_steps;
    return true;
  }

  void parse_columns(std::string_view names) {
    std::array<std::string_view, kMaxColumns + 1> f;
    const std::size_t n = detail::split_fields(names, ' ', f.data(), f.size());
    if (n > kMaxColumns) fail(fmt::format("{} columns; at most {} are supported", n, kMaxColumns));
    col.fill(-1);
    for (std::size_t j = 0; j < n; ++j)
      for (std::size_t c = 0; c < c_count; ++c)
        if (f[j] == kColNames[c]) {
          if (col[c] >= 0) fail(fmt::format("column '{}' appears twice", kColNames[c]));
          col[c] = static_cast<long>(j);
        }
    ncol = n;
    for (Col c : {c_id, c_x, c_y, c_z})
      if (col[c] < 0)
        fail(
            fmt::format("missing required column '{}' (ITEM: ATOMS needs id x y z)", kColNames[c]));
    if (!opt.select.types.empty() && col[c_type] < 0)
      fail("selection by type needs a 'type' column");
    if ((opt.select.radius_min_mm > 0.0 || std::isfinite(opt.select.radius_max_mm)) &&
        col[c_radius] < 0)
      fail("selection by radius needs a 'radius' column");
    std::array<bool, c_count> present{};
    for (std::size_t c = 0; c < c_count; ++c) present[c] = col[c] >= 0;
    if (!have_layout) {
      first_present = present;
      have_layout = true;
      extra_names = {"tracer"};
      for (Col c : {c_type, c_radius, c_vx, c_vy, c_vz})
        if (present[c]) extra_names.emplace_back(kColNames[c]);
    } else if (present != first_present) {
      fail("the columns of this step differ from those of the first step");
    }
  }

  double field(const std::string_view* f, Col c) const {
    double v = 0.0;
    const auto j = static_cast<std::size_t>(col[c]);
    const bool ok = detail::parse_double(f[j], v);
    if (!ok || !std::isfinite(v)) detail::bad_number(path(), line(), kColNames[c], f[j], ok);
    return v;
  }

  double wrap(double v, std::size_t a) const {
    if (!opt.wrap_periodic || !step.periodic[a]) return v;
    const double lo = step.lo_mm[a], len = step.hi_mm[a] - step.lo_mm[a];
    if (v >= lo && v < lo + len) return v;
    v = lo + std::fmod(v - lo, len);
    if (v < lo) v += len;
    if (v >= lo + len) v -= len;
    return v;
  }

  // Reads one row of the open step; appends it to `out` if selected.
  void read_row(LocationBatch& out) {
    std::string_view s;
    if (!src->next_line(s) || trim(s).substr(0, 5) == "ITEM:")
      fail(fmt::format("step {} declares {} atoms but only {} rows follow", step.timestep,
                       step.atoms, rows_done));
    std::array<std::string_view, kMaxColumns + 1> f;
    const std::size_t n = detail::split_fields(s, ' ', f.data(), ncol + 1);
    if (n != ncol)
      fail(fmt::format("expected {} fields (the ITEM: ATOMS columns), found {}", ncol, n));
    --rows_left;
    ++rows_done;
    ++n_atoms;
    const double id = field(f.data(), c_id);
    if (id != std::floor(id)) fail(fmt::format("id {} is not an integer", id));
    double type = 0.0, radius = 0.0;
    if (col[c_type] >= 0) type = field(f.data(), c_type);
    if (col[c_radius] >= 0) radius = field(f.data(), c_radius) * opt.length_to_mm;
    // Every used field is checked, also in rows the selection drops.
    const double x = wrap(field(f.data(), c_x) * opt.length_to_mm, 0);
    const double y = wrap(field(f.data(), c_y) * opt.length_to_mm, 1);
    const double z = wrap(field(f.data(), c_z) * opt.length_to_mm, 2);
    std::array<double, 3> vel{};
    std::size_t nv = 0;
    for (Col c : {c_vx, c_vy, c_vz})
      if (col[c] >= 0) vel[nv++] = field(f.data(), c) * opt.velocity_to_m_per_s;
    const auto& sel = opt.select;
    if (!sel.types.empty() &&
        std::find(sel.types.begin(), sel.types.end(), static_cast<int>(type)) == sel.types.end())
      return;
    if (col[c_radius] >= 0 && (radius < sel.radius_min_mm || radius > sel.radius_max_mm)) return;
    if (!ids_sorted.empty() &&
        !std::binary_search(ids_sorted.begin(), ids_sorted.end(), static_cast<std::int64_t>(id)))
      return;
    std::array<double, 6> row{step.time_ms, x, y, z, 0.0, 0.0};
    out.push_back(row);
    const std::size_t r = out.size() - 1;
    std::size_t k = 0;
    out.extras()[k++].values[r] = id;
    if (col[c_type] >= 0) out.extras()[k++].values[r] = type;
    if (col[c_radius] >= 0) out.extras()[k++].values[r] = radius;
    for (std::size_t j = 0; j < nv; ++j) out.extras()[k++].values[r] = vel[j];
    ++n_selected;
  }

  void prepare(LocationBatch& out) const {
    out.clear();
    for (const auto& e : extra_names) out.add_extra(e);
  }
};

LiggghtsDumpReader::LiggghtsDumpReader(std::vector<std::filesystem::path> paths,
                                       DumpReadOptions options)
    : impl_(std::make_unique<Impl>()) {
  options.validate();
  if (paths.empty()) throw OptionError("paths", "no dump file given");
  impl_->paths = std::move(paths);
  impl_->opt = std::move(options);
  impl_->ids_sorted = impl_->opt.select.ids;
  std::sort(impl_->ids_sorted.begin(), impl_->ids_sorted.end());
  if (!impl_->read_header())
    throw InputError::in_file(impl_->paths.front().string(),
                              "holds no dump step (no ITEM: TIMESTEP)");
  SourceInfo& info = impl_->info;
  info.format = Format::liggghts;
  info.kind = DataKind::locations;
  info.paths = impl_->paths;
  info.columns.assign(LocationBatch::column_names.begin(), LocationBatch::column_names.end());
  for (const auto& e : impl_->extra_names) info.columns.push_back(e);
  info.header_text = "LIGGGHTS/LAMMPS dump custom";
  info.attributes["format"] = "liggghts-dump";
  info.attributes["dt_s"] = fmt::format("{}", impl_->opt.dt_s);
  info.attributes["step_origin"] = fmt::format("{}", impl_->opt.step_origin);
  info.attributes["first_timestep"] = fmt::format("{}", impl_->step.timestep);
}

LiggghtsDumpReader::~LiggghtsDumpReader() = default;

const SourceInfo& LiggghtsDumpReader::info() const noexcept { return impl_->info; }

bool LiggghtsDumpReader::next(LocationBatch& out, std::size_t max_rows) {
  Impl& m = *impl_;
  m.prepare(out);
  if (max_rows == 0) max_rows = 1;
  while (out.size() < max_rows) {
    if (!m.step_open && !m.read_header()) break;
    if (m.rows_left == 0) {
      m.step_open = false;
      continue;
    }
    m.read_row(out);
  }
  return !out.empty();
}

bool LiggghtsDumpReader::next_step(LocationBatch& out, DumpStep& step) {
  Impl& m = *impl_;
  m.prepare(out);
  if (!m.step_open && !m.read_header()) return false;
  while (m.rows_left > 0) m.read_row(out);
  m.step_open = false;
  step = m.step;
  return true;
}

ReadCounters LiggghtsDumpReader::counters() const {
  return {{"steps", impl_->n_steps}, {"atoms", impl_->n_atoms}, {"selected", impl_->n_selected}};
}

}  // namespace peptflow::io
