// Standard errors that cover; definitions in power/uncertainty.hpp and docs/power.md.
#include "peptflow/power/uncertainty.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>

#include "peptflow/core/error.hpp"

namespace peptflow::power {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
/// Below this many tracers the jackknife's 95 % interval covers about 90 % on DEM beads
/// (docs/power.md, "Coverage on DEM beads": 90.2 % from 3, 92.4 % from 10).
constexpr std::size_t kFewTracers = 10;

/// Continued fraction of the regularized incomplete beta function (modified Lentz).
double beta_cf(double a, double b, double x) {
  constexpr double tiny = 1e-300;
  double c = 1.0, d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::abs(d) < tiny) d = tiny;
  d = 1.0 / d;
  double h = d;
  for (int m = 1; m <= 500; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + aa * d;
    c = 1.0 + aa / c;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = std::abs(c) < tiny ? tiny : c;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + aa * d;
    c = 1.0 + aa / c;
    d = 1.0 / (std::abs(d) < tiny ? tiny : d);
    c = std::abs(c) < tiny ? tiny : c;
    const double del = d * c;
    h *= del;
    if (std::abs(del - 1.0) < 1e-15) break;
  }
  return h;
}

/// I_x(a, b).
double incomplete_beta(double a, double b, double x) {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  const double lbt =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1.0) / (a + b + 2.0)) return std::exp(lbt) * beta_cf(a, b, x) / a;
  return 1.0 - std::exp(lbt) * beta_cf(b, a, 1.0 - x) / b;
}

/// P(|T_dof| <= t), t >= 0.
double t_central(double t, double dof) {
  if (std::isinf(dof)) return std::erf(t / std::sqrt(2.0));
  return 1.0 - incomplete_beta(0.5 * dof, 0.5, dof / (dof + t * t));
}

}  // namespace

