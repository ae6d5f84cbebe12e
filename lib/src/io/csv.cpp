// CSV/TSV tables of LoRs or locations with a header row naming the columns.
//
// Delimiter: taken from the header line (comma, else semicolon, else blanks/tabs). A header
// may start with '#' (numpy/pept savetxt style). Columns come in any order; core columns
// are found by name and any others are carried along as extra columns.
#include <fmt/format.h>

#include <array>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <limits>
#include <map>

#include "peptflow/core/atomic_file.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/core/tof.hpp"
#include "peptflow/io/text.hpp"
#include "text_source.hpp"

namespace peptflow::io {

namespace {

using detail::TextSource;

constexpr std::size_t kMaxColumns = 256;
/// Most distinct values of a `tracer` column (PEPT follows a handful of tracers at once).
constexpr std::size_t kMaxTracers = 100000;

struct CsvLayout {
  char delim = ',';
  std::vector<std::string> names;  // as in the file
  DataKind kind = DataKind::lors;
  std::uint64_t header_line = 0;
  /// Time-of-flight LoRs (pept's t1 ... t2): the file columns of t1 (named "t" here) and
  /// of t2 (named tof_dt here: the reader stores t2 - t1 there), else npos.
  std::size_t t_column = std::string::npos;
  std::size_t tof_column = std::string::npos;
};

std::string_view trim_name(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '"' || s.front() == '\''))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '"' || s.back() == '\'')) s.remove_suffix(1);
  return s;
}

bool has(const std::vector<std::string>& names, std::string_view n) {
  for (const auto& s : names)
    if (s == n) return true;
  return false;
}

/// pept's time-of-flight LoRs name the two ends' times t1 and t2 and have no `t`: t1
/// becomes `t` and t2 the column tof_dt, which the reader fills with t2 - t1.
void mark_time_of_flight(const TextSource& src, CsvLayout& layout) {
  if (has(layout.names, "t") || !has(layout.names, "t1") || !has(layout.names, "t2")) return;
  if (has(layout.names, std::string(kTofColumn)))
    throw InputError::at_line(src.path(), layout.header_line,
                              fmt::format("columns t1 and t2 (time of flight) and a column '{}' "
                                          "too: which time difference is meant?",
                                          kTofColumn));
  for (std::size_t k = 0; k < layout.names.size(); ++k) {
    if (layout.names[k] == "t1") {
      layout.names[k] = "t";
      layout.t_column = k;
    } else if (layout.names[k] == "t2") {
      layout.names[k] = std::string(kTofColumn);
      layout.tof_column = k;
    }
  }
}

/// Reads up to and including the header row.
CsvLayout read_layout(TextSource& src) {
  std::string_view line;
  while (src.next_line(line) && detail::is_blank(line)) {
  }
  if (detail::is_blank(line)) throw InputError::in_file(src.path(), "empty file: no header row");
  CsvLayout layout;
  layout.header_line = src.line_number();
  while (!line.empty() && (line.front() == '#' || line.front() == ' ' || line.front() == '\t'))
    line.remove_prefix(1);
  layout.delim = line.find(',') != std::string_view::npos   ? ','
                 : line.find(';') != std::string_view::npos ? ';'
                                                            : ' ';
  std::array<std::string_view, kMaxColumns> f;
  const std::size_t n = detail::split_fields(line, layout.delim, f.data(), f.size());
  if (n > kMaxColumns)
    throw InputError::at_line(
        src.path(), layout.header_line,
        fmt::format("{} columns in the header; at most {} are supported", n, kMaxColumns));
  for (std::size_t k = 0; k < n; ++k) {
    std::string name(trim_name(f[k]));
    if (name == "time") name = "t";
    double dummy;
    if (name.empty() || detail::parse_double(name, dummy))
      throw InputError::at_line(src.path(), layout.header_line,
                                fmt::format("the first row must be a header naming the columns; "
                                            "column {} is '{}'",
                                            k + 1, excerpt(name)));
    if (has(layout.names, name))
      throw InputError::at_line(src.path(), layout.header_line,
                                fmt::format("column '{}' appears twice", excerpt(name)));
    layout.names.push_back(std::move(name));
  }
  mark_time_of_flight(src, layout);
  auto all = [&](auto const& list) {
    for (auto n2 : list)
      if (!has(layout.names, n2)) return false;
    return true;
  };
  if (all(LorBatch::column_names)) {
    layout.kind = DataKind::lors;
  } else if (all(std::array<std::string_view, 4>{"t", "x", "y", "z"})) {
    layout.kind = DataKind::locations;
  } else {
    throw InputError::at_line(
        src.path(), layout.header_line,
        fmt::format("header '{}' names neither LoR columns (t,x1,y1,z1,x2,y2,z2) nor location "
                    "columns (t,x,y,z)",
                    excerpt(line, 60)));
  }
  return layout;
}

