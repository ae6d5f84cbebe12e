// The experiment file: its schema on the INI engine (config/ini.hpp).
#include "peptflow/config/experiment.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <boost/program_options.hpp>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <set>
#include <sstream>

#include "config/ini.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"

namespace peptflow::config {
namespace {

namespace fs = std::filesystem;
using namespace ini;  // NOLINT: the engine's typed values name the keys below

/// Largest experiment file read (bytes).
constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

fs::path resolve(const fs::path& base, const std::string& value) {
  const fs::path p(trim(value));
  return p.is_absolute() ? p : (base / p).lexically_normal();
}

/// Why `name` cannot be a class name ("" if it can): class names become parts of file
/// names (trajectories_NAME.vtp), HDF5 group names and CSV fields, so a '/' would leave
/// the output folder and control characters would corrupt the tables.
std::string unsafe_name_reason(const std::string& name) {
  if (name.empty()) return "empty class name";
  if (name.size() > 64) return "class name longer than 64 characters";
  if (name.front() == '.') return "class name '" + name + "' starts with '.'";
  for (char ch : name) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '/' || ch == '\\' || u < 0x20 || u == 0x7f)
      return "class name may not contain '/', '\\' or control characters (it becomes part of "
             "file and HDF5 names)";
  }
  return "";
}

/// Every class keeps its grid of cells per time block and in total (grid/eulerian.hpp):
/// with a block count the product is known here, before any data is read.
void check_grid_memory(const ExperimentConfig& cfg, const std::string& file) {
  if (cfg.blocks.block_ms > 0.0) return;  // block length: bounded per class when binning
  const grid::GridOptions& g = cfg.grid;
  const std::size_t cells = g.kind == grid::GridKind::polar ? g.nr * g.ntheta : g.nx * g.ny;
  const double bytes = static_cast<double>(cells) * static_cast<double>(cfg.blocks.count + 1) *
                       static_cast<double>(cfg.classes.size()) *
                       static_cast<double>(sizeof(grid::CellSums));
  if (bytes > grid::kMaxGridBytes)
    throw InputError::in_file(
        file, fmt::format("[grid] and [blocks]: {} cells x {} grids ({} time blocks and the "
                          "total) x {} classes need {:.1f} GB of cell sums, more than the {:.0f} "
                          "GB allowed: use fewer cells or blocks",
                          cells, cfg.blocks.count + 1, cfg.blocks.count, cfg.classes.size(),
                          bytes / 1e9, grid::kMaxGridBytes / 1e9));
}

/// Same file: the same path, or two paths to one inode (a link, '..' in a path).
bool same_file(const fs::path& a, const fs::path& b) {
  if (a.lexically_normal() == b.lexically_normal()) return true;
  std::error_code ec;
  return fs::equivalent(a, b, ec) && !ec;
}

}  // namespace

ExperimentConfig load_experiment(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("open", path.string(), std::strerror(errno));
  // An experiment file is a page of text: refuse to load a huge file (a recording passed
  // by mistake) into memory.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw IoError("read", path.string(), "it is a directory");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxConfigBytes)
    throw InputError::in_file(
        path.string(), fmt::format("{} bytes is too large for an experiment file (at most {}): "
                                   "is it a recording?",
                                   size, kMaxConfigBytes));
  // Read at most one byte past the limit whatever the file is: a FIFO or a device
  // (/dev/zero) has no size to check up front and is read once, bounded.
  std::string text(kMaxConfigBytes + 1, '\0');
  in.read(text.data(), static_cast<std::streamsize>(text.size()));
  if (in.bad()) throw IoError("read", path.string(), std::strerror(errno));
  text.resize(static_cast<std::size_t>(in.gcount()));
  if (text.size() > kMaxConfigBytes)
    throw InputError::in_file(path.string(),
                              fmt::format("more than {} bytes is too large for an experiment file: "
                                          "is it a recording or a device?",
                                          kMaxConfigBytes));
  if (text.find('\0') != std::string::npos)
    throw InputError::in_file(path.string(),
                              "NUL byte: an experiment file is text (is it a binary file?)");
  return parse_experiment(text, path);
}

std::vector<std::filesystem::path> input_files(const ExperimentConfig& cfg) {
  std::vector<fs::path> files{cfg.source};
  for (const fs::path& p :
       {cfg.speed_log, cfg.measurement.torque_log, cfg.measurement.empty_torque_log})
    if (!p.empty()) files.push_back(p);
  for (const auto& c : cfg.classes) files.insert(files.end(), c.data.begin(), c.data.end());
  return files;
}

