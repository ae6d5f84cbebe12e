// Measured net power over whole revolutions, and the torque / speed log readers.
#include "peptflow/power/measured.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "io/text_source.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/power/estimators.hpp"

namespace peptflow::power {

namespace {

using io::detail::TextSource;

std::string_view trim(std::string_view s) {
  while (!s.empty() &&
         (s.front() == ' ' || s.front() == '"' || s.front() == '\'' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '"' || s.back() == '\'' || s.back() == '\t'))
    s.remove_suffix(1);
  return s;
}

/// Reads a two-signal log: time and one value column, found by any of the given names.
TimeSeries read_log(const std::filesystem::path& path,
                    std::initializer_list<std::string_view> value_names,
                    std::string_view value_label, bool non_negative) {
  TextSource src(path);
  const std::string& p = src.path();
  std::string_view line;
  while (src.next_line(line) && io::detail::is_blank(line)) {
  }
  if (io::detail::is_blank(line)) throw InputError::in_file(p, "empty file: no header row");
  while (!line.empty() && (line.front() == '#' || line.front() == ' ' || line.front() == '\t'))
    line.remove_prefix(1);
  const char delim = line.find(',') != std::string_view::npos   ? ','
                     : line.find(';') != std::string_view::npos ? ';'
                                                                : ' ';
  constexpr std::size_t kMax = 64;
  std::array<std::string_view, kMax> f;
  const std::size_t nh = io::detail::split_fields(line, delim, f.data(), f.size());
  if (nh > kMax)
    throw InputError::at_line(p, src.line_number(), fmt::format("more than {} columns", kMax));
  std::optional<std::size_t> it, iv;
  for (std::size_t k = 0; k < nh; ++k) {
    const std::string_view name = trim(f[k]);
    double dummy;
    if (io::detail::parse_double(name, dummy))
      throw InputError::at_line(
          p, src.line_number(),
          fmt::format("the first row must be a header naming the columns (time_s, {}); "
                      "column {} is '{}'",
                      value_label, k + 1, excerpt(name)));
    for (std::string_view n : {"time_s", "t_s", "time", "t"})
      if (name == n) it = k;
    for (std::string_view n : value_names)
      if (name == n) iv = k;
  }
  if (!it) throw InputError::at_line(p, src.line_number(), "no time column (time_s) in the header");
  if (!iv)
    throw InputError::at_line(p, src.line_number(),
                              fmt::format("no {} column in the header", value_label));
  TimeSeries ts;
  ts.source = p;
  while (src.next_line(line)) {
    if (io::detail::is_blank(line)) continue;
    const std::size_t nf = io::detail::split_fields(line, delim, f.data(), f.size());
    const std::uint64_t ln = src.line_number();
    if (nf != nh)
      throw InputError::at_line(p, ln, fmt::format("{} fields, the header has {}", nf, nh));
    double t = 0.0, v = 0.0;
    const std::string_view ft = trim(f[*it]), fv = trim(f[*iv]);
    if (!io::detail::parse_double(ft, t) || !std::isfinite(t))
      io::detail::bad_number(p, ln, "time_s", ft, io::detail::parse_double(ft, t));
    if (!io::detail::parse_double(fv, v) || !std::isfinite(v))
      io::detail::bad_number(p, ln, value_label, fv, io::detail::parse_double(fv, v));
    if (!ts.t_s.empty() && !(t > ts.t_s.back()))
      throw InputError::at_line(
          p, ln, fmt::format("time must increase: {} s after {} s", t, ts.t_s.back()));
    if (non_negative && v < 0.0)
      throw InputError::at_line(p, ln, fmt::format("{} must be >= 0, got {}", value_label, v));
    ts.t_s.push_back(t);
    ts.value.push_back(v);
  }
  if (ts.t_s.size() < 2) throw InputError::in_file(p, "fewer than two samples");
  return ts;
}

}  // namespace

double TimeSeries::at(double t) const {
  if (t_s.empty() || t < t_s.front() || t > t_s.back())
    throw Error(fmt::format("{}: no sample covers t = {} s (the log spans {} to {} s)",
                            source.empty() ? std::string("log") : source, t,
                            t_s.empty() ? 0.0 : t_s.front(), t_s.empty() ? 0.0 : t_s.back()));
  const auto hi = std::upper_bound(t_s.begin(), t_s.end(), t);
  if (hi == t_s.end()) return value.back();
  const std::size_t j = static_cast<std::size_t>(hi - t_s.begin());
  const double u = (t - t_s[j - 1]) / (t_s[j] - t_s[j - 1]);
  return value[j - 1] + u * (value[j] - value[j - 1]);
}

TimeSeries read_torque_log(const std::filesystem::path& path) {
  return read_log(path, {"torque_Nm", "torque_nm", "torque"}, "torque_Nm", false);
}

TimeSeries read_speed_log(const std::filesystem::path& path) {
  return read_log(path, {"speed_rpm", "rpm", "speed"}, "speed_rpm", true);
}

void MeasuredOptions::validate() const {
  if (revolutions_per_block < 1)
    throw OptionError("measured.revolutions_per_block", "must be >= 1");
  if (!std::isfinite(empty_torque_stderr_nm) || empty_torque_stderr_nm < 0.0)
    throw OptionError("measured.empty_torque_stderr_nm", "must be >= 0 N m");
}

namespace {
/// 10^7 revolutions: 115 days at 60 rpm, far beyond any logged experiment.
constexpr double kMaxRevolutions = 1e7;
/// A log that samples a revolution fewer times than this cannot resolve it (Nyquist).
constexpr double kMinSamplesPerRevolution = 2.0;
}  // namespace

MeasuredPower measured_power(const TimeSeries& T, const Signal& speed, const Signal& empty,
                             const MeasuredOptions& options) {
  options.validate();
  const std::size_t n = T.t_s.size();
  if (n < 2 || T.value.size() != n)
    throw Error("measured power: the torque log needs at least two samples");
  if (speed.constant && (!std::isfinite(*speed.constant) || *speed.constant <= 0.0))
    throw OptionError("measured.speed_rpm",
                      fmt::format("must be > 0 rpm, got {}", *speed.constant));
  if (empty.constant && !std::isfinite(*empty.constant))
    throw OptionError("measured.empty_torque_nm", "is not finite");
  std::vector<double> N(n), q(n);
  for (std::size_t j = 0; j < n; ++j) {
    N[j] = speed.at(T.t_s[j]);
    q[j] = T.value[j] - empty.at(T.t_s[j]);
  }
  // Revolutions the log spans, before anything is allocated per revolution: a corrupt or
  // mis-scaled time column (ms or us read as s) must be an error, not a huge allocation or
  // a near-endless loop over revolution boundaries.
  double span_revs = 0.0;
  for (std::size_t j = 1; j < n; ++j)
    span_revs += 0.5 * (N[j - 1] + N[j]) / 60.0 * (T.t_s[j] - T.t_s[j - 1]);
  const std::string log_name = T.source.empty() ? std::string("the torque log") : T.source;
  if (!(span_revs <= kMaxRevolutions))
    throw Error(
        fmt::format("measured power: {} spans {:.4g} revolutions (more than {:.0e}): "
                    "are its times in s?",
                    log_name, span_revs, kMaxRevolutions));
  if (span_revs >= 1.0 && static_cast<double>(n - 1) < kMinSamplesPerRevolution * span_revs)
    throw Error(fmt::format(
        "measured power: {} has {:.3g} samples per revolution over {:.4g} "
        "revolutions; whole-revolution averages need at least {:.0f} (are its "
        "times in ms instead of s?)",
        log_name, static_cast<double>(n - 1) / span_revs, span_revs, kMinSamplesPerRevolution));
  const double c = 2.0 * std::numbers::pi / 60.0;
  // Per revolution: integrals of P, of net torque and of speed over time, and duration.
  struct Acc {
    double p = 0, q = 0, n = 0, dt = 0;
  };
  std::vector<Acc> rev;
  double phi = 0.0;  // revolutions since the first sample
  auto add_piece = [&](double ta, double tb, double Na, double Nb, double qa, double qb,
                       double phi_start) {
    const auto k = static_cast<std::size_t>(std::floor(phi_start + 1e-12));
    if (rev.size() <= k) rev.resize(k + 1);
    const double h = tb - ta;
    // P = c N q is quadratic in t on the piece: exact Simpson's rule for the product.
    const double Nm = 0.5 * (Na + Nb), qm = 0.5 * (qa + qb);
    rev[k].p += c * h / 6.0 * (Na * qa + 4.0 * Nm * qm + Nb * qb);
    rev[k].q += 0.5 * h * (qa + qb);
    rev[k].n += 0.5 * h * (Na + Nb);
    rev[k].dt += h;
  };
  for (std::size_t j = 1; j < n; ++j) {
    const double t0 = T.t_s[j - 1], t1 = T.t_s[j], h = t1 - t0;
    double ta = t0, Na = N[j - 1], qa = q[j - 1], pa = phi;
    const double slope = (N[j] - N[j - 1]) / h;  // rpm/s
    const double phi1 = phi + 0.5 * (N[j - 1] + N[j]) / 60.0 * h;
    // Split at every integer revolution count inside (phi, phi1).
    for (double k = std::floor(pa) + 1.0; k < phi1; k += 1.0) {
      const double delta = (k - phi) * 60.0;  // N0 tau + slope tau^2 / 2 = delta
      const double disc = std::max(0.0, N[j - 1] * N[j - 1] + 2.0 * slope * delta);
      const double tau = 2.0 * delta / (N[j - 1] + std::sqrt(disc));
      const double tb = t0 + std::clamp(tau, 0.0, h);
      const double u = (tb - t0) / h;
      const double Nb = N[j - 1] + u * (N[j] - N[j - 1]), qb = q[j - 1] + u * (q[j] - q[j - 1]);
      add_piece(ta, tb, Na, Nb, qa, qb, pa);
      ta = tb;
      Na = Nb;
      qa = qb;
      pa = k;
    }
    add_piece(ta, t1, Na, N[j], qa, q[j], pa);
    phi = phi1;
  }
  const auto K = static_cast<std::size_t>(std::floor(phi + 1e-12));
  if (K < 1)
    throw Error(fmt::format("measured power: {} holds {:.3f} revolutions, not one whole revolution",
                            T.source.empty() ? std::string("the torque log") : T.source, phi));
  MeasuredPower m;
  m.revolutions = K;
  double P = 0, Q = 0, Ns = 0, D = 0;
  for (std::size_t k = 0; k < K; ++k) {
    P += rev[k].p;
    Q += rev[k].q;
    Ns += rev[k].n;
    D += rev[k].dt;
    m.revolution_power_w.push_back(rev[k].p / rev[k].dt);
  }
  for (std::size_t k = K; k < rev.size(); ++k) m.dropped_s += rev[k].dt;
  m.net_power_w = P / D;
  m.mean_net_torque_nm = Q / D;
  m.mean_speed_rpm = Ns / D;
  m.t_begin_s = T.t_s.front();
  m.t_end_s = T.t_s.front() + D;
  std::size_t B = K / options.revolutions_per_block;
  if (B < 2) B = K;
  m.blocks = B;
  std::vector<double> block_torque;
  for (std::size_t b = 0; b < B; ++b) {
    double bp = 0, bq = 0, bd = 0;
    for (std::size_t k = b * K / B; k < (b + 1) * K / B; ++k) {
      bp += rev[k].p;
      bq += rev[k].q;
      bd += rev[k].dt;
    }
    m.block_power_w.push_back(bp / bd);
    block_torque.push_back(bq / bd);
  }
  m.net_torque_stderr_nm = block_stderr(block_torque);
  const double se_blocks = block_stderr(m.block_power_w);
  const double se_empty = c * m.mean_speed_rpm * options.empty_torque_stderr_nm;
  m.stderr_w = std::sqrt(se_blocks * se_blocks + se_empty * se_empty);
  return m;
}

}  // namespace peptflow::power