double t_quantile(double level, double dof) {
  if (!(level > 0.0 && level < 1.0))
    throw OptionError("level", fmt::format("must be in (0, 1), got {}", level));
  if (!(dof > 0.0)) throw OptionError("dof", fmt::format("must be > 0, got {}", dof));
  if (dof > 1e7) dof = kInf;
  double lo = 0.0, hi = 2.0;
  while (t_central(hi, dof) < level) {
    lo = hi;
    hi *= 2.0;
    if (hi > 1e12) return hi;
  }
  for (int i = 0; i < 200 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (t_central(mid, dof) < level ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

double interval95_w(const Estimate& e) {
  if (!e.determined || !(e.dof > 0.0)) return std::numeric_limits<double>::quiet_NaN();
  return t_quantile(0.95, e.dof) * e.stderr_w;
}

double satterthwaite_dof(std::span<const double> se, std::span<const double> dof) noexcept {
  double num = 0.0, den = 0.0;
  for (std::size_t k = 0; k < se.size() && k < dof.size(); ++k) {
    const double v = se[k] * se[k];
    num += v;
    if (!(dof[k] > 0.0)) return 0.0;
    if (!std::isinf(dof[k])) den += v * v / dof[k];
  }
  if (num == 0.0) {  // every term exact or zero: the smallest finite dof is the honest bound
    double m = kInf;
    for (double d : dof) m = std::min(m, d);
    return m;
  }
  return den > 0.0 ? num * num / den : kInf;
}

double agreement_interval95_w(double se1, double dof1, double se2, double dof2) noexcept {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  if (!(dof1 > 0.0) || !(dof2 > 0.0)) return nan;
  const double se[2] = {se1, se2}, dof[2] = {dof1, dof2};
  const double nu = satterthwaite_dof(se, dof);
  if (!(nu > 0.0)) return nan;
  return t_quantile(0.95, nu) * std::sqrt(se1 * se1 + se2 * se2);
}

bool in_agreement_t(double p1, double se1, double dof1, double p2, double se2,
                    double dof2) noexcept {
  const double u = agreement_interval95_w(se1, dof1, se2, dof2);
  return !std::isnan(u) && std::abs(p1 - p2) < u;
}

namespace {

/// Time-weighted means of r and X over consecutive windows of one tracer's stretch of rows
/// [begin, end) (sorted by time); NaN marks a window less than half covered.
void window_means(const LocationBatch& b, std::span<const std::size_t> rows, double window_ms,
                  double max_gap_ms, std::vector<std::vector<double>>& r_all,
                  std::vector<std::vector<double>>& x_all) {
  std::vector<double>& r_out = r_all.emplace_back();
  std::vector<double>& x_out = x_all.emplace_back();
  const double t0 = b(rows.front(), LocationBatch::t);
  const double t1 = b(rows.back(), LocationBatch::t);
  const auto nw = static_cast<std::size_t>(std::floor((t1 - t0) / window_ms));
  std::vector<double> w(nw, 0.0), sr(nw, 0.0), sx(nw, 0.0);
  for (std::size_t j = 1; j < rows.size(); ++j) {
    const std::size_t a = rows[j - 1], c = rows[j];
    const double ta = b(a, LocationBatch::t), tc = b(c, LocationBatch::t);
    const double dt = tc - ta;
    if (!(dt > 0.0) || dt > max_gap_ms) continue;
    const double xa = b(a, LocationBatch::x), ya = b(a, LocationBatch::y);
    const double xc = b(c, LocationBatch::x), yc = b(c, LocationBatch::y);
    // The interval's midpoint decides its window (intervals are far shorter than a window).
    const double mid = 0.5 * (ta + tc) - t0;
    const auto k = static_cast<std::size_t>(mid / window_ms);
    if (k >= nw) continue;
    w[k] += dt;
    sr[k] += 0.5 * dt * (std::hypot(xa, ya) + std::hypot(xc, yc));
    sx[k] += 0.5 * dt * (xa + xc);
  }
  for (std::size_t k = 0; k < nw; ++k) {
    const bool ok = w[k] >= 0.5 * window_ms;
    r_out.push_back(ok ? sr[k] / w[k] : std::nan(""));
    x_out.push_back(ok ? sx[k] / w[k] : std::nan(""));
  }
}

/// Integrated autocorrelation time (in windows) of per-tracer series with NaN breaks, each
/// tracer's series centred on its own mean; std::nullopt if too short.
std::optional<double> integrated_time(const std::vector<std::vector<double>>& series) {
  std::vector<double> d;  // centred values, tracers separated by a NaN
  std::size_t valid = 0;
  for (const auto& v : series) {
    double s = 0.0;
    std::size_t n = 0;
    for (double x : v)
      if (!std::isnan(x)) s += x, ++n;
    for (double x : v) d.push_back(std::isnan(x) ? x : x - s / static_cast<double>(n));
    d.push_back(std::nan(""));
    valid += n;
  }
  if (valid < 8) return std::nullopt;
  const std::size_t max_lag = std::min<std::size_t>(64, valid / 2);
  std::vector<double> rho(max_lag + 1, 0.0);
  double c0 = 0.0;
  std::size_t n0 = 0, n1 = 0;
  for (double x : d)
    if (!std::isnan(x)) c0 += x * x, ++n0;
  if (!(c0 > 0.0)) return 1.0;
  c0 /= static_cast<double>(n0);
  rho[0] = 1.0;
  for (std::size_t k = 1; k <= max_lag; ++k) {
    double c = 0.0;
    std::size_t n = 0;
    for (std::size_t i = 0; i + k < d.size(); ++i)
      if (!std::isnan(d[i]) && !std::isnan(d[i + k])) c += d[i] * d[i + k], ++n;
    if (k == 1) n1 = n;
    rho[k] = n > 0 ? c / static_cast<double>(n) / c0 : 0.0;
  }
  if (n1 < 4) return std::nullopt;
  // Geyer's initial positive, monotone sequence of pair sums.
  double tau = -1.0, prev = kInf;
  for (std::size_t m = 0; 2 * m + 1 <= max_lag; ++m) {
    const double g = std::min(prev, rho[2 * m] + rho[2 * m + 1]);
    if (!(g > 0.0)) break;
    tau += 2.0 * g;
    prev = g;
  }
  return std::max(1.0, tau);
}

/// Row indices grouped by tracer (id order), each group sorted by time.
std::vector<std::vector<std::size_t>> rows_by_tracer(const LocationBatch& b) {
  const ExtraColumn* tr = b.find_extra("tracer");
  std::vector<std::size_t> idx(b.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  auto id = [&](std::size_t i) { return tr ? tr->values[i] : 0.0; };
  std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t c) {
    if (id(a) != id(c)) return id(a) < id(c);
    return b(a, LocationBatch::t) < b(c, LocationBatch::t);
  });
  std::vector<std::vector<std::size_t>> out;
  for (std::size_t i = 0; i < idx.size(); ++i) {
    if (i == 0 || id(idx[i]) != id(idx[i - 1])) out.emplace_back();
    out.back().push_back(idx[i]);
  }
  return out;
}

}  // namespace

std::optional<double> memory_time_ms(const LocationBatch& b, double window_ms, double max_gap_ms) {
  if (!(window_ms > 0.0)) throw OptionError("window_ms", "must be > 0 ms");
  if (!(max_gap_ms > 0.0)) throw OptionError("max_gap_ms", "must be > 0 ms");
  if (b.empty()) return std::nullopt;
  std::vector<std::vector<double>> r, x;
  for (const auto& rows : rows_by_tracer(b))
    if (rows.size() >= 2) window_means(b, rows, window_ms, max_gap_ms, r, x);
  const auto tr = integrated_time(r), tx = integrated_time(x);
  if (!tr || !tx) return std::nullopt;
  return window_ms * std::max(*tr, *tx);
}

double block_length_ms(double requested_ms, double memory_ms) noexcept {
  return std::max(requested_ms, kMemoryBlocks * memory_ms);
}

ErrorBlocks plan_error_blocks(std::span<const LocationBatch* const> classes,
                              const grid::BlockOptions& requested, double t_begin_ms,
                              double t_end_ms, double revolution_ms, double max_gap_ms) {
  requested.validate();
  const double span = t_end_ms - t_begin_ms;
  if (!(span > 0.0)) throw Error("error blocks: the time line is empty");
  ErrorBlocks out;
  out.blocks = requested;
  out.blocks.block_ms = 0.0;
  out.blocks.t_begin_ms = t_begin_ms;
  out.blocks.t_end_ms = t_end_ms;
  out.requested_block_ms =
      requested.block_ms > 0.0 ? requested.block_ms : span / static_cast<double>(requested.count);
  bool known = true;
  double longest = 0.0;
  for (const LocationBatch* c : classes) {
    out.class_memory_ms.push_back(memory_time_ms(*c, 2.0 * revolution_ms, max_gap_ms));
    if (!out.class_memory_ms.back())
      known = false;
    else
      longest = std::max(longest, *out.class_memory_ms.back());
  }
  if (known) out.memory_ms = longest;
  const double length = known ? block_length_ms(out.requested_block_ms, longest) : span;
  out.blocks.count =
      std::max<std::size_t>(1, static_cast<std::size_t>(std::floor(span / length + 1e-9)));
  return out;
}

std::size_t memory_block_count(std::size_t fine, double span_ms,
                               std::optional<double> memory_ms) noexcept {
  if (fine <= 1 || !memory_ms) return 1;
  if (!(span_ms > 0.0)) return fine;
  const double length = block_length_ms(span_ms / static_cast<double>(fine), *memory_ms);
  const auto b = static_cast<std::size_t>(std::floor(span_ms / length + 1e-9));
  return std::clamp<std::size_t>(b, 1, fine);
}

void merge_blocks(grid::BinnedClass& c, std::size_t count) {
  const std::size_t fine = c.blocks.size();
  if (count == 0 || count > fine)
    throw OptionError("blocks.count",
                      fmt::format("cannot merge {} time blocks into {}", fine, count));
  if (count == fine) return;
  std::vector<grid::ClassGrid> merged;
  for (std::size_t b = 0; b < count; ++b) {
    const std::size_t lo = b * fine / count, hi = (b + 1) * fine / count;
    grid::ClassGrid g = c.blocks[lo];
    for (std::size_t i = lo + 1; i < hi; ++i) g.add(c.blocks[i]);
    merged.push_back(std::move(g));
  }
  c.blocks = std::move(merged);
  c.block_ms = (c.t_end_ms - c.t_begin_ms) / static_cast<double>(count);
}

std::vector<grid::ClassGrid> tracer_group_grids(const LocationBatch& traj,
                                                const grid::GridOptions& go) {
  std::vector<grid::ClassGrid> out;
  // Repeats of the experiment are physical tracers, not the tracker's fragments of one.
  const ExtraColumn* tr = traj.find_extra("physical_tracer");
  if (!tr) tr = traj.find_extra("tracer");
  if (!tr) return out;
  std::vector<double> ids(tr->values.begin(), tr->values.end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (ids.size() < 3) return out;
  const std::size_t groups = std::min(ids.size(), kJackknifeGroups);
  std::vector<LocationBatch> rows(groups);
  for (auto& g : rows)
    for (const auto& e : traj.extras()) g.add_extra(e.name);
  for (std::size_t i = 0; i < traj.size();) {
    const double id = tr->values[i];
    std::size_t j = i + 1;
    while (j < traj.size() && tr->values[j] == id) ++j;  // a run of one tracer's rows
    const auto rank =
        static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
    rows[rank % groups].append(traj, i, j - i);
    i = j;
  }
  grid::BlockOptions one;
  one.count = 1;
  for (auto& g : rows) {
    try {
      out.push_back(grid::bin_class(g, go, one).total);
    } catch (const OptionError&) {
      throw;
    } catch (const Error&) {
      // A group without usable samples is no repeat of the experiment: leave it out.
    }
  }
  if (out.size() < 3) out.clear();
  return out;
}

double jackknife_stderr(std::span<const double> v) noexcept {
  // sqrt((n-1)/n * sum (x - mean)^2) = (n - 1) * sd/sqrt(n): the block standard error's sum.
  const std::size_t n = v.size();
  return n < 2 ? 0.0 : static_cast<double>(n - 1) * block_stderr(v);
}

namespace {

/// The regions (all, rising, en masse) of a charge grid.
using Masks = std::array<std::vector<char>, 3>;
Masks masks_of(const grid::ClassGrid& charge, const PowerOptions& po) {
  return {cell_set(charge, CellSet::all, po), cell_set(charge, CellSet::rising, po),
          cell_set(charge, CellSet::en_masse, po)};
}

/// Estimator e on grid g with the regions `masks` (all, rising, en masse).
double value_of(Estimator e, const grid::ClassGrid& g, double mass, const Masks& masks,
                const PowerOptions& po) {
  switch (e) {
    case Estimator::cellwise_all:
      return cellwise_power(g, mass, masks[0], po);
    case Estimator::cellwise_rising:
      return cellwise_power(g, mass, masks[1], po);
    case Estimator::cellwise_en_masse:
      return cellwise_power(g, mass, masks[2], po);
    case Estimator::lever_arm:
      return lever_arm_power(g, mass, po);
    case Estimator::energy:
      return energy_power(g, mass, masks[1], po).total();
  }
  return 0.0;
}

/// Leave-one-group-out values of every estimator of class k: the class's grid without group j,
/// the regions decided on the charge made with that grid (as the estimate itself decides them on
/// its own data), so that the jackknife carries the scatter of the regions too.
std::array<std::vector<double>, 5> leave_one_out(const PowerResult& power, std::size_t k,
                                                 const std::vector<grid::ClassGrid>& groups,
                                                 std::span<const grid::ClassGrid* const> totals,
                                                 const PowerOptions& po) {
  std::array<std::vector<double>, 5> v;
  std::vector<double> masses;
  for (const ClassPower& c : power.classes) masses.push_back(c.mass_kg);
  const std::size_t n = groups.size();
  for (std::size_t j = 0; j < n; ++j) {
    // The sum of the other groups (each group's grid is its tracers' own average, so the sum
    // re-weights them as the whole class does).
    grid::ClassGrid g(groups[j].options());
    for (std::size_t i = 0; i < n; ++i)
      if (i != j) g.add(groups[i]);
    Masks masks;
    if (power.has_velocity) {
      std::vector<const grid::ClassGrid*> with(totals.begin(), totals.end());
      with[k] = &g;
      masks = masks_of(grid::charge_grid(with, masses), po);
    }
    for (std::size_t e = 0; e < kEstimators.size(); ++e)
      if (power.has_velocity || kEstimators[e] == Estimator::lever_arm)
        v[e].push_back(value_of(kEstimators[e], g, power.classes[k].mass_kg, masks, po));
  }
  return v;
}

}  // namespace

std::vector<std::string> apply_tracer_jackknife(
    PowerResult& power, const std::vector<std::vector<grid::ClassGrid>>& groups,
    std::span<const grid::ClassGrid* const> class_totals, const PowerOptions& po) {
  if (class_totals.size() != power.classes.size())
    throw OptionError("class_totals", fmt::format("{} grids for {} classes", class_totals.size(),
                                                  power.classes.size()));
  std::vector<std::string> notes;
  for (std::size_t k = 0; k < power.classes.size(); ++k) {
    ClassPower& cp = power.classes[k];
    const std::size_t n = k < groups.size() ? groups[k].size() : 0;
    std::string raised;
    if (n >= 3) {
      const auto loo = leave_one_out(power, k, groups[k], class_totals, po);
      for (std::size_t e = 0; e < kEstimators.size(); ++e) {
        if (loo[e].empty()) continue;
        const double se = jackknife_stderr(loo[e]);
        Estimate& ce = cp.estimates[e];
        // The tracers are independent repeats whatever the memory: with three or more their
        // scatter is the error (taking the larger of it and the blocks' would over-cover).
        if (ce.determined && se > ce.stderr_w)
          raised += (raised.empty() ? "" : ", ") + std::string(to_string(kEstimators[e]));
        ce.stderr_w = se;
        ce.dof = static_cast<double>(n - 1);
        ce.determined = true;
        ce.source = ErrorSource::tracers;
      }
    }
    if (n >= 3)
      notes.push_back(fmt::format(
          "class '{}': standard errors from the jackknife over {} {} ({} degrees of freedom){}{}",
          cp.name, n, n < kJackknifeGroups ? "physical tracers" : "groups of its tracers", n - 1,
          raised.empty() ? ""
                         : "; larger than the time blocks' for " + raised +
                               " (a tracer keeps to its layer for longer than a block)",
          n < kFewTracers ? "; from so few tracers the 95 % interval covers about 90 % on DEM "
                            "charges, whose tracer-to-tracer spread is skewed (docs/power.md)"
                          : ""));
    if (!cp[Estimator::lever_arm].determined)
      notes.push_back(fmt::format(
          "class '{}': standard errors not determined: fewer than 2 time blocks as long as the "
          "class's memory and fewer than 3 physical tracers (a longer run or more tracers)",
          cp.name));
  }
  combine_totals(power);
  return notes;
}

}  // namespace peptflow::power