SourceInfo make_info(const TextSource& src, const CsvLayout& layout,
                     std::span<const std::string_view> core) {
  SourceInfo info;
  info.format = Format::csv;
  info.kind = layout.kind;
  info.paths = {src.path()};
  info.columns.assign(core.begin(), core.end());
  for (const auto& n : layout.names)
    if (std::find(core.begin(), core.end(), n) == core.end()) info.columns.push_back(n);
  return info;
}

/// 10^0 .. 10^22: the powers of ten a double holds exactly.
constexpr std::array<double, 23> kExactPow10{1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                             1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                             1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// 10^0 .. 10^19 as integers.
constexpr std::array<std::uint64_t, 20> kPow10Int = [] {
  std::array<std::uint64_t, 20> t{};
  t[0] = 1;
  for (std::size_t k = 1; k < t.size(); ++k) t[k] = t[k - 1] * 10;
  return t;
}();

/// The common number of PEPT files, "[+-]DIGITS[.DIGITS]" with at most 2^53 as its digits
/// read as an integer M and at most 22 decimals K: parsed from p and the end of the number
/// returned, or nullptr for anything else (the general parser, std::from_chars, decides).
/// M and 10^K are exact doubles, so M / 10^K is one correctly rounded division (Clinger's
/// fast path): exactly the double from_chars gives, several times faster.
inline const char* parse_plain_decimal(const char* p, const char* end, double& out) noexcept {
  bool negative = false;
  if (p != end && (*p == '-' || *p == '+')) negative = *p++ == '-';
  // The integer and the fraction digits are read as two integers (two short dependency
  // chains instead of one long one), then joined: m = whole * 10^decimals + fraction.
  std::uint64_t whole = 0, fraction = 0;
  const char* first = p;
  while (p != end && static_cast<unsigned>(*p - '0') < 10u)
    whole = whole * 10 + static_cast<unsigned>(*p++ - '0');
  long digits = p - first;
  if (digits == 0) return nullptr;
  long decimals = 0;
  if (p != end && *p == '.') {
    const char* f = ++p;
    while (p != end && static_cast<unsigned>(*p - '0') < 10u)
      fraction = fraction * 10 + static_cast<unsigned>(*p++ - '0');
    decimals = p - f;
    if (decimals == 0) return nullptr;
    digits += decimals;
  }
  // 19 digits cannot overflow 64 bits; the bound on m makes it an exact double.
  if (digits > 19) return nullptr;
  const std::uint64_t m = whole * kPow10Int[static_cast<std::size_t>(decimals)] + fraction;
  if (m > (std::uint64_t{1} << 53)) return nullptr;
  const double v = static_cast<double>(m) / kExactPow10[static_cast<std::size_t>(decimals)];
  out = negative ? -v : v;
  return p;
}

/// Parses a whole row of `ncol` plain decimals separated by `delim` (',' or ';': exactly
/// one between fields; ' ': runs of blanks) into `v`. False if any field is not plain (a
/// blank around a field, an exponent, inf, too many digits, a wrong count): the caller
/// then parses the row with the general path, which also produces the error messages.
inline bool parse_plain_row(std::string_view line, char delim, std::size_t ncol,
                            double* v) noexcept {
  const char* p = line.data();
  const char* end = p + line.size();
  const auto blank = [](char c) { return c == ' ' || c == '\t'; };
  if (delim == ' ')
    while (p != end && blank(*p)) ++p;
  for (std::size_t j = 0; j < ncol; ++j) {
    p = parse_plain_decimal(p, end, v[j]);
    if (!p) return false;
    if (delim == ' ') {
      const char* q = p;
      while (p != end && blank(*p)) ++p;
      if (j + 1 < ncol && (q == p || p == end)) return false;
    } else if (j + 1 < ncol) {
      if (p == end || *p != delim) return false;
      ++p;
    }
  }
  return p == end;
}

template <class Batch>
class CsvReader final : public BatchReader<Batch> {
  static constexpr std::size_t N = Batch::kCoreColumns;

 public:
  explicit CsvReader(const std::filesystem::path& path) : src_(path) {
    layout_ = read_layout(src_);
    const DataKind want = N == 7 ? DataKind::lors : DataKind::locations;
    if (layout_.kind != want)
      throw InputError::in_file(
          src_.path(), fmt::format("holds {}, not {}", to_string(layout_.kind), to_string(want)));
    info_ = make_info(src_, layout_, Batch::column_names);
    // Map each file column to a core column (0..N-1) or an extra (N + k).
    target_.resize(layout_.names.size());
    for (std::size_t j = 0; j < layout_.names.size(); ++j) {
      const auto& name = layout_.names[j];
      auto it = std::find(Batch::column_names.begin(), Batch::column_names.end(), name);
      if (it != Batch::column_names.end()) {
        target_[j] = static_cast<std::size_t>(it - Batch::column_names.begin());
      } else {
        target_[j] = N + extra_names_.size();
        extra_names_.push_back(name);
      }
      names_.push_back(layout_.names[j]);
    }
    for (std::size_t c = 0; c < N; ++c)
      core_present_[c] = has(layout_.names, Batch::column_names[c]);
    per_tracer_ = has(layout_.names, "tracer");
    direct_ = layout_.names.size() == N;
    for (std::size_t j = 0; direct_ && j < N; ++j) direct_ = target_[j] == j;
  }

  const SourceInfo& info() const noexcept override { return info_; }
  ReadCounters counters() const override { return counters_; }

  bool next(Batch& out, std::size_t max_rows) override {
    out.clear();
    for (const auto& e : extra_names_) out.add_extra(e);
    if (max_rows == 0) max_rows = 1;
    out.reserve(max_rows);
    std::string_view line;
    const std::size_t ncol = layout_.names.size();
    std::array<std::string_view, kMaxColumns + 1> f;
    std::array<double, kMaxColumns> v;
    std::array<double, N> core{};
    while (out.size() < max_rows && src_.next_line(line)) {
      if (detail::is_blank(line)) continue;
      const std::uint64_t no = src_.line_number();
      if (!src_.line_terminated() &&
          detail::split_fields(line, layout_.delim, f.data(), ncol + 1) <= ncol) {
        // The file ends inside this row (no line break): cut short, perhaps inside its
        // last number, so the row is dropped and counted, never read as data.
        counters_["rows: truncated last row dropped"] += 1;
        break;
      }
      if (!parse_plain_row(line, layout_.delim, ncol, v.data())) {
        const std::size_t n = detail::split_fields(line, layout_.delim, f.data(), ncol + 1);
        if (n != ncol)
          throw InputError::at_line(src_.path(), no,
                                    fmt::format("expected {} fields, found {}", ncol, n));
        for (std::size_t j = 0; j < ncol; ++j) {
          bool ok = detail::parse_double(f[j], v[j]);
          if (!ok || !std::isfinite(v[j])) detail::bad_number(src_.path(), no, names_[j], f[j], ok);
        }
      }
      if (layout_.tof_column != std::string::npos) time_of_flight(no, v);
      if (direct_) {  // the file's columns are the core columns, in order
        check_time(no, v[0], out, v);
        out.storage().insert(out.storage().end(), v.data(), v.data() + N);
        continue;
      }
      core.fill(0.0);
      for (std::size_t j = 0; j < ncol; ++j)
        if (target_[j] < N) core[target_[j]] = v[j];
      check_time(no, core[0], out, v);
      out.push_back(core);
      const std::size_t row = out.size() - 1;
      for (std::size_t j = 0; j < ncol; ++j)
        if (target_[j] >= N) out.extras()[target_[j] - N].values[row] = v[j];
    }
    return !out.empty();
  }

 private:
  /// pept's t2 (in the tof_dt slot) becomes t2 - t1.
  void time_of_flight(std::uint64_t no, std::array<double, kMaxColumns>& v) const {
    double& dt = v[layout_.tof_column];
    dt -= v[layout_.t_column];
    if (!std::isfinite(dt))
      throw InputError::at_line(src_.path(), no,
                                "t2 - t1 (time of flight) is not a finite number of ms");
  }

  void check_time(std::uint64_t no, double t, const Batch&,
                  const std::array<double, kMaxColumns>& v) {
    double* last = &last_time_;
    if (per_tracer_) {
      // Several tracers in one file: each tracer's own times must not run backwards.
      double tracer = 0;
      for (std::size_t j = 0; j < names_.size(); ++j)
        if (names_[j] == "tracer") tracer = v[j];
      auto it = last_by_tracer_.find(tracer);
      if (it == last_by_tracer_.end()) {
        // One entry per tracer id: bound it, so that a column of arbitrary numbers cannot
        // make memory grow with the file.
        if (last_by_tracer_.size() >= kMaxTracers)
          throw InputError::at_line(
              src_.path(), no,
              fmt::format("more than {} different tracer ids: is the 'tracer' "
                          "column really tracer ids?",
                          kMaxTracers));
        it = last_by_tracer_.emplace(tracer, -std::numeric_limits<double>::infinity()).first;
      }
      last = &it->second;
    }
    if (t < *last)
      throw InputError::at_line(src_.path(), no,
                                fmt::format("time runs backwards: {} ms after {} ms", t, *last));
    *last = t;
  }

  TextSource src_;
  CsvLayout layout_;
  SourceInfo info_;
  std::vector<std::size_t> target_;
  std::vector<std::string> extra_names_;
  std::vector<std::string> names_;
  std::array<bool, N> core_present_{};
  bool per_tracer_ = false;
  bool direct_ = false;  // exactly the core columns, in order: rows go straight to storage
  double last_time_ = -std::numeric_limits<double>::infinity();
  std::map<double, double> last_by_tracer_;
  ReadCounters counters_;
};

/// CSV writer: header row, core columns then extras, shortest round-trip numbers.
template <class Batch>
class CsvWriter final : public BatchWriter<Batch> {
  static constexpr std::size_t N = Batch::kCoreColumns;

 public:
  CsvWriter(const std::filesystem::path& path, CsvDialect dialect)
      : out_(path), delim_(dialect == CsvDialect::pept ? ' ' : ',') {
    file_ = std::fopen(out_.temp_path().c_str(), "wb");
    if (!file_) throw IoError("create", out_.temp_path().string(), std::strerror(errno));
    buf_.reserve(kFlushBytes + 4096);
  }
  ~CsvWriter() override {
    if (file_) std::fclose(file_);
  }

  void write(const Batch& batch) override {
    if (!header_written_) write_header(batch.extra_names());
    check_extras(batch);
    const std::size_t ne = extra_order_.size();
    std::vector<const double*> extras(ne);
    for (std::size_t k = 0; k < ne; ++k)
      extras[k] = batch.find_extra(extra_order_[k])->values.data();
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const double* row = batch.data() + i * N;
      for (std::size_t c = 0; c < N; ++c) {
        if (c) buf_.push_back(delim_);
        put(row[c]);
      }
      for (std::size_t k = 0; k < ne; ++k) {
        buf_.push_back(delim_);
        put(extras[k][i]);
      }
      buf_.push_back('\n');
      if (buf_.size() >= kFlushBytes) flush();
    }
  }

  void set_attribute(const std::string&, const std::string&) override {}

  void commit() override {
    if (!header_written_) write_header({});
    flush();
    const bool bad = std::fclose(file_) != 0;
    file_ = nullptr;
    if (bad) throw IoError("write", out_.temp_path().string(), std::strerror(errno));
    out_.commit();
  }

 private:
  static constexpr std::size_t kFlushBytes = 1 << 20;

  void write_header(std::vector<std::string> extras) {
    extra_order_ = std::move(extras);
    for (std::size_t c = 0; c < N; ++c) {
      if (c) buf_.push_back(delim_);
      buf_.append(Batch::column_names[c]);
    }
    for (const auto& e : extra_order_) {
      // A name holding the separator would shift every column after it when read back.
      if (e.find_first_of(delim_ == ' ' ? " \t" : ",") != std::string::npos)
        throw OptionError("columns", fmt::format("{}: column name '{}' contains a separator",
                                                 out_.target().string(), e));
      buf_.push_back(delim_);
      buf_.append(e);
    }
    buf_.push_back('\n');
    header_written_ = true;
  }

  void check_extras(const Batch& batch) const {
    bool same = batch.extras().size() == extra_order_.size();
    for (std::size_t k = 0; same && k < extra_order_.size(); ++k)
      same = batch.find_extra(extra_order_[k]);
    if (!same)
      throw OptionError(
          "columns",
          fmt::format("{}: a batch's extra columns ({}) differ from the first batch's ({})",
                      out_.target().string(), fmt::join(batch.extra_names(), ","),
                      fmt::join(extra_order_, ",")));
  }

  void put(double v) {
    char tmp[32];
    const auto r = std::to_chars(tmp, tmp + sizeof tmp, v);
    buf_.append(tmp, static_cast<std::size_t>(r.ptr - tmp));
  }

  void flush() {
    if (buf_.empty()) return;
    if (std::fwrite(buf_.data(), 1, buf_.size(), file_) != buf_.size())
      throw IoError("write", out_.temp_path().string(), std::strerror(errno));
    buf_.clear();
  }

  AtomicOutput out_;
  char delim_ = ',';
  std::FILE* file_ = nullptr;
  std::string buf_;
  bool header_written_ = false;
  std::vector<std::string> extra_order_;
};

}  // namespace

SourceInfo probe_csv(const std::filesystem::path& path) {
  TextSource src(path, 1 << 16);
  const CsvLayout layout = read_layout(src);
  if (layout.kind == DataKind::lors) return make_info(src, layout, LorBatch::column_names);
  return make_info(src, layout, LocationBatch::column_names);
}

std::unique_ptr<LorReader> open_csv_lors(const std::filesystem::path& path) {
  return std::make_unique<CsvReader<LorBatch>>(path);
}

std::unique_ptr<LocationReader> open_csv_locations(const std::filesystem::path& path) {
  return std::make_unique<CsvReader<LocationBatch>>(path);
}

std::unique_ptr<LorWriter> create_csv_lor_writer(const std::filesystem::path& path,
                                                 const WriteOptions& options) {
  return std::make_unique<CsvWriter<LorBatch>>(path, options.csv_dialect);
}

std::unique_ptr<LocationWriter> create_csv_location_writer(const std::filesystem::path& path,
                                                           const WriteOptions& options) {
  return std::make_unique<CsvWriter<LocationBatch>>(path, options.csv_dialect);
}

}  // namespace peptflow::io
