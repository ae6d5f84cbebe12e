#include "peptflow/grid/partial.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <string_view>

#include "peptflow/core/error.hpp"

namespace peptflow::grid {
namespace {

constexpr std::string_view kMagic = "peptflow-partial 1";
constexpr std::size_t kCellValues = 18;  // 16 weighted sums + samples + passes

std::string quote(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(c);
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += fmt::format("\\u{:04x}", static_cast<int>(c));
    } else {
      out.push_back(c);
    }
  }
  return out + "\"";
}

void append_grid(std::string& out, const char* key, const ClassGrid& g) {
  out += fmt::format("{} {} {} {} {}\n", key, g.total_weight(), g.outside_weight(),
                     g.observed_time_s(), g.has_velocity() ? 1 : 0);
  for (const CellSums& c : g.sums())
    out += fmt::format("{} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {} {}\n", c.w, c.x, c.y,
                       c.vx, c.vy, c.vz, c.vt, c.vr, c.speed, c.omega, c.vx2, c.vy2, c.vt2, c.vr2,
                       c.speed2, c.omega2, c.samples, c.passes);
}

/// Reads the text line by line, splitting each into whitespace-separated fields.
class Lines {
 public:
  Lines(const std::string& text, const std::string& source) : text_(text), source_(source) {}

  /// The next line's fields; the first must be `key` (an error otherwise).
  std::vector<std::string_view> next(std::string_view key, std::size_t fields) {
    if (pos_ >= text_.size()) fail(fmt::format("ends before the '{}' record", key));
    const std::size_t end = std::min(text_.find('\n', pos_), text_.size());
    std::string_view line(text_.data() + pos_, end - pos_);
    pos_ = end + 1;
    ++line_;
    std::vector<std::string_view> out;
    for (std::size_t i = 0; i < line.size();) {
      while (i < line.size() && line[i] == ' ') ++i;
      if (i == line.size()) break;
      std::size_t j = i;
      if (line[i] == '"') {  // a quoted string: up to the closing quote
        for (++j; j < line.size() && line[j] != '"'; ++j)
          if (line[j] == '\\') ++j;
        if (j >= line.size()) fail("unterminated string");
        ++j;
      } else {
        while (j < line.size() && line[j] != ' ') ++j;
      }
      out.push_back(line.substr(i, j - i));
      i = j;
    }
    if (!key.empty() && (out.empty() || out[0] != key))
      fail(fmt::format("expected a '{}' record", key));
    if (fields && out.size() != fields)
      fail(fmt::format("'{}' needs {} values, got {}", key, fields - 1, out.size() - 1));
    return out;
  }

  double number(std::string_view s) {
    double v = 0.0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || !std::isfinite(v))
      fail(fmt::format("'{}' is not a finite number", s.substr(0, 40)));
    return v;
  }

  std::uint64_t count(std::string_view s, std::uint64_t max = UINT64_MAX) {
    std::uint64_t v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc{} || r.ptr != s.data() + s.size() || v > max)
      fail(fmt::format("'{}' is not a count (0..{})", s.substr(0, 40), max));
    return v;
  }

  std::string string(std::string_view s) {
    if (s.size() < 2 || s.front() != '"' || s.back() != '"') fail("expected a quoted string");
    std::string out;
    for (std::size_t i = 1; i + 1 < s.size(); ++i) {
      if (s[i] != '\\') {
        out.push_back(s[i]);
      } else if (s[i + 1] == 'u') {  // \u00XX: the control characters quote() escapes
        unsigned v = 0;
        const char* b = s.data() + i + 2;
        if (i + 6 >= s.size() || std::from_chars(b, b + 4, v, 16).ptr != b + 4 || v > 0x1f)
          fail("a bad \\u escape in a string");
        out.push_back(static_cast<char>(v));
        i += 5;
      } else {
        out.push_back(s[++i]);
      }
    }
    return out;
  }

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError::at_line(source_, line_, what);
  }
  std::uint64_t line() const { return line_; }

 private:
  const std::string& text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  std::uint64_t line_ = 0;
};

ClassGrid read_grid(Lines& in, const char* key, const GridOptions& options) {
  const auto t = in.next(key, 5);
  ClassGrid g(options);
  const double total = in.number(t[1]), outside = in.number(t[2]), observed = in.number(t[3]);
  const auto velocity = in.count(t[4], 1);
  if (total < 0.0 || outside < 0.0 || outside > total * (1.0 + 1e-12) || observed < 0.0)
    in.fail("the totals must be >= 0 and the outside weight at most the total");
  for (CellSums& c : g.sums()) {
    const auto v = in.next({}, kCellValues);
    double* d[] = {&c.w,     &c.x,     &c.y,   &c.vx,  &c.vy,  &c.vz,  &c.vt,     &c.vr,
                   &c.speed, &c.omega, &c.vx2, &c.vy2, &c.vt2, &c.vr2, &c.speed2, &c.omega2};
    for (std::size_t i = 0; i < 16; ++i) *d[i] = in.number(v[i]);
    if (c.w < 0.0) in.fail("a cell's weight must be >= 0");
    c.samples = in.count(v[16]);
    c.passes = in.count(v[17]);
  }
  g.add_totals(total, outside, observed, velocity == 1);
  return g;
}

