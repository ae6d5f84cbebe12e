// Experiment configuration: a small INI reader with line numbers in every message.
//
// Boost.ProgramOptions' config-file parser neither keeps line numbers nor allows the
// repeated [class] sections this format needs, so the file is split into sections here
// and each key is parsed by its own handler from a table; a handler throws BadValue and
// the reader turns it into "FILE:line N: key 'section.key': WHAT".
#include "peptflow/config/experiment.hpp"

#include <cerrno>
#include <cstring>
#include <charconv>
#include <cmath>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include <fmt/format.h>

#include "peptflow/core/error.hpp"

namespace peptflow::config {
namespace {

namespace fs = std::filesystem;

struct BadValue {
  std::string what;
};

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

double parse_number(const std::string& v) {
  const std::string t = trim(v);
  double out = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(out))
    throw BadValue{"expected a number, got '" + t + "'"};
  return out;
}

double positive(const std::string& v) {
  const double x = parse_number(v);
  if (!(x > 0.0)) throw BadValue{"must be > 0, got '" + trim(v) + "'"};
  return x;
}

double non_negative(const std::string& v) {
  const double x = parse_number(v);
  if (x < 0.0) throw BadValue{"must be >= 0, got '" + trim(v) + "'"};
  return x;
}

std::size_t count(const std::string& v, std::size_t min) {
  const double x = parse_number(v);
  if (x != std::floor(x) || x < static_cast<double>(min) || x > 1e9)
    throw BadValue{"expected a whole number >= " + std::to_string(min) + ", got '" + trim(v) +
                   "'"};
  return static_cast<std::size_t>(x);
}

std::vector<std::string> split_commas(const std::string& v) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : v) {
    if (c == ',') {
      parts.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(trim(cur));
  return parts;
}

Eigen::Vector3d vector3(const std::string& v) {
  const auto parts = split_commas(v);
  if (parts.size() != 3)
    throw BadValue{"expected 3 comma-separated numbers (x,y,z), got '" + trim(v) + "'"};
  Eigen::Vector3d out;
  for (int k = 0; k < 3; ++k) out[k] = parse_number(parts[static_cast<std::size_t>(k)]);
  return out;
}

/// One `key = value` line.
struct Entry {
  std::string key, value;
  std::size_t line = 0;
};
/// One section with its entries.
struct Section {
  std::string name;
  std::size_t line = 0;
  std::vector<Entry> entries;
};

std::vector<Section> split_sections(const std::string& text, const std::string& file) {
  std::vector<Section> sections;
  std::istringstream in(text);
  std::string raw;
  std::size_t line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    // Comments: '#' or ';' anywhere (no value of this format contains either).
    const std::size_t hash = raw.find_first_of("#;");
    const std::string line = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
    if (line.empty()) continue;
    if (line.front() == '[') {
      if (line.back() != ']' || line.size() < 3)
        throw InputError::at_line(file, line_no, "bad section header '" + line + "'");
      sections.push_back(Section{trim(line.substr(1, line.size() - 2)), line_no, {}});
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos)
      throw InputError::at_line(file, line_no, "expected 'key = value', got '" + line + "'");
    if (sections.empty())
      throw InputError::at_line(file, line_no,
                                "key '" + trim(line.substr(0, eq)) + "' before any [section]");
    Entry e{trim(line.substr(0, eq)), trim(line.substr(eq + 1)), line_no};
    if (e.key.empty()) throw InputError::at_line(file, line_no, "empty key");
    if (e.value.empty())
      throw InputError::at_line(file, line_no,
                                "key '" + sections.back().name + "." + e.key + "': empty value");
    sections.back().entries.push_back(std::move(e));
  }
  return sections;
}

using Handler = std::function<void(const std::string&)>;

