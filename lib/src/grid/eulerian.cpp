// Time-weighted Eulerian binning; see eulerian.hpp for the definitions.
#include "peptflow/grid/eulerian.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

#include "peptflow/core/error.hpp"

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

// bin_class: grid/bin.cpp.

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
