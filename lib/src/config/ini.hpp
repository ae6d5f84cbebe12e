// config/ini.hpp - the INI engine of experiment files on Boost.ProgramOptions, with line
// numbers in every message (private to lib/src/config).
//
// Boost's config-file parser knows neither line numbers nor repeated sections, so the file
// is first split into sections here (comments stripped, each `key = value` line
// remembered with its line). Each section is then handed to po::parse_config_file as its
// own small stream, against an options_description of that section whose values are typed
// (Positive, Vec3, Count<min>, ...: each type's validate() below converts and checks the
// text). Boost's errors are translated into InputError "FILE:line N: key 'section.key':
// WHAT": unknown_option -> "unknown key", multiple_occurrences -> "given twice", a
// ValueError thrown by a validate() -> its reason. A section whose keys are an options
// table's entries goes through apply_table instead.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <boost/program_options.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/core/options.hpp"

namespace peptflow::config::ini {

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

std::string trim(std::string_view s);
/// A finite number (BadValue otherwise).
double parse_number(const std::string& v);
/// A whole number (BadValue otherwise).
std::int64_t parse_integer(const std::string& v);
/// The comma-separated parts, trimmed.
std::vector<std::string> split_commas(const std::string& v);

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

/// The sections of an INI text: comments stripped, each `key = value` with its line.
/// Throws InputError at the line of a bad header, a line without '=', an empty value.
std::vector<Section> split_sections(const std::string& text, const std::string& file);

/// Line of `key` in section `s` (its `nth` occurrence, 0-based), or the section's line.
std::size_t line_of(const Section& s, const std::string& key, std::size_t nth = 0);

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
  void parse();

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
/// the table (strict syntax, the entry's check), then (if `validate`) the options are
/// validated; every error is an InputError at the key's line naming 'section.key' as the
/// file spells it.
template <class T>
void apply_table(const Section& s, const std::string& file, const options::Table<T>& table, T& o,
                 bool validate = true) {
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
  if (!validate) return;
  try {
    o.validate();
  } catch (const OptionError& x) {
    std::size_t line = s.line;
    std::string key = x.option();
    for (const Entry& e : s.entries)
      if (const auto* entry = table.find(e.key); entry && entry->name == x.option()) {
        line = e.line;
        key = e.key;
      }
    fail(line, key, x.reason());
  }
}

}  // namespace peptflow::config::ini
