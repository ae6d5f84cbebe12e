// Experiment configuration on Boost.ProgramOptions, with line numbers in every message.
//
// Boost's config-file parser knows neither line numbers nor repeated sections, so the file
// is first split into sections here (comments stripped, each `key = value` line
// remembered with its line). Each section is then handed to po::parse_config_file as its
// own small stream, against an options_description of that section whose values are typed
// (Positive, Vec3, Count<min>, ...: each type's validate() below converts and checks the
// text). Boost's errors are translated into InputError "FILE:line N: key 'section.key':
// WHAT": unknown_option -> "unknown key", multiple_occurrences -> "given twice", a
// ValueError thrown by a validate() -> its reason. Checks across keys (speed or speed_log,
// overlap < sample_size, ...) follow on the stored values.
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

#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"

namespace peptflow::config {
namespace {

namespace fs = std::filesystem;
namespace po = boost::program_options;

/// A value that is not what its key needs (thrown by the converters below).
struct BadValue {
  std::string what;
};

/// The same inside Boost's parsing: po::store names the option (get_option_name()).
class ValueError : public po::error_with_option_name {
 public:
  explicit ValueError(const std::string& reason)
      : po::error_with_option_name("invalid value"), reason_(reason) {}
  const std::string& reason() const noexcept { return reason_; }