namespace {

/// What the sections read so far held, for the checks across sections.
struct Seen {
  bool mill = false, charge = false, measurement = false;
  bool centre = false, diameter = false, length = false, speed = false;
  std::size_t mill_line = 0;
};

/// The file being read and the configuration it fills.
struct Context {
  const std::string& file;
  const fs::path& base;  ///< relative paths are relative to the file's folder
  ExperimentConfig& cfg;
  Seen seen;
};

// ---- One reader per section: declares its keys, parses, stores the values.

void read_mill(const Section& s, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const fs::path& base = x.base;
  x.seen.mill = true;
  x.seen.mill_line = s.line;
  r.key<Vec3>("centre").key<Vec3>("axis").key<Vec3>("up").key<Positive>("diameter");
  r.key<Positive>("length").key<Positive>("speed").key<Text>("speed_log").key<Text>("rotation");
  r.parse();
  x.seen.centre = r.has("centre");
  x.seen.diameter = r.has("diameter");
  x.seen.length = r.has("length");
  x.seen.speed = r.has("speed") || r.has("speed_log");
  r.with<Vec3>("centre", [&](const Vec3& v) { cfg.mill.centre = v.v; });
  r.with<Vec3>("axis", [&](const Vec3& v) { cfg.mill.axis = v.v; });
  r.with<Vec3>("up", [&](const Vec3& v) { cfg.mill.up = v.v; });
  r.with<Positive>("diameter", [&](const Positive& v) { cfg.mill.diameter_mm = v.v; });
  r.with<Positive>("length", [&](const Positive& v) { cfg.mill.length_mm = v.v; });
  r.with<Positive>("speed", [&](const Positive& v) { cfg.speed_rpm = v.v; });
  r.with<Text>("speed_log", [&](const Text& v) { cfg.speed_log = resolve(base, v.v); });
  r.with<Text>("rotation", [&](const Text& v) {
    if (v.v != "ccw" && v.v != "cw") throw BadValue{"expected ccw or cw, got '" + v.v + "'"};
    cfg.mill.rotation = grid::rotation_from_string(v.v, "mill.rotation");
  });
  if (r.has("speed") && r.has("speed_log"))
    r.fail("speed_log", "give either speed or speed_log, not both");
}

void read_charge(const Section& /*s*/, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  x.seen.charge = true;
  r.key<Positive>("bulk_density").parse();
  r.with<Positive>("bulk_density", [&](const Positive& v) { cfg.bulk_density_kg_m3 = v.v; });
}

void read_class(const Section& s, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const fs::path& base = x.base;
  const std::string& file = x.file;
  ClassConfig c;
  c.line = s.line;
  r.key<Text>("name").key<Positive>("diameter").key<Positive>("mass").key<PathList>("data");
  r.key<IdList>("select_type").key<Range>("select_radius_mm").key<IdList>("tracer_ids");
  r.key<Positive>("dem_dt_s").key<Index>("dem_step_origin").key<Positive>("dem_length_to_mm");
  r.key<Flag>("virtual_pept").key<Count<1>>("dem_every");
  r.parse();
  for (const char* key : {"name", "diameter", "mass", "data"})
    if (!r.has(key))
      throw InputError::at_line(file, s.line,
                                std::string("missing key 'class.") + key + "' in this [class]");
  c.name = r.get<Text>("name")->v;
  if (const std::string why = unsafe_name_reason(c.name); !why.empty()) r.fail("name", why);
  c.diameter_mm = r.get<Positive>("diameter")->v;
  c.mass_kg = r.get<Positive>("mass")->v;
  // A named copy: a range-for over a member of the temporary optional would dangle.
  const PathList data = *r.get<PathList>("data");
  for (const auto& p : data.v) {
    const fs::path full = resolve(base, p);
    for (const auto& seen : c.data)
      if (same_file(seen, full))
        r.fail("data", "'" + full.string() + "' is listed twice (as '" + seen.string() +
                           "'): its rows would count twice");
    c.data.push_back(full);
  }
  // DEM keys: how dumps are read and which particles they contribute.
  io::DumpReadOptions& d = c.dump;
  r.with<IdList>("select_type", [&](const IdList& v) {
    for (auto t : v.v) {
      if (t > 1000000) throw BadValue{"atom type " + std::to_string(t) + " is not plausible"};
      d.select.types.push_back(static_cast<int>(t));
    }
  });
  r.with<Range>("select_radius_mm", [&](const Range& v) {
    d.select.radius_min_mm = v.lo;
    d.select.radius_max_mm = v.hi;
  });
  r.with<IdList>("tracer_ids", [&](const IdList& v) { d.select.ids = v.v; });
  r.with<Positive>("dem_dt_s", [&](const Positive& v) { d.dt_s = v.v; });
  r.with<Index>("dem_step_origin", [&](const Index& v) { d.step_origin = v.v; });
  r.with<Positive>("dem_length_to_mm", [&](const Positive& v) { d.length_to_mm = v.v; });
  r.with<Count<1>>("dem_every", [&](const Count<1>& v) { c.dem_every = v.v; });
  r.with<Flag>("virtual_pept", [&](const Flag& v) {
    if (v.v && d.select.ids.empty())
      throw BadValue{"needs tracer_ids (the DEM particles to pass through the camera)"};
    c.virtual_pept = v.v;
  });
  for (const char* key : {"select_type", "select_radius_mm", "tracer_ids", "dem_dt_s",
                          "dem_step_origin", "dem_length_to_mm", "dem_every", "virtual_pept"})
    if (r.has(key)) {
      const std::size_t l = r.line(key);
      if (c.dem_key_line == 0 || l < c.dem_key_line) c.dem_key_line = l;
    }
  for (const auto& other : cfg.classes)
    if (other.name == c.name) r.fail("name", "class '" + c.name + "' given twice");
  cfg.classes.push_back(std::move(c));
}

void read_measurement(const Section& s, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const fs::path& base = x.base;
  const std::string& file = x.file;
  x.seen.measurement = true;
  auto& m = cfg.measurement;
  r.key<Text>("torque_log").key<NonNegative>("empty_torque").key<Text>("empty_torque_log");
  r.key<NonNegative>("empty_torque_stderr").key<Count<1>>("revolutions_per_block");
  r.key<Text>("torque_column").key<Positive>("dem_dt_s").key<Index>("dem_step_origin");
  r.parse();
  r.with<Text>("torque_log", [&](const Text& v) { m.torque_log = resolve(base, v.v); });
  r.with<NonNegative>("empty_torque", [&](const NonNegative& v) { m.empty_torque_nm = v.v; });
  r.with<Text>("empty_torque_log", [&](const Text& v) { m.empty_torque_log = resolve(base, v.v); });
  r.with<NonNegative>("empty_torque_stderr",
                      [&](const NonNegative& v) { m.empty_torque_stderr_nm = v.v; });
  r.with<Count<1>>("revolutions_per_block",
                   [&](const Count<1>& v) { m.revolutions_per_block = v.v; });
  r.with<Text>("torque_column", [&](const Text& v) { m.torque_column = v.v; });
  r.with<Positive>("dem_dt_s", [&](const Positive& v) { m.dem_dt_s = v.v; });
  r.with<Index>("dem_step_origin", [&](const Index& v) { m.dem_step_origin = v.v; });
  if (!r.has("torque_log"))
    throw InputError::at_line(file, s.line, "missing key 'measurement.torque_log'");
  if (r.has("empty_torque") == r.has("empty_torque_log"))
    throw InputError::at_line(file, s.line,
                              "give exactly one of 'measurement.empty_torque' and "
                              "'measurement.empty_torque_log'");
}

void read_grid(const Section& s, SectionReader& /*r*/, Context& x) {
  // Not validated here: the mill's radius and length are filled in by check_experiment.
  apply_table(s, x.file, grid::grid_option_table(), x.cfg.grid, false);
}

void read_blocks(const Section& s, SectionReader& /*r*/, Context& x) {
  apply_table(s, x.file, grid::block_option_table(), x.cfg.blocks, false);
}

void read_power(const Section& /*s*/, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  r.key<Positive>("g").key<UnitFraction>("en_masse_tolerance").key<NonNegative>("rising_min_vy");
  r.key<Text>("cell_set")
      .key<UnitFraction>("charge_fraction")
      .key<UnitFraction>("contact_fraction");
  r.parse();
  r.with<Positive>("g", [&](const Positive& v) { cfg.power.g = v.v; });
  r.with<UnitFraction>("en_masse_tolerance",
                       [&](const UnitFraction& v) { cfg.power.en_masse_tolerance = v.v; });
  r.with<NonNegative>("rising_min_vy",
                      [&](const NonNegative& v) { cfg.power.rising_min_vy = v.v; });
  r.with<Text>("cell_set", [&](const Text& v) {
    if (v.v == "all")
      cfg.headline_cell_set = power::CellSet::all;
    else if (v.v == "rising")
      cfg.headline_cell_set = power::CellSet::rising;
    else if (v.v == "en_masse")
      cfg.headline_cell_set = power::CellSet::en_masse;
    else
      throw BadValue{"expected all, rising or en_masse, got '" + v.v + "'"};
  });
  r.with<UnitFraction>("charge_fraction",
                       [&](const UnitFraction& v) { cfg.descriptors.charge_fraction = v.v; });
  r.with<UnitFraction>("contact_fraction",
                       [&](const UnitFraction& v) { cfg.descriptors.contact_fraction = v.v; });
}

void read_reconstruct(const Section& s, SectionReader& /*r*/, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const std::string& file = x.file;
  apply_table(s, file, reconstruct::reconstruct_option_table(), cfg.reconstruct);
}

void read_track(const Section& s, SectionReader& /*r*/, Context& x) {
  const auto& table = track::track_option_table();
  apply_table(s, x.file, table, x.cfg.track.options);
  const Entry* points = nullptr;
  const Entry* ms = nullptr;
  for (const Entry& e : s.entries) {
    const std::string& name = table.find(e.key)->name;
    if (name == "window") points = &e;
    if (name == "window_ms") ms = &e;
  }
  if (points && ms)
    throw InputError::at_line(x.file, std::max(points->line, ms->line),
                              "key 'track." + (points->line > ms->line ? points : ms)->key +
                                  "': give " + points->key + " or " + ms->key + ", not both");
  x.cfg.track.velocity_window_given = points || ms;
}

void read_time(const Section& /*s*/, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  r.key<Number>("begin").key<Number>("end").parse();
  r.with<Number>("begin", [&](const Number& v) { cfg.t_begin_s = v.v; });
  r.with<Number>("end", [&](const Number& v) { cfg.t_end_s = v.v; });
  if (cfg.t_begin_s && cfg.t_end_s && !(*cfg.t_end_s > *cfg.t_begin_s))
    r.fail("end", "must be > time.begin");
}

void read_virtual_pept(const Section& s, SectionReader& r, Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const std::string& file = x.file;
  auto& vp = cfg.virtual_pept;
  auto& cam = vp.camera;
  r.key<Vec3>("offset_mm").key<Positive>("separation_mm").key<Positive>("face_width_mm");
  r.key<Positive>("face_height_mm")
      .key<NonNegative>("blur_fwhm_mm")
      .key<Positive>("lor_rate_per_s");
  r.key<Fraction>("scatter_fraction").key<Fraction>("random_fraction");
  r.key<NonNegative>("positron_range_mm").key<Index>("seed").key<Text>("geometry");
  r.key<Positive>("ring_radius_mm")
      .key<Positive>("ring_length_mm")
      .key<Positive>("ring_fov_radius_mm");
  r.parse();
  r.with<Text>("geometry", [&](const Text& v) {
    if (v.v != "faces" && v.v != "ring")
      throw BadValue{"expected faces or ring, got '" + v.v + "'"};
    cam.geometry = sim::camera_geometry_from_string(v.v.c_str());
  });
  r.with<Positive>("ring_radius_mm", [&](const Positive& v) { cam.ring_radius_mm = v.v; });
  r.with<Positive>("ring_length_mm", [&](const Positive& v) { cam.ring_length_mm = v.v; });
  r.with<Positive>("ring_fov_radius_mm", [&](const Positive& v) { cam.ring_fov_radius_mm = v.v; });
  r.with<Vec3>("offset_mm", [&](const Vec3& v) { vp.offset_mm = v.v; });
  r.with<Positive>("separation_mm", [&](const Positive& v) { cam.separation_mm = v.v; });
  r.with<Positive>("face_width_mm", [&](const Positive& v) { cam.face_width_mm = v.v; });
  r.with<Positive>("face_height_mm", [&](const Positive& v) { cam.face_height_mm = v.v; });
  r.with<NonNegative>("blur_fwhm_mm", [&](const NonNegative& v) { cam.blur_fwhm_mm = v.v; });
  r.with<Positive>("lor_rate_per_s", [&](const Positive& v) { cam.lor_rate_per_s = v.v; });
  r.with<Fraction>("scatter_fraction", [&](const Fraction& v) { cam.scatter_fraction = v.v; });
  r.with<Fraction>("random_fraction", [&](const Fraction& v) { cam.random_fraction = v.v; });
  r.with<NonNegative>("positron_range_mm",
                      [&](const NonNegative& v) { cam.positron_range_mm = v.v; });
  r.with<Index>("seed", [&](const Index& v) { vp.seed = static_cast<std::uint64_t>(v.v); });
  try {
    cam.validate();
  } catch (const OptionError& e) {
    // CameraOptions names its members, which are the keys of this section.
    if (r.has(e.option())) r.fail(e.option(), e.reason());
    throw InputError::at_line(file, s.line, "[virtual_pept]: " + std::string(e.what()));
  }
}

using SectionFn = void (*)(const Section&, SectionReader&, Context&);
constexpr std::pair<std::string_view, SectionFn> kSections[] = {
    {"mill", read_mill},
    {"charge", read_charge},
    {"class", read_class},
    {"measurement", read_measurement},
    {"grid", read_grid},
    {"blocks", read_blocks},
    {"power", read_power},
    {"reconstruct", read_reconstruct},
    {"track", read_track},
    {"time", read_time},
    {"virtual_pept", read_virtual_pept},
};

/// The checks across sections (required sections and keys, sizes against the mill), after
/// every section is read; fills the grid's mill dimensions.
void check_experiment(Context& x) {
  ExperimentConfig& cfg = x.cfg;
  const std::string& file = x.file;
  if (!x.seen.mill) throw InputError::in_file(file, "missing section [mill]");
  if (!x.seen.centre)
    throw InputError::at_line(file, x.seen.mill_line, "missing key 'mill.centre'");
  if (!x.seen.diameter)
    throw InputError::at_line(file, x.seen.mill_line, "missing key 'mill.diameter'");
  if (!x.seen.length)
    throw InputError::at_line(file, x.seen.mill_line, "missing key 'mill.length'");
  if (!x.seen.speed)
    throw InputError::at_line(file, x.seen.mill_line,
                              "missing key 'mill.speed' (or 'mill.speed_log')");
  if (!x.seen.charge)
    throw InputError::in_file(file, "missing section [charge] (key bulk_density)");
  if (!(cfg.bulk_density_kg_m3 > 0.0))
    throw InputError::in_file(file, "missing key 'charge.bulk_density'");
  if (cfg.classes.empty()) throw InputError::in_file(file, "no [class] section");
  if (!x.seen.measurement) throw InputError::in_file(file, "missing section [measurement]");
  for (const auto& c : cfg.classes)
    if (!(c.diameter_mm < cfg.mill.diameter_mm))
      throw InputError::at_line(
          file, c.line,
          "key 'class.diameter': bead larger than the mill in class '" + c.name + "'");
  try {
    cfg.mill.validate();
  } catch (const OptionError& e) {
    throw InputError::at_line(file, x.seen.mill_line, e.what());
  }
  cfg.grid.radius_mm = cfg.mill.radius_mm();
  cfg.grid.length_mm = cfg.mill.length_mm;
  try {
    cfg.grid.validate();
    cfg.blocks.validate();
    cfg.descriptors.validate();
  } catch (const OptionError& e) {
    throw InputError::in_file(file, e.what());
  }
  check_grid_memory(cfg, file);
}

}  // namespace

ExperimentConfig parse_experiment(const std::string& text, const std::filesystem::path& path) {
  const std::string file = path.string();
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  ExperimentConfig cfg;
  cfg.source = path;
  Context x{file, base, cfg, {}};
  std::set<std::string> once;
  for (const Section& s : split_sections(text, file)) {
    if (s.name != "class" && !once.insert(s.name).second)
      throw InputError::at_line(file, s.line, "section [" + s.name + "] given twice");
    const auto* known = std::find_if(std::begin(kSections), std::end(kSections),
                                     [&](const auto& k) { return k.first == s.name; });
    if (known == std::end(kSections))
      throw InputError::at_line(file, s.line,
                                "unknown section [" + s.name +
                                    "] (known: mill, charge, class, measurement, grid, blocks, "
                                    "power, reconstruct, track, time, virtual_pept)");
    SectionReader r(s, file);
    known->second(s, r, x);
  }
  check_experiment(x);
  return cfg;
}

}  // namespace peptflow::config
