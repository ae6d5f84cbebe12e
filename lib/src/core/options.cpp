// Strict value syntax and the messages of option tables (core/options.hpp).
#include "peptflow/core/options.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "peptflow/core/error.hpp"

namespace peptflow::options {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

[[noreturn]] void bad(std::string_view option, std::string_view expected, std::string_view text) {
  throw OptionError(std::string(option), fmt::format("expected {}, got '{}'", expected, text));
}

/// 2^53: every count up to it is exact as a double, far above any sample size or thread count.
constexpr double kMaxCount = 9007199254740992.0;

}  // namespace

std::string_view to_string(Type type) noexcept {
  switch (type) {
    case Type::count:
      return "count";
    case Type::real:
      return "number";
    case Type::boolean:
      return "bool";
    case Type::choice:
      return "choice";
    case Type::real_list:
      return "list";
    case Type::text:
      return "text";
  }
  return "?";
}

double parse_real(std::string_view text, std::string_view option) {
  const std::string_view t = trim(text);
  double out = 0.0;
  // from_chars: no leading '+', no hex without "0x" handling, no locale; whole text only.
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size()) bad(option, "a number", t);
  if (!std::isfinite(out)) bad(option, "a finite number", t);
  return out;
}

std::size_t parse_count(std::string_view text, std::string_view option) {
  const std::string_view t = trim(text);
  std::size_t out = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (!t.empty() && ec == std::errc() && ptr == t.data() + t.size()) return out;
  // A whole number written as a real ("1e3", "200.0"), as experiment files allow.
  double x = 0.0;
  const auto [p2, e2] = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || e2 != std::errc() || p2 != t.data() + t.size() || !std::isfinite(x) ||
      x != std::floor(x) || x < 0.0 || x > kMaxCount)
    bad(option, "a whole number >= 0", t);
  return static_cast<std::size_t>(x);
}

bool parse_bool(std::string_view text, std::string_view option) {
  const std::string_view t = trim(text);
  if (t == "true" || t == "yes" || t == "on" || t == "1") return true;
  if (t == "false" || t == "no" || t == "off" || t == "0") return false;
  bad(option, "true or false", t);
}

std::vector<double> parse_real_list(std::string_view text, std::string_view option) {
  const std::string_view t = trim(text);
  std::vector<double> out;
  if (t.empty() || t == "none") return out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = t.find(',', start);
    const std::string_view part =
        t.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start);
    if (trim(part).empty()) bad(option, "comma-separated numbers", t);
    out.push_back(parse_real(part, option));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

std::string format_real(double v) { return fmt::format("{}", v); }

std::string format_real_list(const std::vector<double>& v) {
  std::string s;
  for (double x : v) {
    if (!s.empty()) s += ',';
    s += format_real(x);
  }
  return s;
}

bool Bounds::contains(double v) const noexcept {
  if (lo_open ? !(v > lo) : !(v >= lo)) return false;
  if (hi_open ? !(v < hi) : !(v <= hi)) return false;
  return true;
}

std::string Bounds::describe() const {
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi)
    return fmt::format("must be in {}{}, {}{}", lo_open ? '(' : '[', format_real(lo),
                       format_real(hi), hi_open ? ')' : ']');
  if (has_lo) return fmt::format("must be {} {}", lo_open ? ">" : ">=", format_real(lo));
  if (has_hi) return fmt::format("must be {} {}", hi_open ? "<" : "<=", format_real(hi));
  return "";
}

void check_bounds(double v, const Bounds& b, std::string_view option, std::string_view text) {
  if (!b.contains(v))
    throw OptionError(std::string(option), fmt::format("{}, got '{}'", b.describe(), trim(text)));
}

void throw_unknown(std::string_view option, const std::vector<std::string>& known) {
  std::string list;
  for (const auto& k : known) {
    if (!list.empty()) list += ", ";
    list += k;
  }
  throw OptionError(std::string(option), fmt::format("unknown option (known: {})", list));
}

}  // namespace peptflow::options