 private:
  std::string reason_;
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
    throw BadValue{"expected a number, got '" + excerpt(t) + "'"};
  return out;
}

std::int64_t parse_integer(const std::string& v) {
  const std::string t = trim(v);
  std::int64_t out = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
    throw BadValue{"expected a whole number, got '" + excerpt(t) + "'"};
  return out;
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

// ---- Typed values: each has parse(text) and gets a validate() for Boost (found by ADL).

/// Any finite number.
struct Number {
  double v = 0.0;
  static Number parse(const std::string& s) { return {parse_number(s)}; }
};
/// A number > 0.
struct Positive {
  double v = 0.0;
  static Positive parse(const std::string& s) {
    const double x = parse_number(s);
    if (!(x > 0.0)) throw BadValue{"must be > 0, got '" + trim(s) + "'"};
    return {x};
  }
};
/// A number >= 0.
struct NonNegative {
  double v = 0.0;
  static NonNegative parse(const std::string& s) {
    const double x = parse_number(s);
    if (x < 0.0) throw BadValue{"must be >= 0, got '" + trim(s) + "'"};
    return {x};
  }
};
/// A number in (0, 1].
struct UnitFraction {
  double v = 0.0;
  static UnitFraction parse(const std::string& s) {
    const double x = Positive::parse(s).v;
    if (x > 1.0) throw BadValue{"must be in (0, 1], got '" + trim(s) + "'"};
    return {x};
  }
};
/// A number in [0, 1].
struct Fraction {
  double v = 0.0;
  static Fraction parse(const std::string& s) {
    const double x = NonNegative::parse(s).v;
    if (x > 1.0) throw BadValue{"must be in [0, 1], got '" + trim(s) + "'"};
    return {x};
  }
};
/// A whole number >= Min (written as a number: "10", "1e3").
template <std::size_t Min>
struct Count {
  std::size_t v = 0;
  static Count parse(const std::string& s) {
    const double x = parse_number(s);
    if (x != std::floor(x) || x < static_cast<double>(Min) || x > 1e9)
      throw BadValue{"expected a whole number >= " + std::to_string(Min) + ", got '" + trim(s) +
                     "'"};
    return {static_cast<std::size_t>(x)};
  }
};
/// A whole number >= 0 (64 bits: time steps, seeds).
struct Index {
  std::int64_t v = 0;
  static Index parse(const std::string& s) {
    const std::int64_t x = parse_integer(s);
    if (x < 0) throw BadValue{"must be >= 0, got '" + trim(s) + "'"};
    return {x};
  }
};
/// x,y,z.
struct Vec3 {
  Eigen::Vector3d v;
  static Vec3 parse(const std::string& s) {
    const auto parts = split_commas(s);
    if (parts.size() != 3)
      throw BadValue{"expected 3 comma-separated numbers (x,y,z), got '" + trim(s) + "'"};
    Vec3 out;
    for (int k = 0; k < 3; ++k) out.v[k] = parse_number(parts[static_cast<std::size_t>(k)]);
    return out;
  }
};
/// min,max with 0 <= min <= max.
struct Range {
  double lo = 0.0, hi = 0.0;
  static Range parse(const std::string& s) {
    const auto parts = split_commas(s);
    if (parts.size() != 2) throw BadValue{"expected min,max, got '" + trim(s) + "'"};
    Range r{parse_number(parts[0]), parse_number(parts[1])};
    if (r.lo < 0.0 || r.hi < r.lo)
      throw BadValue{"expected 0 <= min <= max, got '" + trim(s) + "'"};
    return r;
  }
};
/// A comma list of whole numbers >= 1 (LIGGGHTS atom types and ids start at 1).
struct IdList {
  std::vector<std::int64_t> v;
  static IdList parse(const std::string& s) {
    IdList out;
    for (const auto& part : split_commas(s)) {
      const std::int64_t x = parse_integer(part);
      if (x < 1) throw BadValue{"expected whole numbers >= 1, got '" + trim(s) + "'"};
      if (std::find(out.v.begin(), out.v.end(), x) != out.v.end())
        throw BadValue{"'" + part + "' listed twice in '" + trim(s) + "'"};
      out.v.push_back(x);
    }
    return out;
  }
};
/// true/false (also yes/no, on/off, 1/0).
struct Flag {
  bool v = false;
  static Flag parse(const std::string& s) {
    const std::string t = trim(s);
    if (t == "true" || t == "yes" || t == "on" || t == "1") return {true};
    if (t == "false" || t == "no" || t == "off" || t == "0") return {false};
    throw BadValue{"expected true or false, got '" + t + "'"};
  }
};
/// Free text (trimmed); names, paths, choices checked after parsing.
struct Text {
  std::string v;
  static Text parse(const std::string& s) { return {trim(s)}; }
};
/// A comma list of file names (none empty).
struct PathList {
  std::vector<std::string> v;
  static PathList parse(const std::string& s) {
    PathList out;
    for (const auto& part : split_commas(s)) {
      if (part.empty()) throw BadValue{"empty file name in '" + trim(s) + "'"};
      out.v.push_back(part);
    }
    return out;
  }
};

/// Boost's hook for the types above: converts the single string of a key or throws
/// ValueError (or multiple_occurrences for a repeated key).
template <class T>
requires requires(const std::string& s) { T::parse(s); }
void validate(boost::any& out, const std::vector<std::string>& values, T*, int) {
  po::validators::check_first_occurrence(out);
  const std::string& s = po::validators::get_single_string(values);
  try {
    out = boost::any(T::parse(s));
  } catch (const BadValue& b) {
    throw ValueError(b.what);
  }
}

// ---- Sections.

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
        throw InputError::at_line(file, line_no, "bad section header '" + excerpt(line) + "'");
      sections.push_back(Section{trim(line.substr(1, line.size() - 2)), line_no, {}});
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos)
      throw InputError::at_line(file, line_no,
                                "expected 'key = value', got '" + excerpt(line) + "'");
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

/// Line of `key` in section `s` (its `nth` occurrence, 0-based), or the section's line.
std::size_t line_of(const Section& s, const std::string& key, std::size_t nth = 0) {
  for (const Entry& e : s.entries)
    if (e.key == key && nth-- == 0) return e.line;
  return s.line;
}

/// The keys of one section, typed, and the values Boost stored for them.
class SectionReader {
 public:
  SectionReader(const Section& section, const std::string& file)
      : section_(section), file_(file), desc_("[" + section.name + "]") {}