/// Applies `handlers` to the entries of `s`; unknown or repeated keys are errors.
void apply(const Section& s, const std::map<std::string, Handler>& handlers,
           const std::string& file) {
  std::set<std::string> seen;
  for (const Entry& e : s.entries) {
    const std::string full = s.name + "." + e.key;
    const auto it = handlers.find(e.key);
    if (it == handlers.end()) {
      std::string known;
      for (const auto& [k, h] : handlers) known += (known.empty() ? "" : ", ") + k;
      throw InputError::at_line(file, e.line,
                                "unknown key '" + full + "' (known in [" + s.name + "]: " + known +
                                    ")");
    }
    if (!seen.insert(e.key).second)
      throw InputError::at_line(file, e.line, "key '" + full + "' given twice");
    try {
      it->second(e.value);
    } catch (const BadValue& b) {
      throw InputError::at_line(file, e.line, "key '" + full + "': " + b.what);
    } catch (const OptionError& o) {
      throw InputError::at_line(file, e.line, "key '" + full + "': " + o.what());
    }
  }
}

/// Largest experiment file read (bytes).
constexpr std::uintmax_t kMaxConfigBytes = 1 << 20;

fs::path resolve(const fs::path& base, const std::string& value) {
  const fs::path p(trim(value));
  return p.is_absolute() ? p : (base / p).lexically_normal();
}

/// Line of `key` in section `s`, or the section's line.
std::size_t line_of(const Section& s, const std::string& key) {
  for (const Entry& e : s.entries)
    if (e.key == key) return e.line;
  return s.line;
}

bool has(const Section& s, const std::string& key) {
  for (const Entry& e : s.entries)
    if (e.key == key) return true;
  return false;
}

}  // namespace

ExperimentConfig load_experiment(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError("open", path.string(), std::strerror(errno));
  // An experiment file is a page of text: refuse to load a huge file (a recording passed
  // by mistake) into memory.
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError("read", path.string(), "it is a directory");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxConfigBytes)
    throw InputError::in_file(path.string(),
                              fmt::format("{} bytes is too large for an experiment file (at most {}): "
                                          "is it a recording?", size, kMaxConfigBytes));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw IoError("read", path.string(), std::strerror(errno));
  return parse_experiment(text.str(), path);
}