GridOptions read_options(Lines& in) {
  const auto g = in.next("grid", 10);
  GridOptions o;
  o.kind = grid_kind_from_string(g[1], "grid kind");
  o.nr = in.count(g[2], 100000);
  o.ntheta = in.count(g[3], 100000);
  o.nx = in.count(g[4], 100000);
  o.ny = in.count(g[5], 100000);
  o.radius_mm = in.number(g[6]);
  o.length_mm = in.number(g[7]);
  o.max_gap_ms = in.number(g[8]);
  o.weighting = tracer_weighting_from_string(g[9], "grid weighting");
  try {
    o.validate();
  } catch (const Error& e) {
    in.fail(e.what());
  }
  const std::size_t cells = o.kind == GridKind::polar ? o.nr * o.ntheta : o.nx * o.ny;
  if (cells > 4'000'000) in.fail("more than 4,000,000 cells");
  return o;
}

bool same_layout(const GridOptions& a, const GridOptions& b) {
  return a.kind == b.kind && a.nr == b.nr && a.ntheta == b.ntheta && a.nx == b.nx && a.ny == b.ny &&
         a.radius_mm == b.radius_mm && a.length_mm == b.length_mm && a.max_gap_ms == b.max_gap_ms &&
         a.weighting == b.weighting;
}

}  // namespace

std::string partial_to_text(const Partial& p) {
  std::string out = std::string(kMagic) + "\n";
  out += fmt::format("provenance {}\n", p.provenance.size());
  for (const auto& s : p.provenance) out += quote(s) + "\n";
  out += fmt::format("classes {}\n", p.classes.size());
  for (const PartialClass& c : p.classes) {
    const BinnedClass& b = c.binned;
    const GridOptions& o = b.total.options();
    out += fmt::format("class {} {}\n", quote(c.name), c.mass_kg);
    out += fmt::format("grid {} {} {} {} {} {} {} {} {}\n", to_string(o.kind), o.nr, o.ntheta, o.nx,
                       o.ny, o.radius_mm, o.length_mm, o.max_gap_ms, to_string(o.weighting));
    out += fmt::format("span {} {} {} {} {} {} {}\n", b.t_begin_ms, b.t_end_ms, b.block_ms,
                       b.blocks.size(), b.tracers, b.samples_used, b.samples_ignored);
    append_grid(out, "total", b.total);
    for (const ClassGrid& g : b.blocks) append_grid(out, "block", g);
  }
  return out + "end\n";
}

Partial partial_from_text(const std::string& text, const std::string& source) {
  Lines in(text, source);
  if (text.compare(0, kMagic.size() + 1, std::string(kMagic) + "\n") != 0)
    throw InputError::in_file(source,
                              "not a peptflow partial result (no 'peptflow-partial 1' line)");
  in.next({}, 0);
  Partial p;
  const auto np = in.count(in.next("provenance", 2)[1], 10000);
  for (std::uint64_t i = 0; i < np; ++i) p.provenance.push_back(in.string(in.next({}, 1)[0]));
  const auto nc = in.count(in.next("classes", 2)[1], 1000);
  for (std::uint64_t k = 0; k < nc; ++k) {
    const auto c = in.next("class", 3);
    PartialClass pc;
    pc.name = in.string(c[1]);
    pc.mass_kg = in.number(c[2]);
    if (!(pc.mass_kg > 0.0)) in.fail("the class mass must be > 0");
    const GridOptions o = read_options(in);
    const auto s = in.next("span", 8);
    BinnedClass& b = pc.binned;
    b.t_begin_ms = in.number(s[1]);
    b.t_end_ms = in.number(s[2]);
    b.block_ms = in.number(s[3]);
    const auto nb = in.count(s[4], 100000);
    if (!(b.t_end_ms > b.t_begin_ms) || !(b.block_ms > 0.0) || nb == 0)
      in.fail("the time line needs t_end > t_begin, block_ms > 0 and at least one block");
    b.tracers = in.count(s[5]);
    b.samples_used = in.count(s[6]);
    b.samples_ignored = in.count(s[7]);
    b.total = read_grid(in, "total", o);
    for (std::uint64_t i = 0; i < nb; ++i) b.blocks.push_back(read_grid(in, "block", o));
    p.classes.push_back(std::move(pc));
  }
  in.next("end", 1);
  return p;
}

void merge_partials(Partial& a, const Partial& b, const std::string& what_b) {
  if (a.classes.size() != b.classes.size())
    throw Error(fmt::format("{}: {} classes, the others have {}", what_b, b.classes.size(),
                            a.classes.size()));
  for (std::size_t k = 0; k < a.classes.size(); ++k) {
    PartialClass& x = a.classes[k];
    const PartialClass& y = b.classes[k];
    const auto differs = [&](const std::string& what) {
      return Error(fmt::format("{}: class '{}' {} differs from the other partial results", what_b,
                               y.name, what));
    };
    if (x.name != y.name)
      throw Error(
          fmt::format("{}: class {} is '{}', the others' is '{}'", what_b, k + 1, y.name, x.name));
    if (x.mass_kg != y.mass_kg) throw differs("mass");
    if (!same_layout(x.binned.total.options(), y.binned.total.options()))
      throw differs("grid layout or weighting");
    if (x.binned.t_begin_ms != y.binned.t_begin_ms || x.binned.t_end_ms != y.binned.t_end_ms ||
        x.binned.block_ms != y.binned.block_ms || x.binned.blocks.size() != y.binned.blocks.size())
      throw differs("time line (give every experiment the same [time] begin and end)");
    x.binned.total.add(y.binned.total);
    for (std::size_t i = 0; i < x.binned.blocks.size(); ++i)
      x.binned.blocks[i].add(y.binned.blocks[i]);
    x.binned.tracers += y.binned.tracers;
    x.binned.samples_used += y.binned.samples_used;
    x.binned.samples_ignored += y.binned.samples_ignored;
  }
  a.provenance.insert(a.provenance.end(), b.provenance.begin(), b.provenance.end());
}

}  // namespace peptflow::grid