  /// Declares `key` with value type T.
  template <class T>
  SectionReader& key(const std::string& key) {
    desc_.add_options()((section_.name + "." + key).c_str(), po::value<T>(), "");
    keys_.push_back(key);
    return *this;
  }

  /// Parses the section with Boost and translates its errors (file, line, key).
  void parse() {
    std::ostringstream text;
    text << "[" << section_.name << "]\n";
    for (const Entry& e : section_.entries) text << e.key << " = " << e.value << "\n";
    std::istringstream in(text.str());
    try {
      po::store(po::parse_config_file(in, desc_, /*allow_unregistered=*/false), vm_);
    } catch (const po::unknown_option& e) {
      const std::string full = e.get_option_name();
      std::string known;
      std::vector<std::string> sorted = keys_;
      std::sort(sorted.begin(), sorted.end());
      for (const auto& k : sorted) known += (known.empty() ? "" : ", ") + k;
      throw InputError::at_line(
          file_, line_of(section_, short_name(full)),
          "unknown key '" + full + "' (known in [" + section_.name + "]: " + known + ")");
    } catch (const po::multiple_occurrences& e) {
      const std::string full = e.get_option_name();
      throw InputError::at_line(file_, line_of(section_, short_name(full), 1),
                                "key '" + full + "' given twice");
    } catch (const ValueError& e) {
      const std::string full = e.get_option_name();
      throw InputError::at_line(file_, line_of(section_, short_name(full)),
                                "key '" + full + "': " + e.reason());
    } catch (const po::error& e) {
      throw InputError::at_line(file_, section_.line,
                                std::string("[") + section_.name + "]: " + e.what());
    }
  }

  bool has(const std::string& key) const { return vm_.count(section_.name + "." + key) > 0; }

  /// The stored value of `key`, if given.
  template <class T>
  std::optional<T> get(const std::string& key) const {
    const auto it = vm_.find(section_.name + "." + key);
    if (it == vm_.end()) return std::nullopt;
    return it->second.as<T>();
  }

  /// Applies `set` to the value of `key` if given; a BadValue or OptionError it throws
  /// becomes an InputError at the key's line.
  template <class T>
  void with(const std::string& key, const std::function<void(const T&)>& set) const {
    const auto v = get<T>(key);
    if (!v) return;
    try {
      set(*v);
    } catch (const BadValue& b) {
      fail(key, b.what);
    } catch (const OptionError& o) {
      fail(key, o.what());
    }
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError::at_line(file_, line_of(section_, key),
                              "key '" + section_.name + "." + key + "': " + what);
  }
  std::size_t line(const std::string& key) const { return line_of(section_, key); }