ExperimentConfig parse_experiment(const std::string& text, const std::filesystem::path& path) {
  const std::string file = path.string();
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  ExperimentConfig cfg;
  cfg.source = path;
  const std::vector<Section> sections = split_sections(text, file);

  bool have_mill = false, have_charge = false, have_measurement = false;
  bool have_centre = false, have_diameter = false, have_length = false, have_speed = false;
  bool have_time_begin = false, have_time_end = false;
  std::size_t mill_line = 0;
  std::set<std::string> once;
  for (const Section& s : sections) {
    if (s.name != "class" && !once.insert(s.name).second)
      throw InputError::at_line(file, s.line, "section [" + s.name + "] given twice");
    if (s.name == "mill") {
      have_mill = true;
      mill_line = s.line;
      apply(s,
            {{"centre",
              [&](const std::string& v) {
                cfg.mill.centre = vector3(v);
                have_centre = true;
              }},
             {"axis", [&](const std::string& v) { cfg.mill.axis = vector3(v); }},
             {"up", [&](const std::string& v) { cfg.mill.up = vector3(v); }},
             {"diameter",
              [&](const std::string& v) {
                cfg.mill.diameter_mm = positive(v);
                have_diameter = true;
              }},
             {"length",
              [&](const std::string& v) {
                cfg.mill.length_mm = positive(v);
                have_length = true;
              }},
             {"speed",
              [&](const std::string& v) {
                cfg.speed_rpm = positive(v);
                have_speed = true;
              }},
             {"speed_log",
              [&](const std::string& v) {
                cfg.speed_log = resolve(base, v);
                have_speed = true;
              }},
             {"rotation",
              [&](const std::string& v) {
                const std::string t = trim(v);
                if (t != "ccw" && t != "cw")
                  throw BadValue{"expected ccw or cw, got '" + t + "'"};
                cfg.mill.rotation = grid::rotation_from_string(t, "mill.rotation");
              }}},
            file);
      if (has(s, "speed") && has(s, "speed_log"))
        throw InputError::at_line(file, line_of(s, "speed_log"),
                                  "key 'mill.speed_log': give either speed or speed_log, not both");
    } else if (s.name == "charge") {
      have_charge = true;
      apply(s, {{"bulk_density", [&](const std::string& v) { cfg.bulk_density_kg_m3 = positive(v); }}},
            file);
    } else if (s.name == "class") {
      ClassConfig c;
      c.line = s.line;
      apply(s,
            {{"name", [&](const std::string& v) { c.name = trim(v); }},
             {"diameter", [&](const std::string& v) { c.diameter_mm = positive(v); }},
             {"mass", [&](const std::string& v) { c.mass_kg = positive(v); }},
             {"data",
              [&](const std::string& v) {
                for (const auto& part : split_commas(v)) {
                  if (part.empty()) throw BadValue{"empty file name in '" + trim(v) + "'"};
                  c.data.push_back(resolve(base, part));
                }
              }}},
            file);
      for (const char* key : {"name", "diameter", "mass", "data"})
        if (!has(s, key))
          throw InputError::at_line(file, s.line,
                                    std::string("missing key 'class.") + key + "' in this [class]");
      for (const auto& other : cfg.classes)
        if (other.name == c.name)
          throw InputError::at_line(file, line_of(s, "name"),
                                    "key 'class.name': class '" + c.name + "' given twice");
      cfg.classes.push_back(std::move(c));
    } else if (s.name == "measurement") {
      have_measurement = true;
      auto& m = cfg.measurement;
      apply(s,
            {{"torque_log", [&](const std::string& v) { m.torque_log = resolve(base, v); }},
             {"empty_torque", [&](const std::string& v) { m.empty_torque_nm = non_negative(v); }},
             {"empty_torque_log",
              [&](const std::string& v) { m.empty_torque_log = resolve(base, v); }},
             {"empty_torque_stderr",
              [&](const std::string& v) { m.empty_torque_stderr_nm = non_negative(v); }},
             {"revolutions_per_block",
              [&](const std::string& v) { m.revolutions_per_block = count(v, 1); }}},
            file);
      if (!has(s, "torque_log"))
        throw InputError::at_line(file, s.line, "missing key 'measurement.torque_log'");
      if (has(s, "empty_torque") == has(s, "empty_torque_log"))
        throw InputError::at_line(file, s.line,
                                  "give exactly one of 'measurement.empty_torque' and "
                                  "'measurement.empty_torque_log'");
    } else if (s.name == "grid") {
      auto& g = cfg.grid;
      apply(s,
            {{"kind", [&](const std::string& v) { g.kind = grid::grid_kind_from_string(trim(v), "grid.kind"); }},
             {"nr", [&](const std::string& v) { g.nr = count(v, 1); }},
             {"ntheta", [&](const std::string& v) { g.ntheta = count(v, 4); }},
             {"nx", [&](const std::string& v) { g.nx = count(v, 1); }},
             {"ny", [&](const std::string& v) { g.ny = count(v, 1); }},
             {"max_gap_ms", [&](const std::string& v) { g.max_gap_ms = positive(v); }},
             {"weighting",
              [&](const std::string& v) {
                g.weighting = grid::tracer_weighting_from_string(trim(v), "grid.weighting");
              }},
             {"threads", [&](const std::string& v) { g.threads = count(v, 0); }}},
            file);
    } else if (s.name == "blocks") {
      apply(s,
            {{"count", [&](const std::string& v) { cfg.blocks.count = count(v, 1); }},
             {"block_s", [&](const std::string& v) { cfg.blocks.block_ms = 1000.0 * positive(v); }}},
            file);
    } else if (s.name == "power") {
      apply(s,
            {{"g", [&](const std::string& v) { cfg.power.g = positive(v); }},
             {"en_masse_tolerance",
              [&](const std::string& v) {
                const double x = positive(v);
                if (x > 1.0) throw BadValue{"must be in (0, 1], got '" + trim(v) + "'"};
                cfg.power.en_masse_tolerance = x;
              }},
             {"rising_min_vy", [&](const std::string& v) { cfg.power.rising_min_vy = non_negative(v); }},
             {"cell_set",
              [&](const std::string& v) {
                const std::string t = trim(v);
                if (t == "all") cfg.headline_cell_set = power::CellSet::all;
                else if (t == "rising") cfg.headline_cell_set = power::CellSet::rising;
                else if (t == "en_masse") cfg.headline_cell_set = power::CellSet::en_masse;
                else throw BadValue{"expected all, rising or en_masse, got '" + t + "'"};
              }},
             {"charge_fraction",
              [&](const std::string& v) {
                const double x = positive(v);
                if (x > 1.0) throw BadValue{"must be in (0, 1], got '" + trim(v) + "'"};
                cfg.descriptors.charge_fraction = x;
              }},
             {"contact_fraction",
              [&](const std::string& v) {
                const double x = positive(v);
                if (x > 1.0) throw BadValue{"must be in (0, 1], got '" + trim(v) + "'"};
                cfg.descriptors.contact_fraction = x;
              }}},
            file);
    } else if (s.name == "reconstruct") {
      auto& r = cfg.reconstruct;
      apply(s,
            {{"method",
              [&](const std::string& v) {
                const std::string t = trim(v);
                if (t != "birmingham" && t != "robust" && t != "multi")
                  throw BadValue{"expected birmingham, robust or multi, got '" + t + "'"};
                r.method = t;
              }},
             {"sample_size", [&](const std::string& v) { r.sample_size = count(v, 2); }},
             {"overlap", [&](const std::string& v) { r.overlap = count(v, 0); }},
             {"fopt",
              [&](const std::string& v) {
                const double x = positive(v);
                if (x > 1.0) throw BadValue{"must be in (0, 1], got '" + trim(v) + "'"};
                r.fopt = x;
              }},
             {"threads", [&](const std::string& v) { r.threads = count(v, 0); }}},
            file);
      if (r.overlap >= r.sample_size)
        throw InputError::at_line(file, line_of(s, "overlap"),
                                  "key 'reconstruct.overlap': must be < sample_size");
    } else if (s.name == "track") {
      auto& t = cfg.track;
      apply(s,
            {{"tracers", [&](const std::string& v) { t.expected_tracers = static_cast<int>(count(v, 0)); }},
             {"max_error_mm", [&](const std::string& v) { t.max_error_mm = positive(v); }},
             {"max_gap_ms", [&](const std::string& v) { t.max_gap_ms = positive(v); }},
             {"max_speed", [&](const std::string& v) { t.max_speed_m_s = positive(v); }},
             {"velocity_window",
              [&](const std::string& v) { t.velocity_window = static_cast<int>(count(v, 3)); }}},
            file);
    } else if (s.name == "time") {
      apply(s,
            {{"begin",
              [&](const std::string& v) {
                cfg.t_begin_s = parse_number(v);
                have_time_begin = true;
              }},
             {"end",
              [&](const std::string& v) {
                cfg.t_end_s = parse_number(v);
                have_time_end = true;
              }}},
            file);
      if (have_time_begin && have_time_end && !(*cfg.t_end_s > *cfg.t_begin_s))
        throw InputError::at_line(file, line_of(s, "end"), "key 'time.end': must be > time.begin");
    } else {
      throw InputError::at_line(file, s.line,
                                "unknown section [" + s.name +
                                    "] (known: mill, charge, class, measurement, grid, blocks, "
                                    "power, reconstruct, track, time)");
    }
  }

  if (!have_mill) throw InputError::in_file(file, "missing section [mill]");
  if (!have_centre) throw InputError::at_line(file, mill_line, "missing key 'mill.centre'");
  if (!have_diameter) throw InputError::at_line(file, mill_line, "missing key 'mill.diameter'");
  if (!have_length) throw InputError::at_line(file, mill_line, "missing key 'mill.length'");
  if (!have_speed)
    throw InputError::at_line(file, mill_line, "missing key 'mill.speed' (or 'mill.speed_log')");
  if (!have_charge) throw InputError::in_file(file, "missing section [charge] (key bulk_density)");
  if (!(cfg.bulk_density_kg_m3 > 0.0))
    throw InputError::in_file(file, "missing key 'charge.bulk_density'");
  if (cfg.classes.empty()) throw InputError::in_file(file, "no [class] section");
  if (!have_measurement) throw InputError::in_file(file, "missing section [measurement]");
  for (const auto& c : cfg.classes)
    if (!(c.diameter_mm < cfg.mill.diameter_mm))
      throw InputError::at_line(file, c.line,
                                "key 'class.diameter': bead larger than the mill in class '" +
                                    c.name + "'");
  try {
    cfg.mill.validate();
  } catch (const OptionError& e) {
    throw InputError::at_line(file, mill_line, e.what());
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
  return cfg;
}

}  // namespace peptflow::config
