// peptflow/core/options.hpp - one table per options struct.
//
// Each stage's options struct has one table of entries (name, type, default, unit, help,
// check). Everything that names an option comes from it: the CLI flags (`--name` with
// dashes), the keys of the experiment file (`name`), the Python keywords and C API fields
// (`name`), the validation messages (OptionError names the entry) and the provenance string
// ("name=value ..." for every entry). Adding an option is adding one entry.
//
// Values are parsed strictly: the whole text (blanks around it allowed) must be the value.
// "12abc", "", "0x10", "-1" for a count, NaN or Inf for a number are refused with a reason;
// a range check follows the parse, so "must be in (0, 1], got '2'" names the option.
//
// Thread safety: a Table is immutable once built; its functions are reentrant.
#pragma once

#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

namespace peptflow::options {

/// What an option's value is.
enum class Type {
  count,      ///< a whole number >= 0 ("200"; also "1e3", a whole number written as a real)
  real,       ///< a finite number
  boolean,    ///< true/false (also yes/no, on/off, 1/0)
  choice,     ///< one of a list of names
  real_list,  ///< comma-separated finite numbers ("" or "none": empty)
  text,       ///< free text with its own syntax (described in the help)
};
/// "count", "number", "bool", "choice", "list", "text".
std::string_view to_string(Type type) noexcept;

/// Strict parsers; each throws OptionError(option, reason) for text that is not a value.
double parse_real(std::string_view text, std::string_view option);
std::size_t parse_count(std::string_view text, std::string_view option);
bool parse_bool(std::string_view text, std::string_view option);
std::vector<double> parse_real_list(std::string_view text, std::string_view option);
/// The shortest text that parses back to exactly `v` ("0.5", "1e-06", "200").
std::string format_real(double v);
/// "a,b,c" of format_real.
std::string format_real_list(const std::vector<double>& v);

/// An interval check for a number: lo and hi, each open or closed (infinite = no bound).
struct Bounds {
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;

  bool contains(double v) const noexcept;
  /// "must be > 0", "must be >= 2", "must be in (0, 1]", "" (no bound).
  std::string describe() const;
};
inline Bounds any_value() { return {}; }
inline Bounds positive() { return {0.0, std::numeric_limits<double>::infinity(), true, false}; }
inline Bounds at_least(double lo) { return {lo, std::numeric_limits<double>::infinity()}; }
inline Bounds between(double lo, double hi, bool lo_open = false, bool hi_open = false) {
  return {lo, hi, lo_open, hi_open};
}

/// Throws OptionError(option, "<bounds>, got 'TEXT'") unless `b` contains `v`.
void check_bounds(double v, const Bounds& b, std::string_view option, std::string_view text);

/// One option of options struct T.
template <class T>
struct Entry {
  std::string name;  ///< snake_case: key, keyword, provenance; the flag is --name-with-dashes
  Type type = Type::real;
  /// The CLI flag without "--" when it is not the dashed name (a flag older than the
  /// table: --time-window for time_window_ms).
  std::string cli;
  std::string unit;                          ///< "ms", "mm", ... ("" for none)
  std::string help;                          ///< one line; the CLI adds the unit
  std::vector<std::string> choices;          ///< Type::choice: the accepted names
  std::vector<std::string> aliases;          ///< older spellings still accepted (keywords, keys)
  std::function<std::string(const T&)> get;  ///< the value as text
  std::function<void(T&, std::string_view value)> set;  ///< parses, checks, stores
  /// How the work is done (threads, chunk size), not what it computes: the results are the
  /// same for every value, so the provenance string leaves it out (outputs stay
  /// byte-identical for every setting).
  bool execution_only = false;
  /// Type::boolean: the CLI flag takes no value and sets true (`--weight-by-error`); keys and
  /// keywords still take true/false.
  bool cli_switch = false;

  /// "--name-with-dashes".
  std::string flag() const {
    if (!cli.empty()) return "--" + cli;
    std::string f = "--" + name;
    for (char& c : f)
      if (c == '_') c = '-';
    return f;
  }
  /// True if `key` is the name, an alias or the flag's spelling without "--".
  bool matches(std::string_view key) const {
    if (key == name || key == flag().substr(2) || key == flag()) return true;
    for (const auto& a : aliases)
      if (key == a) return true;
    return false;
  }
};

/// Throws OptionError(option, "unknown option ... (known: ...)").
/// An entry with its descriptive fields set (get and set are filled in by the builders).
template <class T>
Entry<T> make_entry(std::string name, Type type, std::string unit, std::string help) {
  Entry<T> e;
  e.name = std::move(name);
  e.type = type;
  e.unit = std::move(unit);
  e.help = std::move(help);
  return e;
}

[[noreturn]] void throw_unknown(std::string_view option, const std::vector<std::string>& known);

/// The table of options struct T: its entries, in the order help and provenance list them.
template <class T>
class Table {
 public:
  explicit Table(std::vector<Entry<T>> entries) : entries_(std::move(entries)) {}

  const std::vector<Entry<T>>& entries() const noexcept { return entries_; }

  /// The entry named `key` (name, alias or dashed spelling), or nullptr.
  const Entry<T>* find(std::string_view key) const {
    for (const auto& e : entries_)
      if (e.matches(key)) return &e;
    return nullptr;
  }