 private:
  std::string short_name(const std::string& full) const {
    const std::string prefix = section_.name + ".";
    return full.rfind(prefix, 0) == 0 ? full.substr(prefix.size()) : full;
  }
  const Section& section_;
  const std::string& file_;
  po::options_description desc_;
  std::vector<std::string> keys_;
  po::variables_map vm_;
};

/// A section whose keys are the entries of an options table: each value is set through
/// the table (strict syntax, the entry's check), then the options are validated; every
/// error is an InputError at the key's line naming 'section.key'.
template <class T>
void apply_table(const Section& s, const std::string& file, const options::Table<T>& table, T& o) {
  std::set<std::string> seen;
  auto fail = [&](std::size_t line, const std::string& key, const std::string& what) {
    throw InputError::at_line(file, line, "key '" + s.name + "." + key + "': " + what);
  };
  for (const Entry& e : s.entries) {
    const auto* entry = table.find(e.key);
    if (!entry) {
      std::string known;
      for (const auto& n : table.names()) {
        if (!known.empty()) known += ", ";
        known += n;
      }
      throw InputError::at_line(
          file, e.line,
          "unknown key '" + s.name + "." + e.key + "' (known in [" + s.name + "]: " + known + ")");
    }
    if (!seen.insert(entry->name).second) fail(e.line, e.key, "given twice");
    try {
      entry->set(o, e.value);
    } catch (const OptionError& x) {
      fail(e.line, e.key, x.reason());
    }
  }
  try {
    o.validate();
  } catch (const OptionError& x) {
    std::size_t line = s.line;
    for (const Entry& e : s.entries)
      if (const auto* entry = table.find(e.key); entry && entry->name == x.option()) line = e.line;
    fail(line, x.option(), x.reason());
  }
}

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

ExperimentConfig parse_experiment(const std::string& text, const std::filesystem::path& path) {
  const std::string file = path.string();
  const fs::path base = path.has_parent_path() ? path.parent_path() : fs::path(".");
  ExperimentConfig cfg;
  cfg.source = path;
  const std::vector<Section> sections = split_sections(text, file);

  bool have_mill = false, have_charge = false, have_measurement = false;
  bool have_centre = false, have_diameter = false, have_length = false, have_speed = false;
  std::size_t mill_line = 0;
  std::set<std::string> once;
  for (const Section& s : sections) {
    if (s.name != "class" && !once.insert(s.name).second)
      throw InputError::at_line(file, s.line, "section [" + s.name + "] given twice");
    SectionReader r(s, file);
    if (s.name == "mill") {
      have_mill = true;
      mill_line = s.line;
      r.key<Vec3>("centre").key<Vec3>("axis").key<Vec3>("up").key<Positive>("diameter");
      r.key<Positive>("length").key<Positive>("speed").key<Text>("speed_log").key<Text>("rotation");
      r.parse();
      have_centre = r.has("centre");
      have_diameter = r.has("diameter");
      have_length = r.has("length");
      have_speed = r.has("speed") || r.has("speed_log");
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
    } else if (s.name == "charge") {
      have_charge = true;
      r.key<Positive>("bulk_density").parse();
      r.with<Positive>("bulk_density", [&](const Positive& v) { cfg.bulk_density_kg_m3 = v.v; });
    } else if (s.name == "class") {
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
    } else if (s.name == "measurement") {
      have_measurement = true;
      auto& m = cfg.measurement;
      r.key<Text>("torque_log").key<NonNegative>("empty_torque").key<Text>("empty_torque_log");
      r.key<NonNegative>("empty_torque_stderr").key<Count<1>>("revolutions_per_block");
      r.key<Text>("torque_column").key<Positive>("dem_dt_s").key<Index>("dem_step_origin");
      r.parse();
      r.with<Text>("torque_log", [&](const Text& v) { m.torque_log = resolve(base, v.v); });
      r.with<NonNegative>("empty_torque", [&](const NonNegative& v) { m.empty_torque_nm = v.v; });
      r.with<Text>("empty_torque_log",
                   [&](const Text& v) { m.empty_torque_log = resolve(base, v.v); });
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
    } else if (s.name == "grid") {
      auto& g = cfg.grid;
      r.key<Text>("kind").key<Count<1>>("nr").key<Count<4>>("ntheta").key<Count<1>>("nx");
      r.key<Count<1>>("ny")
          .key<Positive>("max_gap_ms")
          .key<Text>("weighting")
          .key<Count<0>>("threads");
      r.parse();
      r.with<Text>("kind",
                   [&](const Text& v) { g.kind = grid::grid_kind_from_string(v.v, "grid.kind"); });
      r.with<Count<1>>("nr", [&](const Count<1>& v) { g.nr = v.v; });
      r.with<Count<4>>("ntheta", [&](const Count<4>& v) { g.ntheta = v.v; });
      r.with<Count<1>>("nx", [&](const Count<1>& v) { g.nx = v.v; });
      r.with<Count<1>>("ny", [&](const Count<1>& v) { g.ny = v.v; });
      r.with<Positive>("max_gap_ms", [&](const Positive& v) { g.max_gap_ms = v.v; });
      r.with<Text>("weighting", [&](const Text& v) {
        g.weighting = grid::tracer_weighting_from_string(v.v, "grid.weighting");
      });
      r.with<Count<0>>("threads", [&](const Count<0>& v) { g.threads = v.v; });
    } else if (s.name == "blocks") {
      r.key<Count<1>>("count").key<Positive>("block_s").parse();
      r.with<Count<1>>("count", [&](const Count<1>& v) { cfg.blocks.count = v.v; });
      r.with<Positive>("block_s", [&](const Positive& v) { cfg.blocks.block_ms = 1000.0 * v.v; });
    } else if (s.name == "power") {
      r.key<Positive>("g")
          .key<UnitFraction>("en_masse_tolerance")
          .key<NonNegative>("rising_min_vy");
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
    } else if (s.name == "reconstruct") {
      apply_table(s, file, reconstruct::reconstruct_option_table(), cfg.reconstruct);
    } else if (s.name == "track") {
      auto& t = cfg.track;
      r.key<Count<0>>("tracers").key<Positive>("max_error_mm").key<Positive>("max_gap_ms");
      r.key<Positive>("max_speed").key<Count<3>>("velocity_window");
      r.key<Positive>("velocity_window_ms");
      r.parse();
      r.with<Count<0>>("tracers", [&](const Count<0>& v) {
        if (v.v > 1000)  // track::LinkOptions::kMaxExpectedTracers (config does not use track)
          throw BadValue{"more than 1000 tracers: more than PEPT resolves (a typo?)"};
        t.expected_tracers = static_cast<int>(v.v);
      });
      r.with<Positive>("max_error_mm", [&](const Positive& v) { t.max_error_mm = v.v; });
      r.with<Positive>("max_gap_ms", [&](const Positive& v) { t.max_gap_ms = v.v; });
      r.with<Positive>("max_speed", [&](const Positive& v) { t.max_speed_m_s = v.v; });
      r.with<Count<3>>("velocity_window", [&](const Count<3>& v) {
        if (v.v > 1001)
          throw BadValue{"more than 1001 points: a fit that wide flattens the velocities"};
        if (v.v % 2 == 0) throw BadValue{"must be odd (a window centred on each location)"};
        t.velocity_window = static_cast<int>(v.v);
      });
      r.with<Positive>("velocity_window_ms", [&](const Positive& v) {
        if (t.velocity_window)
          throw BadValue{"give velocity_window or velocity_window_ms, not both"};
        if (v.v > 10000.0)
          throw BadValue{"more than 10 s: a fit that long flattens the velocities"};
        t.velocity_window_ms = v.v;
      });
    } else if (s.name == "time") {
      r.key<Number>("begin").key<Number>("end").parse();
      r.with<Number>("begin", [&](const Number& v) { cfg.t_begin_s = v.v; });
      r.with<Number>("end", [&](const Number& v) { cfg.t_end_s = v.v; });
      if (cfg.t_begin_s && cfg.t_end_s && !(*cfg.t_end_s > *cfg.t_begin_s))
        r.fail("end", "must be > time.begin");
    } else if (s.name == "virtual_pept") {
      auto& vp = cfg.virtual_pept;
      auto& cam = vp.camera;
      r.key<Vec3>("offset_mm").key<Positive>("separation_mm").key<Positive>("face_width_mm");
      r.key<Positive>("face_height_mm")
          .key<NonNegative>("blur_fwhm_mm")
          .key<Positive>("lor_rate_per_s");
      r.key<Fraction>("scatter_fraction").key<Fraction>("random_fraction");
      r.key<NonNegative>("positron_range_mm").key<Index>("seed");
      r.parse();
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
    } else {
      throw InputError::at_line(file, s.line,
                                "unknown section [" + s.name +
                                    "] (known: mill, charge, class, measurement, grid, blocks, "
                                    "power, reconstruct, track, time, virtual_pept)");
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
      throw InputError::at_line(
          file, c.line,
          "key 'class.diameter': bead larger than the mill in class '" + c.name + "'");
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
  check_grid_memory(cfg, file);
  return cfg;
}

}  // namespace peptflow::config
