// Time-weighted Eulerian binning; see eulerian.hpp for the definitions.
#include "peptflow/grid/eulerian.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>

#include "peptflow/core/error.hpp"
#include "peptflow/core/parallel.hpp"

namespace peptflow::grid {

namespace {
constexpr double kPi = std::numbers::pi;
}

std::string_view to_string(GridKind k) noexcept {
  return k == GridKind::polar ? "polar" : "cartesian";
}

GridKind grid_kind_from_string(std::string_view text, const std::string& option) {
  if (text == "polar") return GridKind::polar;
  if (text == "cartesian") return GridKind::cartesian;
  throw OptionError(option, fmt::format("'{}' is not a grid kind (polar or cartesian)", text));
}

std::string_view to_string(TracerWeighting w) noexcept {
  return w == TracerWeighting::equal ? "equal" : "by_time";
}

TracerWeighting tracer_weighting_from_string(std::string_view text, const std::string& option) {
  if (text == "equal") return TracerWeighting::equal;
  if (text == "by_time") return TracerWeighting::by_time;
  throw OptionError(option, fmt::format("'{}' is not a tracer weighting (equal or by_time)", text));
}

std::string grid_memory_message(std::size_t cells, std::size_t blocks, std::size_t copies,
                                double bytes) {
  return fmt::format(
      "{} cells x {} time blocks{} need {:.1f} GB of cell sums, more than the "
      "{:.0f} GB allowed: use fewer cells or blocks",
      cells, blocks, copies > 1 ? fmt::format(" x {} threads", copies) : "", bytes / 1e9,
      kMaxGridBytes / 1e9);
}

void GridOptions::validate() const {
  auto count = [](std::size_t n, const char* name) {
    if (n < 1 || n > 100000)
      throw OptionError(name, fmt::format("must be in 1..100000, got {}", n));
  };
  if (kind == GridKind::polar) {
    count(nr, "grid.nr");
    count(ntheta, "grid.ntheta");
    if (ntheta < 3) throw OptionError("grid.ntheta", "must be at least 3");
  } else {
    count(nx, "grid.nx");
    count(ny, "grid.ny");
  }
  const std::size_t cells = kind == GridKind::polar ? nr * ntheta : nx * ny;
  if (cells > kMaxCells)
    throw OptionError(kind == GridKind::polar ? "grid.ntheta" : "grid.ny",
                      fmt::format("{} cells ({} x {}): at most {} are supported", cells,
                                  kind == GridKind::polar ? nr : nx,
                                  kind == GridKind::polar ? ntheta : ny, kMaxCells));
  if (!std::isfinite(radius_mm) || radius_mm <= 0.0)
    throw OptionError("grid.radius_mm",
                      fmt::format("must be > 0 mm (the mill radius), got {}", radius_mm));
  if (!std::isfinite(length_mm) || length_mm <= 0.0)
    throw OptionError("grid.length_mm",
                      fmt::format("must be > 0 mm (the mill length), got {}", length_mm));
  if (threads > 1024)
    throw OptionError("grid.threads", fmt::format("must be 0..1024, got {}", threads));
  if (!std::isfinite(max_gap_ms) || max_gap_ms <= 0.0)
    throw OptionError("grid.max_gap_ms", fmt::format("must be > 0 ms, got {}", max_gap_ms));
}

GridOptions GridOptions::for_mill(const MillGeometry& mill) {
  mill.validate();
  GridOptions o;
  o.radius_mm = mill.radius_mm();
  o.length_mm = mill.length_mm;
  return o;
}

void BlockOptions::validate() const {
  if (block_ms == 0.0 && count < 1) throw OptionError("blocks.count", "must be >= 1");
  if (!std::isfinite(block_ms) || block_ms < 0.0)
    throw OptionError("blocks.block_ms",
                      fmt::format("must be >= 0 ms (0: use blocks.count), got {}", block_ms));
  if (t_begin_ms && !std::isfinite(*t_begin_ms))
    throw OptionError("blocks.t_begin_ms", "is not finite");
  if (t_end_ms && !std::isfinite(*t_end_ms)) throw OptionError("blocks.t_end_ms", "is not finite");
  if (t_begin_ms && t_end_ms && !(*t_end_ms > *t_begin_ms))
    throw OptionError("blocks.t_end_ms", "must be after blocks.t_begin_ms");
}

// ---------------------------------------------------------------------------------------

CellSums& CellSums::operator+=(const CellSums& o) noexcept {
  w += o.w;
  x += o.x;
  y += o.y;
  vx += o.vx;
  vy += o.vy;
  vz += o.vz;
  vt += o.vt;
  vr += o.vr;
  speed += o.speed;
  omega += o.omega;
  vx2 += o.vx2;
  vy2 += o.vy2;
  vt2 += o.vt2;
  vr2 += o.vr2;
  speed2 += o.speed2;
  omega2 += o.omega2;
  ke += o.ke;
  samples += o.samples;
  passes += o.passes;
  return *this;
}

void CellSums::scale(double s) noexcept {
  for (double* p : {&w, &x, &y, &vx, &vy, &vz, &vt, &vr, &speed, &omega, &vx2, &vy2, &vt2, &vr2,
                    &speed2, &omega2, &ke})
    *p *= s;
}

ClassGrid::ClassGrid(const GridOptions& options) : options_(options) {
  options_.validate();
  const std::size_t n =
      options_.kind == GridKind::polar ? options_.nr * options_.ntheta : options_.nx * options_.ny;
  sums_.assign(n, CellSums{});
}

std::size_t ClassGrid::index(std::size_t ir, std::size_t it) const noexcept {
  return options_.kind == GridKind::polar ? ir * options_.ntheta + it : it * options_.nx + ir;
}

std::optional<std::size_t> ClassGrid::cell_index(double x, double y) const noexcept {
  const double R = options_.radius_mm;
  const double r2 = x * x + y * y;
  if (!(r2 <= R * R)) return std::nullopt;
  if (options_.kind == GridKind::polar) {
    const double r = std::sqrt(r2);
    auto ir = static_cast<std::size_t>(r / R * static_cast<double>(options_.nr));
    ir = std::min(ir, options_.nr - 1);
    const double th = std::atan2(y, x);  // (-pi, pi]
    auto it =
        static_cast<std::size_t>((th + kPi) / (2 * kPi) * static_cast<double>(options_.ntheta));
    it = std::min(it, options_.ntheta - 1);
    return index(ir, it);
  }
  auto ix = static_cast<std::size_t>((x + R) / (2 * R) * static_cast<double>(options_.nx));
  auto iy = static_cast<std::size_t>((y + R) / (2 * R) * static_cast<double>(options_.ny));
  ix = std::min(ix, options_.nx - 1);
  iy = std::min(iy, options_.ny - 1);
  return index(ix, iy);
}

CellGeometry ClassGrid::geometry(std::size_t cell) const {
  if (cell >= sums_.size()) throw std::out_of_range("ClassGrid::geometry: cell out of range");
  CellGeometry g;
  const double R = options_.radius_mm;
  if (options_.kind == GridKind::polar) {
    const std::size_t ir = cell / options_.ntheta, it = cell % options_.ntheta;
    const double dr = R / static_cast<double>(options_.nr);
    const double dth = 2 * kPi / static_cast<double>(options_.ntheta);
    g.r0_mm = dr * static_cast<double>(ir);
    g.r1_mm = g.r0_mm + dr;
    g.theta0 = -kPi + dth * static_cast<double>(it);
    g.theta1 = g.theta0 + dth;
    g.area_mm2 = 0.5 * dth * (g.r1_mm * g.r1_mm - g.r0_mm * g.r0_mm);
    // Centroid of an annular sector: r_c = (2/3)(r1^3 - r0^3)/(r1^2 - r0^2) * sin(a)/a, a = dth/2.
    const double a = 0.5 * dth;
    const double rc = 2.0 / 3.0 * (std::pow(g.r1_mm, 3) - std::pow(g.r0_mm, 3)) /
                      (g.r1_mm * g.r1_mm - g.r0_mm * g.r0_mm) * std::sin(a) / a;
    const double tc = 0.5 * (g.theta0 + g.theta1);
    g.x_mm = rc * std::cos(tc);
    g.y_mm = rc * std::sin(tc);
  } else {
    const std::size_t ix = cell % options_.nx, iy = cell / options_.nx;
    const double dx = 2 * R / static_cast<double>(options_.nx);
    const double dy = 2 * R / static_cast<double>(options_.ny);
    g.x0_mm = -R + dx * static_cast<double>(ix);
    g.x1_mm = g.x0_mm + dx;
    g.y0_mm = -R + dy * static_cast<double>(iy);
    g.y1_mm = g.y0_mm + dy;
    g.area_mm2 = dx * dy;
    g.x_mm = 0.5 * (g.x0_mm + g.x1_mm);
    g.y_mm = 0.5 * (g.y0_mm + g.y1_mm);
  }
  return g;
}

std::vector<CellFace> ClassGrid::faces() const {
  std::vector<CellFace> out;
  const double R = options_.radius_mm;
  if (options_.kind == GridKind::polar) {
    const std::size_t nr = options_.nr, nt = options_.ntheta;
    const double dr = R / static_cast<double>(nr);
    const double dth = 2 * kPi / static_cast<double>(nt);
    for (std::size_t ir = 0; ir < nr; ++ir)
      for (std::size_t it = 0; it < nt; ++it) {
        // Face between sector it and it+1 (at theta1 of it): normal = tangential direction.
        const double th = -kPi + dth * static_cast<double>(it + 1);
        out.push_back({CellFace::Kind::tangential, index(ir, it), index(ir, (it + 1) % nt),
                       -std::sin(th), std::cos(th), dr});
        // Face between ring ir and ir+1 (at r1 of ir): normal = radial direction.
        if (ir + 1 < nr) {
          const double tc = -kPi + dth * (static_cast<double>(it) + 0.5);
          out.push_back({CellFace::Kind::radial, index(ir, it), index(ir + 1, it), std::cos(tc),
                         std::sin(tc), dr * static_cast<double>(ir + 1) * dth});
        }
      }
  } else {
    const std::size_t nx = options_.nx, ny = options_.ny;
    const double dx = 2 * R / static_cast<double>(nx);
    const double dy = 2 * R / static_cast<double>(ny);
    for (std::size_t iy = 0; iy < ny; ++iy)
      for (std::size_t ix = 0; ix < nx; ++ix) {
        if (ix + 1 < nx)
          out.push_back({CellFace::Kind::x, index(ix, iy), index(ix + 1, iy), 1.0, 0.0, dy});
        if (iy + 1 < ny)
          out.push_back({CellFace::Kind::y, index(ix, iy), index(ix, iy + 1), 0.0, 1.0, dx});
      }
  }
  return out;
}

void ClassGrid::add(const ClassGrid& o) {
  const auto& a = options_;
  const auto& b = o.options_;
  const bool same = a.kind == b.kind && a.radius_mm == b.radius_mm && a.length_mm == b.length_mm &&
                    (a.kind == GridKind::polar ? (a.nr == b.nr && a.ntheta == b.ntheta)
                                               : (a.nx == b.nx && a.ny == b.ny)) &&
                    sums_.size() == o.sums_.size();
  if (!same) throw Error("cannot add Eulerian grids of different layouts");
  if (a.weighting != b.weighting)
    throw Error("cannot add Eulerian grids with different tracer weightings");
  for (std::size_t i = 0; i < sums_.size(); ++i) sums_[i] += o.sums_[i];
  add_totals(o.total_weight_, o.outside_weight_, o.observed_s_, o.has_velocity_);
}

void ClassGrid::scale(double s) noexcept {
  for (CellSums& c : sums_) c.scale(s);
  total_weight_ *= s;
  outside_weight_ *= s;
}

void ClassGrid::add_totals(double total, double outside, double observed_s, bool velocity) {
  total_weight_ += total;
  outside_weight_ += outside;
  observed_s_ += observed_s;
  if (total > 0.0) {
    has_velocity_ = (any_input_ ? has_velocity_ : true) && velocity;
    any_input_ = true;
  }
}

double ClassGrid::fraction_outside() const noexcept {
  return total_weight_ > 0.0 ? outside_weight_ / total_weight_ : 0.0;
}

double ClassGrid::occupancy(std::size_t cell) const noexcept {
  return total_weight_ > 0.0 ? sums_[cell].w / total_weight_ : 0.0;
}

CellField ClassGrid::field(std::size_t cell) const {
  if (cell >= sums_.size()) throw std::out_of_range("ClassGrid::field: cell out of range");
  const CellSums& s = sums_[cell];
  CellField f;
  f.samples = s.samples;
  f.passes = s.passes;
  if (!(s.w > 0.0)) return f;
  f.occupied = true;
  f.f = occupancy(cell);
  const double iw = 1.0 / s.w;
  f.x_mm = s.x * iw;
  f.y_mm = s.y * iw;
  f.vx = s.vx * iw;
  f.vy = s.vy * iw;
  f.vz = s.vz * iw;
  f.vt = s.vt * iw;
  f.vr = s.vr * iw;
  f.speed = s.speed * iw;
  f.omega = s.omega * iw;
  auto var = [iw](double s1, double s2) { return std::max(0.0, s2 * iw - (s1 * iw) * (s1 * iw)); };
  f.var_vx = var(s.vx, s.vx2);
  f.var_vy = var(s.vy, s.vy2);
  f.var_vt = var(s.vt, s.vt2);
  f.var_vr = var(s.vr, s.vr2);
  f.var_speed = var(s.speed, s.speed2);
  f.var_omega = var(s.omega, s.omega2);
  return f;
}

// ---------------------------------------------------------------------------------------

namespace {

const std::vector<double>* column(const LocationBatch& b, std::string_view name) {
  const ExtraColumn* c = b.find_extra(name);
  return c ? &c->values : nullptr;
}

}  // namespace

BinnedClass bin_class(const LocationBatch& locs, const GridOptions& options,
                      const BlockOptions& blocks) {
  options.validate();
  blocks.validate();
  const std::size_t n = locs.size();
  const std::vector<double>* tracer = column(locs, "tracer");
  const std::vector<double>* physical = column(locs, "physical_tracer");
  const std::vector<double>* vxc = column(locs, "vx");
  const std::vector<double>* vyc = column(locs, "vy");
  const std::vector<double>* vzc = column(locs, "vz");
  const int nv = (vxc ? 1 : 0) + (vyc ? 1 : 0) + (vzc ? 1 : 0);
  if (nv != 0 && nv != 3) throw Error("Eulerian grid: the locations have only some of vx, vy, vz");
  const bool velocity = nv == 3;

  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t c = 0; c < 4; ++c)
      if (!std::isfinite(locs(i, c)))
        throw Error(fmt::format("Eulerian grid: row {} has a non-finite {}", i,
                                LocationBatch::column_names[c]));
    if (tracer && !std::isfinite((*tracer)[i]))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite tracer id", i));
    if (physical && !std::isfinite((*physical)[i]))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite physical_tracer id", i));
    if (velocity &&
        !(std::isfinite((*vxc)[i]) && std::isfinite((*vyc)[i]) && std::isfinite((*vzc)[i])))
      throw Error(fmt::format("Eulerian grid: row {} has a non-finite velocity", i));
  }

  // Order by (tracer, time); stable so equal times keep file order.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  auto tr = [&](std::size_t i) { return tracer ? (*tracer)[i] : 0.0; };
  auto before = [&](std::size_t a, std::size_t b) {
    const double ta = tr(a), tb = tr(b);
    if (ta != tb) return ta < tb;
    return locs(a, LocationBatch::t) < locs(b, LocationBatch::t);
  };
  // Trajectory files are usually already ordered by tracer and time: skip the sort then.
  bool sorted = true;
  for (std::size_t i = 1; i < n && sorted; ++i) sorted = !before(i, i - 1);
  if (!sorted) std::stable_sort(order.begin(), order.end(), before);

  // The time line and its blocks.
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  for (std::size_t i = 0; i < n; ++i) {
    t0 = std::min(t0, locs(i, LocationBatch::t));
    t1 = std::max(t1, locs(i, LocationBatch::t));
  }
  if (blocks.t_begin_ms) t0 = *blocks.t_begin_ms;
  if (blocks.t_end_ms) t1 = *blocks.t_end_ms;
  if (n == 0 || !(t1 > t0))
    throw Error("Eulerian grid: no time line (fewer than two distinct sample times)");
  std::size_t nb;
  double bl;
  if (blocks.block_ms > 0.0) {
    const double q = (t1 - t0) / blocks.block_ms;
    nb = static_cast<std::size_t>(std::floor(q));
    if (q - static_cast<double>(nb) >= 0.5 || nb == 0) ++nb;  // keep a partial block of >= half
    bl = blocks.block_ms;
  } else {
    nb = blocks.count;
    bl = (t1 - t0) / static_cast<double>(nb);
  }
  if (nb > 100000)
    throw OptionError(blocks.block_ms > 0.0 ? "blocks.block_ms" : "blocks.count",
                      fmt::format("gives {} time blocks; at most 100000 are supported", nb));
  {
    // Cells, blocks and threads are each bounded, but not their product: one CellSums per
    // cell per block (and per block again in each extra thread's copy) must fit.
    const std::size_t cells =
        options.kind == GridKind::polar ? options.nr * options.ntheta : options.nx * options.ny;
    std::size_t th =
        options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
    th = std::min(th, std::max<std::size_t>(1, n / 65536));
    const double bytes = static_cast<double>(cells) *
                         (static_cast<double>(nb) * static_cast<double>(th) + 1.0) *
                         static_cast<double>(sizeof(CellSums));
    if (bytes > kMaxGridBytes)
      throw OptionError(blocks.block_ms > 0.0 ? "blocks.block_ms" : "blocks.count",
                        grid_memory_message(cells, nb, th, bytes));
  }
  const double t_end = std::min(t1, t0 + bl * static_cast<double>(nb));

  BinnedClass out;
  out.t_begin_ms = t0;
  out.t_end_ms = t_end;
  out.block_ms = bl;
  out.blocks.assign(nb, ClassGrid(options));
  out.total = ClassGrid(options);

  const double halfL = 0.5 * options.length_mm, gap = options.max_gap_ms;
  const double r2_min = 1e-18 * options.radius_mm * options.radius_mm;  // on the axis: no direction
  const std::size_t ncells = out.total.cell_count();

  // Time weight (ms) of the k-th sample of the tracer occupying order[first, last), and
  // whether the interval before it is a gap. Intervals longer than max_gap count nothing.
  auto weight = [&](std::size_t k, std::size_t first, std::size_t last, bool& after_gap) {
    const double t = locs(order[k], LocationBatch::t);
    const double dp = k > first ? t - locs(order[k - 1], LocationBatch::t) : gap + 1.0;
    const double dn = k + 1 < last ? locs(order[k + 1], LocationBatch::t) - t : gap + 1.0;
    after_gap = !(dp <= gap);
    return 0.5 * (dp <= gap ? dp : 0.0) + 0.5 * (dn <= gap ? dn : 0.0);
  };
  auto block_of = [&](double t) {
    return std::min(static_cast<std::size_t>((t - t0) / bl), nb - 1);
  };

  // Pass 1 (serial, cheap): each tracer's time per block, for equal weighting and the
  // block totals. Equal weighting normalises by the PHYSICAL tracer's whole time: the
  // fragments of one tracer (tracker ids sharing one `physical_tracer`) are pieces of one
  // time line, weighted by their observed time, never averaged as if they were tracers.
  struct Run {
    std::size_t first, last;
    double unit;  // weight per ms; 0 if the tracer has no usable time
  };
  std::vector<Run> runs;
  std::vector<double> run_ms, run_physical;
  std::map<double, double> physical_ms;  // physical id -> its observed time (ms)
  for (std::size_t first = 0; first < n;) {
    std::size_t last = first;
    while (last < n && tr(order[last]) == tr(order[first])) ++last;
    ++out.tracers;
    const double pid = physical ? (*physical)[order[first]] : tr(order[first]);
    double tracer_ms = 0.0;
    for (std::size_t k = first; k < last; ++k) {
      if (physical && (*physical)[order[k]] != pid)
        throw Error(
            fmt::format("Eulerian grid: rows of tracer {} belong to physical tracers {} and "
                        "{}; a fragment is a piece of one tracer",
                        tr(order[first]), pid, (*physical)[order[k]]));
      bool after_gap;
      const double w = weight(k, first, last, after_gap);
      const double t = locs(order[k], LocationBatch::t);
      if (!(w > 0.0) || t < t0 || t > t_end) {
        ++out.samples_ignored;
        continue;
      }
      ++out.samples_used;
      tracer_ms += w;
    }
    physical_ms[pid] += tracer_ms;
    runs.push_back({first, last, 0.0});
    run_ms.push_back(tracer_ms);
    run_physical.push_back(pid);
    first = last;
  }
  for (const auto& [pid, ms] : physical_ms)
    if (ms > 0.0) ++out.physical_tracers;
  std::vector<double> block_total(nb, 0.0), block_observed(nb, 0.0);
  for (std::size_t r = 0; r < runs.size(); ++r) {
    // Equal tracer weighting: divide by the physical tracer's whole time in this call, so
    // the total grid is the plain average over physical tracers of their time fractions
    // and each block holds its share of it.
    if (!(run_ms[r] > 0.0)) continue;
    const double pms = physical_ms[run_physical[r]];
    const double unit = options.weighting == TracerWeighting::equal ? 1.0 / pms : 1e-3;
    runs[r].unit = unit;
    for (std::size_t k = runs[r].first; k < runs[r].last; ++k) {
      bool after_gap;
      const double w = weight(k, runs[r].first, runs[r].last, after_gap);
      const double t = locs(order[k], LocationBatch::t);
      if (!(w > 0.0) || t < t0 || t > t_end) continue;
      block_total[block_of(t)] += w * unit;
      block_observed[block_of(t)] += w * 1e-3;
    }
  }

  // Pass 2: accumulate order[a, b) into per-block sums (nb x ncells) and outside weights.
  // `sums[block]` points at ncells CellSums.
  auto accumulate = [&](std::size_t a, std::size_t b, const std::vector<CellSums*>& sums,
                        std::vector<double>& outside) {
    // The run holding a.
    std::size_t r = static_cast<std::size_t>(
        std::upper_bound(runs.begin(), runs.end(), a,
                         [](std::size_t k, const Run& run) { return k < run.first; }) -
        runs.begin() - 1);
    struct State {
      bool valid = false, inside = false, after_gap = false;
      double w = 0.0;
      std::size_t block = 0, cell = 0;
    };
    auto classify = [&](std::size_t k, const Run& run) {
      State st;
      const double wms = weight(k, run.first, run.last, st.after_gap);
      const double t = locs(order[k], LocationBatch::t);
      if (!(wms > 0.0) || t < t0 || t > t_end || run.unit == 0.0) return st;
      st.valid = true;
      st.w = wms * run.unit;
      st.block = block_of(t);
      const std::size_t row = order[k];
      if (std::abs(locs(row, LocationBatch::z)) <= halfL) {
        const auto c =
            out.total.cell_index(locs(row, LocationBatch::x), locs(row, LocationBatch::y));
        if (c) {
          st.inside = true;
          st.cell = *c;
        }
      }
      return st;
    };
    State prev;
    if (a > runs[r].first) prev = classify(a - 1, runs[r]);
    for (std::size_t k = a; k < b; ++k) {
      while (k >= runs[r].last) {
        ++r;
        prev = State{};
      }
      const State st = classify(k, runs[r]);
      const State before_k = prev;
      prev = st;
      if (!st.valid) continue;
      if (!st.inside) {
        outside[st.block] += st.w;
        continue;
      }
      const bool enters =
          st.after_gap || !before_k.valid || !before_k.inside || before_k.cell != st.cell;
      const std::size_t row = order[k];
      const double w = st.w;
      const double X = locs(row, LocationBatch::x), Y = locs(row, LocationBatch::y);
      CellSums& c = sums[st.block][st.cell];
      c.w += w;
      c.x += w * X;
      c.y += w * Y;
      ++c.samples;
      if (enters) ++c.passes;
      if (velocity) {
        const double vx = (*vxc)[row], vy = (*vyc)[row], vz = (*vzc)[row];
        const double r2 = X * X + Y * Y;
        double vt = 0.0, vr = 0.0, om = 0.0;
        if (r2 > r2_min) {
          const double inv_r = 1.0 / std::sqrt(r2);
          const double cross = X * vy - Y * vx;
          vt = cross * inv_r;
          vr = (X * vx + Y * vy) * inv_r;
          om = cross * inv_r * inv_r * 1e3;  // (mm/ms)/mm = 1/ms -> rad/s
        }
        const double v2 = vx * vx + vy * vy + vz * vz;
        const double sp = std::sqrt(v2);
        c.vx += w * vx;
        c.vy += w * vy;
        c.vz += w * vz;
        c.vt += w * vt;
        c.vr += w * vr;
        c.speed += w * sp;
        c.omega += w * om;
        c.vx2 += w * vx * vx;
        c.vy2 += w * vy * vy;
        c.vt2 += w * vt * vt;
        c.vr2 += w * vr * vr;
        c.speed2 += w * v2;
        c.omega2 += w * om * om;
        c.ke += w * 0.5 * v2;
      }
    }
  };

  std::size_t threads = resolve_threads(options.threads);
  threads = std::min(threads, std::max<std::size_t>(1, n / 65536));  // small inputs: one thread
  // Part j of the rows accumulates into dst[j] (part 0 straight into the result); the parts
  // are then summed in part order.
  std::vector<std::vector<CellSums>> local(threads - 1, std::vector<CellSums>(nb * ncells));
  std::vector<std::vector<CellSums*>> dst(threads, std::vector<CellSums*>(nb));
  for (std::size_t k = 0; k < nb; ++k) {
    dst[0][k] = out.blocks[k].sums().data();
    for (std::size_t j = 1; j < threads; ++j) dst[j][k] = local[j - 1].data() + k * ncells;
  }
  std::vector<std::vector<double>> local_out(threads, std::vector<double>(nb, 0.0));
  if (n > 0)
    parallel_for(threads, threads, [&](std::size_t j, std::size_t) {
      accumulate(n * j / threads, n * (j + 1) / threads, dst[j], local_out[j]);
    });
  for (std::size_t k = 0; k < nb; ++k) {
    double outside = 0.0;
    for (std::size_t j = 0; j < threads; ++j) {
      if (j > 0)
        for (std::size_t i = 0; i < ncells; ++i) dst[0][k][i] += dst[j][k][i];
      outside += local_out[j][k];
    }
    if (block_total[k] > 0.0)
      out.blocks[k].add_totals(block_total[k], outside, block_observed[k], velocity);
  }
  if (out.samples_used == 0)
    throw Error(
        "Eulerian grid: no usable samples (every sample is isolated by gaps longer than "
        "grid.max_gap_ms or outside the time line)");
  for (const ClassGrid& g : out.blocks) out.total.add(g);
  // Every sample outside the mill: the mill's centre or axis is not in the data's frame
  // (or its units); the fields would be empty and every power 0 W without a word.
  if (out.total.total_weight() > 0.0 && !(out.total.fraction_outside() < 1.0))
    throw Error(fmt::format(
        "Eulerian grid: every sample lies outside the mill (radius {} mm, length {} mm about "
        "its axis): are the mill's centre and axis in the frame and units of the data?",
        options.radius_mm, options.length_mm));
  return out;
}

ClassGrid charge_grid(std::span<const ClassGrid* const> grids, std::span<const double> masses) {
  if (grids.empty()) throw Error("charge grid: no classes");
  if (grids.size() != masses.size()) throw Error("charge grid: one mass per class is needed");
  ClassGrid out(grids[0]->options());
  for (std::size_t k = 0; k < grids.size(); ++k) {
    if (!std::isfinite(masses[k]) || masses[k] <= 0.0)
      throw OptionError(fmt::format("classes[{}].mass_kg", k), "must be > 0 kg");
    if (!(grids[k]->total_weight() > 0.0))
      throw Error(fmt::format("charge grid: class {} has an empty grid", k));
    ClassGrid g = *grids[k];
    g.scale(masses[k] / g.total_weight());  // W_total becomes M_k (kg)
    out.add(g);
  }
  return out;
}

}  // namespace peptflow::grid