  /// Parses `value` into option `key` of `o`. Throws OptionError naming the entry (its
  /// `name`) for an unknown key or a bad value.
  void set(T& o, std::string_view key, std::string_view value) const {
    const Entry<T>* e = find(key);
    if (!e) throw_unknown(key, names());
    e->set(o, value);
  }

  /// Every entry's name, in table order.
  std::vector<std::string> names() const {
    std::vector<std::string> n;
    for (const auto& e : entries_) n.push_back(e.name);
    return n;
  }

  /// "name=value name=value ..." over every entry that is not execution_only: the provenance
  /// string.
  std::string provenance(const T& o) const {
    std::string s;
    for (const auto& e : entries_) {
      if (e.execution_only) continue;
      if (!s.empty()) s += ' ';
      s += e.name;
      s += '=';
      s += e.get(o);
    }
    return s;
  }

 private:
  std::vector<Entry<T>> entries_;
};

// ---- Entry builders. `access` is a generic lambda reaching the field (which may sit in a
// nested struct) from a T& or a const T&: [](auto& o) -> auto& { return o.field; }.

/// A whole-number option, checked against `bounds`.
template <class T, class Access>
Entry<T> count(std::string name, std::string unit, std::string help, Access access,
               Bounds bounds = at_least(0)) {
  Entry<T> e = make_entry<T>(std::move(name), Type::count, std::move(unit), std::move(help));
  e.get = [access](const T& o) { return std::to_string(access(o)); };
  e.set = [access, bounds, n = e.name](T& o, std::string_view v) {
    const std::size_t x = parse_count(v, n);
    check_bounds(static_cast<double>(x), bounds, n, v);
    access(o) = static_cast<std::remove_cvref_t<decltype(access(o))>>(x);
  };
  return e;
}

/// A real-number option, finite, checked against `bounds`.
template <class T, class Access>
Entry<T> real(std::string name, std::string unit, std::string help, Access access,
              Bounds bounds = any_value()) {
  Entry<T> e = make_entry<T>(std::move(name), Type::real, std::move(unit), std::move(help));
  e.get = [access](const T& o) { return format_real(access(o)); };
  e.set = [access, bounds, n = e.name](T& o, std::string_view v) {
    const double x = parse_real(v, n);
    check_bounds(x, bounds, n, v);
    access(o) = x;
  };
  return e;
}

/// A true/false option.
template <class T, class Access>
Entry<T> boolean(std::string name, std::string help, Access access) {
  Entry<T> e = make_entry<T>(std::move(name), Type::boolean, "", std::move(help));
  e.get = [access](const T& o) { return std::string(access(o) ? "true" : "false"); };
  e.set = [access, n = e.name](T& o, std::string_view v) { access(o) = parse_bool(v, n); };
  return e;
}

/// An enum option: `to_name(value)` and `from_name(text, option)` (which throws
/// OptionError for an unknown name) are the enum's string pair.
template <class T, class Access, class ToName, class FromName>
Entry<T> choice(std::string name, std::string help, std::vector<std::string> choices, Access access,
                ToName to_name, FromName from_name) {
  Entry<T> e = make_entry<T>(std::move(name), Type::choice, "", std::move(help));
  e.choices = std::move(choices);
  e.get = [access, to_name](const T& o) { return std::string(to_name(access(o))); };
  e.set = [access, from_name, n = e.name](T& o, std::string_view v) {
    access(o) = from_name(v, n);
  };
  return e;
}

/// A list of finite numbers, each checked against `bounds`.
template <class T, class Access>
Entry<T> real_list(std::string name, std::string unit, std::string help, Access access,
                   Bounds bounds = any_value()) {
  Entry<T> e = make_entry<T>(std::move(name), Type::real_list, std::move(unit), std::move(help));
  e.get = [access](const T& o) { return format_real_list(access(o)); };
  e.set = [access, bounds, n = e.name](T& o, std::string_view v) {
    std::vector<double> x = parse_real_list(v, n);
    for (double d : x) check_bounds(d, bounds, n, v);
    access(o) = std::move(x);
  };
  return e;
}

/// An option with its own syntax: `get(const T&) -> std::string` and
/// `set(T&, std::string_view text, const std::string& option)` (throws OptionError).
template <class T, class Get, class Set>
Entry<T> text(std::string name, std::string unit, std::string help, Get get, Set set) {
  Entry<T> e = make_entry<T>(std::move(name), Type::text, std::move(unit), std::move(help));
  e.get = get;
  e.set = [set, n = e.name](T& o, std::string_view v) { set(o, v, n); };
  return e;
}

/// Returns `e` with its CLI flag spelled `flag` (without "--"), for flags older than the table.
template <class T>
Entry<T> with_flag(Entry<T> e, std::string flag) {
  e.cli = std::move(flag);
  return e;
}

/// Returns the boolean entry `e` as a CLI switch (a flag without a value that sets true).
template <class T>
Entry<T> as_switch(Entry<T> e) {
  e.cli_switch = true;
  return e;
}

/// Returns `e` with `aliases` added (older spellings of the name).
template <class T>
Entry<T> with_aliases(Entry<T> e, std::vector<std::string> aliases) {
  e.aliases = std::move(aliases);
  return e;
}

}  // namespace peptflow::options
