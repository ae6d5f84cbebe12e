#include "peptflow/report/svg.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <utility>

namespace peptflow::report {

namespace {

constexpr std::array<const char*, 10> kPalette{"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                               "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
                                               "#bcbd22", "#17becf"};

struct Rgb {
  double r, g, b;
};

Rgb lerp(const Rgb& a, const Rgb& b, double t) {
  return {a.r + (b.r - a.r) * t, a.g + (b.g - a.g) * t, a.b + (b.b - a.b) * t};
}

/// Piecewise-linear colour map through evenly spaced control points; t in [0, 1].
std::string colour_at(double t, bool diverging) {
  static constexpr std::array<Rgb, 9> viridis{{{68, 1, 84},
                                               {72, 40, 120},
                                               {62, 74, 137},
                                               {49, 104, 142},
                                               {38, 130, 142},
                                               {31, 158, 137},
                                               {53, 183, 121},
                                               {110, 206, 88},
                                               {253, 231, 37}}};
  static constexpr std::array<Rgb, 5> bwr{
      {{33, 102, 172}, {146, 197, 222}, {247, 247, 247}, {244, 165, 130}, {178, 24, 43}}};
  t = std::clamp(t, 0.0, 1.0);
  auto pick = [t](const auto& pts) {
    const double s = t * static_cast<double>(pts.size() - 1);
    const auto i = std::min(static_cast<std::size_t>(s), pts.size() - 2);
    return lerp(pts[i], pts[i + 1], s - static_cast<double>(i));
  };
  const Rgb c = diverging ? pick(bwr) : pick(viridis);
  return fmt::format("#{:02x}{:02x}{:02x}", static_cast<int>(std::lround(c.r)),
                     static_cast<int>(std::lround(c.g)), static_cast<int>(std::lround(c.b)));
}

std::string fmt_tick(double v) {
  if (v == 0) return "0";
  const double a = std::abs(v);
  if (a >= 1e5 || a < 1e-3) return fmt::format("{:.3g}", v);
  return fmt::format("{:.6g}", v);
}

struct Axis {
  double lo, hi;
  bool log;
  double px0, px1;  // pixel positions of lo and hi
  double map(double v) const {
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    const double w = log ? std::log10(v) : v;
    return px0 + (w - a) / (b - a) * (px1 - px0);
  }
  bool usable(double v) const { return std::isfinite(v) && (!log || v > 0); }
};

void widen(double& lo, double& hi, bool log) {
  if (!(lo < hi)) {
    const double pad = lo == 0 ? 1 : std::abs(lo) * 0.1;
    if (log) {
      lo /= 2, hi *= 2;
    } else {
      lo -= pad, hi += pad;
    }
  }
}

std::vector<double> log_ticks(double lo, double hi) {
  std::vector<double> t;
  const int a = static_cast<int>(std::floor(std::log10(lo))),
            b = static_cast<int>(std::ceil(std::log10(hi)));
  const double decades = std::log10(hi / lo);
  const std::vector<double> mantissas = decades < 1.2
                                            ? std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}
                                        : decades <= 2.5 ? std::vector<double>{1, 2, 5}
                                                         : std::vector<double>{1};
  for (int e = a; e <= b; ++e)
    for (double m : mantissas) {
      const double v = m * std::pow(10.0, e);
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) t.push_back(v);
    }
  return t;
}

}  // namespace

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out.push_back(c);
    }
  }
  return out;
}

std::vector<double> nice_ticks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || target < 1) return {};
  if (hi < lo) std::swap(lo, hi);
  if (hi == lo) return {lo};
  const double raw = (hi - lo) / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  // The 1-2-5 step nearest to the raw step (in ratio), so the count is near `target`.
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (std::abs(std::log(m * mag / raw)) < std::abs(std::log(step / raw))) step = m * mag;
  std::vector<double> ticks;
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  return ticks;
}

namespace {

/// The plot's axes: the data's range (error bars included), the options' fixed ends, a
/// little headroom so that no point sits on the frame. `has_data` is false for no point.
struct PlotAxes {
  Axis x, y;
  bool has_data = false;
};

PlotAxes plot_axes(const std::vector<Series>& series, const PlotOptions& o, double left,
                   double right, double top, double bottom) {
  const double w = o.width, h = o.height;
  double xlo = std::numeric_limits<double>::infinity(), xhi = -xlo, ylo = xlo, yhi = -xlo;
  for (const auto& s : series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double e = i < s.yerr.size() && std::isfinite(s.yerr[i]) ? std::abs(s.yerr[i]) : 0.0;
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i]) || (o.log_x && s.x[i] <= 0) ||
          (o.log_y && s.y[i] <= 0))
        continue;
      xlo = std::min(xlo, s.x[i]), xhi = std::max(xhi, s.x[i]);
      ylo = std::min(ylo, (o.log_y && s.y[i] - e <= 0) ? s.y[i] : s.y[i] - e),
      yhi = std::max(yhi, s.y[i] + e);
    }
  const bool has_data = xlo <= xhi;
  if (!has_data)
    xlo = o.log_x ? 1 : 0, xhi = o.log_x ? 10 : 1, ylo = o.log_y ? 1 : 0, yhi = o.log_y ? 10 : 1;
  if (o.x_min) xlo = *o.x_min;
  if (o.x_max) xhi = *o.x_max;
  if (o.y_min) ylo = *o.y_min;
  if (o.y_max) yhi = *o.y_max;
  widen(xlo, xhi, o.log_x);
  widen(ylo, yhi, o.log_y);
  auto pad = [](double& lo, double& hi, bool log, bool fixed_lo, bool fixed_hi) {
    if (log) {
      const double f = std::pow(hi / lo, 0.06);
      if (!fixed_lo) lo /= f;
      if (!fixed_hi) hi *= f;
    } else {
      const double d = 0.05 * (hi - lo);
      if (!fixed_lo) lo -= d;
      if (!fixed_hi) hi += d;
    }
  };
  pad(xlo, xhi, o.log_x, o.x_min.has_value(), o.x_max.has_value());
  pad(ylo, yhi, o.log_y, o.y_min.has_value(), o.y_max.has_value());
  return {Axis{xlo, xhi, o.log_x, left, w - right}, Axis{ylo, yhi, o.log_y, h - bottom, top},
          has_data};
}

/// The grid lines with their tick labels, the frame and the axis labels.
std::string plot_frame_svg(const PlotAxes& axes, const PlotOptions& o, double left, double right,
                           double top, double bottom) {
  const double w = o.width, h = o.height;
  const Axis &ax = axes.x, &ay = axes.y;
  std::string svg;
  const auto xt = o.log_x ? log_ticks(ax.lo, ax.hi) : nice_ticks(ax.lo, ax.hi, 6);
  const auto yt = o.log_y ? log_ticks(ay.lo, ay.hi) : nice_ticks(ay.lo, ay.hi, 6);
  for (double t : xt) {
    const double px = ax.map(t);
    svg += fmt::format(
        "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#e0e0e0\"/>"
        "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4}</text>\n",
        px, top, h - bottom, h - bottom + 16, fmt_tick(t));
  }
  for (double t : yt) {
    const double py = ay.map(t);
    svg += fmt::format(
        "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#e0e0e0\"/>"
        "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
        left, py, w - right, left - 6, py + 4, fmt_tick(t));
  }
  svg += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#000000\"/>\n",
      left, top, w - left - right, h - top - bottom);
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n",
                     (left + w - right) / 2, h - 12, xml_escape(o.x_label));
  svg += fmt::format(
      "<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
      (top + h - bottom) / 2, xml_escape(o.y_label));
  if (!axes.has_data)
    svg += fmt::format(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"#888888\">no data</text>\n",
        (left + w - right) / 2, (top + h - bottom) / 2);
  return svg;
}

/// One series, clipped to the plot: its line, error bars, markers and point labels.
std::string series_svg(const Series& s, const std::string& colour, const PlotAxes& axes,
                       const PlotOptions& o) {
  const Axis &ax = axes.x, &ay = axes.y;
  std::string svg =
      fmt::format("<g class=\"series\" clip-path=\"url(#clip{}x{})\">\n", o.width, o.height);
  std::string path;
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    if (!ax.usable(s.x[i]) || !ay.usable(s.y[i])) {
      if (!path.empty() && path.back() != 'M') path += " ";
      continue;
    }
    const double px = ax.map(s.x[i]), py = ay.map(s.y[i]);
    path +=
        fmt::format("{}{:.2f},{:.2f} ",
                    path.empty() || path.back() == ' ' ? (path.empty() ? "M" : "L") : "L", px, py);
    if (i < s.yerr.size() && std::isfinite(s.yerr[i]) && s.yerr[i] > 0) {
      const double e = std::abs(s.yerr[i]);
      const double lo = o.log_y && s.y[i] - e <= 0 ? ay.lo : s.y[i] - e;
      const double p0 = ay.map(lo), p1 = ay.map(s.y[i] + e);
      svg += fmt::format(
          "<path d=\"M{0:.2f},{1:.2f}V{2:.2f}M{3:.2f},{1:.2f}h8M{3:.2f},{2:.2f}h8\" "
          "stroke=\"{4}\" fill=\"none\"/>\n",
          px, p0, p1, px - 4, colour);
    }
    if (s.style != Series::Style::line)
      svg += fmt::format("<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"3\" fill=\"{}\"/>\n", px, py,
                         colour);
    if (i < s.point_labels.size() && !s.point_labels[i].empty())
      svg += fmt::format("<text x=\"{:.2f}\" y=\"{:.2f}\" font-size=\"10\" fill=\"{}\">{}</text>\n",
                         px + 5, py - 5, colour, xml_escape(s.point_labels[i]));
  }
  if (s.style != Series::Style::markers && !path.empty())
    svg += fmt::format("<path d=\"{}\" stroke=\"{}\" stroke-width=\"1.6\" fill=\"none\"{}/>\n",
                       path, colour, s.dashed ? " stroke-dasharray=\"6,4\"" : "");
  return svg + "</g>\n";
}

}  // namespace

std::string xy_plot_svg(const std::vector<Series>& series, const PlotOptions& o) {
  const double left = 72, right = 20, top = o.title.empty() ? 20 : 40, bottom = 52;
  const double w = o.width, h = o.height;
  const PlotAxes axes = plot_axes(series, o, left, right, top, bottom);
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} "
      "{1}\" "
      "font-family=\"sans-serif\" font-size=\"12\" class=\"peptflow-plot\">\n"
      "<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n",
      o.width, o.height);
  if (!o.title.empty())
    svg += fmt::format(
        "<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\" "
        "font-weight=\"bold\">{}</text>\n",
        w / 2, xml_escape(o.title));
  svg += plot_frame_svg(axes, o, left, right, top, bottom);
  svg += fmt::format(
      "<clipPath id=\"clip{0}x{1}\"><rect x=\"{2}\" y=\"{3}\" width=\"{4}\" "
      "height=\"{5}\"/></clipPath>\n",
      o.width, o.height, left, top, w - left - right, h - top - bottom);
  std::size_t k = 0;
  double legend_y = top + 14;
  for (const auto& s : series) {
    const std::string colour = s.colour.empty() ? kPalette[k % kPalette.size()] : s.colour;
    ++k;
    svg += series_svg(s, colour, axes, o);
    if (!s.label.empty()) {
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"{3}\" "
          "stroke-width=\"2\"{4}/>"
          "<text x=\"{5}\" y=\"{6:.1f}\">{7}</text>\n",
          left + 10, legend_y, left + 30, colour, s.dashed ? " stroke-dasharray=\"6,4\"" : "",
          left + 36, legend_y + 4, xml_escape(s.label));
      legend_y += 16;
    }
  }
  svg += "</svg>\n";
  return svg;
}

namespace {

/// The square plot of a cell map, equal scales in x and y: data units to pixels.
struct MapFrame {
  double left = 0, top = 0, size = 0;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  double span = 1;   ///< data units across the plot
  double scale = 1;  ///< pixels per unit
  double px(double x) const { return left + (x - xmin) / span * size; }
  double py(double y) const { return top + (ymax - y) / span * size; }
};

MapFrame map_frame(const CellMap& map, const MapOptions& o, double left, double top) {
  const std::size_t n1 = map.edges1.size() > 1 ? map.edges1.size() - 1 : 0;
  const std::size_t n2 = map.edges2.size() > 1 ? map.edges2.size() - 1 : 0;
  MapFrame f;
  f.left = left, f.top = top, f.size = o.size;
  double &xmin = f.xmin, &xmax = f.xmax, &ymin = f.ymin, &ymax = f.ymax;
  if (map.kind == CellMap::Kind::polar) {
    const double r = std::max(n1 ? map.edges1.back() : 1.0, o.circle_radius.value_or(0.0));
    xmin = ymin = -r, xmax = ymax = r;
  } else {
    xmin = n1 ? map.edges1.front() : 0, xmax = n1 ? map.edges1.back() : 1;
    ymin = n2 ? map.edges2.front() : 0, ymax = n2 ? map.edges2.back() : 1;
    if (o.circle_radius) {
      xmin = std::min(xmin, -*o.circle_radius), xmax = std::max(xmax, *o.circle_radius);
      ymin = std::min(ymin, -*o.circle_radius), ymax = std::max(ymax, *o.circle_radius);
    }
    const double span = std::max(xmax - xmin, ymax - ymin);
    const double cx = (xmin + xmax) / 2, cy = (ymin + ymax) / 2;
    xmin = cx - span / 2, xmax = cx + span / 2, ymin = cy - span / 2, ymax = cy + span / 2;
  }
  f.span = xmax - xmin > 0 ? xmax - xmin : 1;
  f.scale = f.size / f.span;
  return f;
}

/// The colour scale's [lo, hi]: the finite values shown, symmetric when diverging, then the
/// options' fixed ends.
std::pair<double, double> value_range(const CellMap& map, const MapOptions& o) {
  double vlo = std::numeric_limits<double>::infinity(), vhi = -vlo;
  for (std::size_t c = 0; c < map.values.size(); ++c)
    if ((map.has_value.empty() || map.has_value[c]) && std::isfinite(map.values[c]))
      vlo = std::min(vlo, map.values[c]), vhi = std::max(vhi, map.values[c]);
  if (!(vlo <= vhi)) vlo = 0, vhi = 1;
  if (o.diverging) {
    const double m = std::max(std::abs(vlo), std::abs(vhi));
    vlo = -m, vhi = m;
  }
  if (o.v_min) vlo = *o.v_min;
  if (o.v_max) vhi = *o.v_max;
  if (!(vlo < vhi)) vhi = vlo + 1;
  return {vlo, vhi};
}

/// An annular sector [r0, r1] x [t0, t1]; theta increases counter-clockwise on screen (y is
/// flipped), which is SVG's negative sweep direction. Sectors of a full turn are drawn in
/// two halves.
std::string sector_svg(const MapFrame& f, double r0, double r1, double t0, double t1,
                       const std::string& fill) {
  std::string svg;
  const double scale = f.scale;
  const int pieces = t1 - t0 > std::numbers::pi * 1.999 ? 2 : 1;
  for (int p = 0; p < pieces; ++p) {
    const double a0 = t0 + (t1 - t0) * p / pieces, a1 = t0 + (t1 - t0) * (p + 1) / pieces;
    const int large = a1 - a0 > std::numbers::pi ? 1 : 0;
    std::string d = fmt::format(
        "M{:.2f},{:.2f}L{:.2f},{:.2f}A{:.2f},{:.2f} 0 {} 0 {:.2f},{:.2f}", f.px(r0 * std::cos(a0)),
        f.py(r0 * std::sin(a0)), f.px(r1 * std::cos(a0)), f.py(r1 * std::sin(a0)), r1 * scale,
        r1 * scale, large, f.px(r1 * std::cos(a1)), f.py(r1 * std::sin(a1)));
    if (r0 > 0)
      d += fmt::format("L{:.2f},{:.2f}A{:.2f},{:.2f} 0 {} 1 {:.2f},{:.2f}", f.px(r0 * std::cos(a1)),
                       f.py(r0 * std::sin(a1)), r0 * scale, r0 * scale, large,
                       f.px(r0 * std::cos(a0)), f.py(r0 * std::sin(a0)));
    svg += fmt::format("<path d=\"{}Z\" fill=\"{}\" stroke=\"{}\" stroke-width=\"0.3\"/>\n", d,
                       fill, fill);
  }
  return svg;
}

/// Every cell with a finite value, coloured on [vlo, vhi].
std::string cells_svg(const CellMap& map, const MapFrame& f, double vlo, double vhi,
                      bool diverging) {
  const std::size_t n1 = map.edges1.size() > 1 ? map.edges1.size() - 1 : 0;
  const std::size_t n2 = map.edges2.size() > 1 ? map.edges2.size() - 1 : 0;
  std::string svg = "<g class=\"cells\" stroke=\"none\">\n";
  for (std::size_t i = 0; i < n1; ++i)
    for (std::size_t j = 0; j < n2; ++j) {
      const std::size_t c = i * n2 + j;
      if (c >= map.values.size() || (!map.has_value.empty() && !map.has_value[c]) ||
          !std::isfinite(map.values[c]))
        continue;
      const std::string fill = colour_at((map.values[c] - vlo) / (vhi - vlo), diverging);
      if (map.kind == CellMap::Kind::polar) {
        svg +=
            sector_svg(f, map.edges1[i], map.edges1[i + 1], map.edges2[j], map.edges2[j + 1], fill);
        continue;
      }
      svg += fmt::format(
          "<rect x=\"{:.2f}\" y=\"{:.2f}\" width=\"{:.2f}\" height=\"{:.2f}\" fill=\"{}\"/>\n",
          f.px(map.edges1[i]), f.py(map.edges2[j + 1]),
          (map.edges1[i + 1] - map.edges1[i]) * f.scale,
          (map.edges2[j + 1] - map.edges2[j]) * f.scale, fill);
    }
  return svg + "</g>\n";
}

/// The mill circle, the frame, its ticks and the axis labels.
std::string map_axes_svg(const MapFrame& f, const MapOptions& o) {
  std::string svg;
  const double left = f.left, top = f.top, size = f.size;
  if (o.circle_radius)
    svg += fmt::format(
        "<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"{:.2f}\" fill=\"none\" stroke=\"#000000\" "
        "stroke-width=\"1.5\"/>\n",
        f.px(0), f.py(0), *o.circle_radius * f.scale);
  svg += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#999999\"/>\n",
      left, top, size, size);
  for (double t : nice_ticks(f.xmin, f.xmax, 5))
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"middle\">{}</text>\n",
                       f.px(t), top + size + 16, fmt_tick(t));
  for (double t : nice_ticks(f.ymin, f.ymax, 5))
    svg += fmt::format("<text x=\"{:.1f}\" y=\"{:.1f}\" text-anchor=\"end\">{}</text>\n", left - 6,
                       f.py(t) + 4, fmt_tick(t));
  svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", left + size / 2,
                     top + size + 36, xml_escape(o.x_label));
  svg += fmt::format(
      "<text transform=\"translate(16,{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
      top + size / 2, xml_escape(o.y_label));
  return svg;
}

/// Arrows from (x, y) along (u, v) * arrow_scale.
std::string arrows_svg(const Overlay& ov, const MapFrame& f) {
  std::string svg;
  const std::size_t n = std::min(ov.x.size(), ov.y.size());
  for (std::size_t i = 0; i < n && i < ov.u.size() && i < ov.v.size(); ++i) {
    if (!std::isfinite(ov.x[i]) || !std::isfinite(ov.y[i]) || !std::isfinite(ov.u[i]) ||
        !std::isfinite(ov.v[i]))
      continue;
    const double x0 = f.px(ov.x[i]), y0 = f.py(ov.y[i]);
    const double dx = ov.u[i] * ov.arrow_scale * f.scale, dy = -ov.v[i] * ov.arrow_scale * f.scale;
    const double len = std::hypot(dx, dy);
    if (len < 0.5) continue;
    const double ux = dx / len, uy = dy / len, head = std::min(4.0, len * 0.4);
    svg += fmt::format(
        "<path d=\"M{:.2f},{:.2f}L{:.2f},{:.2f}M{:.2f},{:.2f}L{:.2f},{:.2f}L{:.2f},{:.2f}\" "
        "stroke=\"{}\" "
        "fill=\"none\" stroke-width=\"1\"/>\n",
        x0, y0, x0 + dx, y0 + dy, x0 + dx - head * (ux - uy * 0.5),
        y0 + dy - head * (uy + ux * 0.5), x0 + dx, y0 + dy, x0 + dx - head * (ux + uy * 0.5),
        y0 + dy - head * (uy - ux * 0.5), ov.colour);
  }
  return svg;
}

/// The overlays (lines, points, arrows), each with its legend entry.
std::string overlays_svg(const std::vector<Overlay>& overlays, const MapFrame& f) {
  std::string svg;
  double legend_y = f.top + 14;
  for (const auto& ov : overlays) {
    svg += "<g class=\"overlay\">\n";
    const std::size_t n = std::min(ov.x.size(), ov.y.size());
    if (ov.kind == Overlay::Kind::polyline || ov.kind == Overlay::Kind::closed) {
      std::string d;
      for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(ov.x[i]) || !std::isfinite(ov.y[i])) continue;
        d += fmt::format("{}{:.2f},{:.2f}", d.empty() ? "M" : "L", f.px(ov.x[i]), f.py(ov.y[i]));
      }
      if (!d.empty())
        svg += fmt::format("<path d=\"{}{}\" stroke=\"{}\" stroke-width=\"2\" fill=\"none\"/>\n", d,
                           ov.kind == Overlay::Kind::closed ? "Z" : "", ov.colour);
    } else if (ov.kind == Overlay::Kind::points) {
      for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite(ov.x[i]) && std::isfinite(ov.y[i]))
          svg += fmt::format(
              "<circle cx=\"{:.2f}\" cy=\"{:.2f}\" r=\"5\" fill=\"{}\" stroke=\"#ffffff\"/>\n",
              f.px(ov.x[i]), f.py(ov.y[i]), ov.colour);
    } else {
      svg += arrows_svg(ov, f);
    }
    if (!ov.label.empty()) {
      svg += fmt::format(
          "<rect x=\"{}\" y=\"{:.1f}\" width=\"10\" height=\"10\" fill=\"{}\"/>"
          "<text x=\"{}\" y=\"{:.1f}\">{}</text>\n",
          f.left + 8, legend_y - 9, ov.colour, f.left + 22, legend_y, xml_escape(ov.label));
      legend_y += 15;
    }
    svg += "</g>\n";
  }
  return svg;
}

/// The colour bar right of the plot, its ticks and the value label (at x = w - 6).
std::string colour_bar_svg(const MapFrame& f, double vlo, double vhi, const MapOptions& o,
                           double w) {
  std::string svg;
  const double top = f.top, size = f.size;
  const double bx = f.left + size + 18, bw = 16;
  const int steps = 64;
  for (int s = 0; s < steps; ++s) {
    const double t = (s + 0.5) / steps;
    svg += fmt::format("<rect x=\"{}\" y=\"{:.2f}\" width=\"{}\" height=\"{:.2f}\" fill=\"{}\"/>\n",
                       bx, top + size * (1 - (s + 1.0) / steps), bw, size / steps + 0.5,
                       colour_at(t, o.diverging));
  }
  svg += fmt::format(
      "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#000000\"/>\n", bx,
      top, bw, size);
  for (double t : nice_ticks(vlo, vhi, 5)) {
    const double y = top + size * (1 - (t - vlo) / (vhi - vlo));
    svg += fmt::format("<text x=\"{}\" y=\"{:.1f}\">{}</text>\n", bx + bw + 4, y + 4, fmt_tick(t));
  }
  svg += fmt::format(
      "<text transform=\"translate({},{}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n", w - 6,
      top + size / 2, xml_escape(o.value_label));
  return svg;
}

}  // namespace

std::string cell_map_svg(const CellMap& map, const std::vector<Overlay>& overlays,
                         const MapOptions& o) {
  const double left = 60, top = o.title.empty() ? 16 : 36, size = o.size, bar = 90;
  const double w = left + size + bar, h = top + size + 46;
  const MapFrame f = map_frame(map, o, left, top);
  const auto [vlo, vhi] = value_range(map, o);
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} "
      "{1}\" "
      "font-family=\"sans-serif\" font-size=\"12\" class=\"peptflow-map\">\n"
      "<rect x=\"0\" y=\"0\" width=\"{0}\" height=\"{1}\" fill=\"#ffffff\"/>\n",
      w, h);
  if (!o.title.empty())
    svg += fmt::format(
        "<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\" "
        "font-weight=\"bold\">{}</text>\n",
        left + size / 2, xml_escape(o.title));
  svg += cells_svg(map, f, vlo, vhi, o.diverging);
  svg += map_axes_svg(f, o);
  svg += overlays_svg(overlays, f);
  svg += colour_bar_svg(f, vlo, vhi, o, w);
  svg += "</svg>\n";
  return svg;
}

}  // namespace peptflow::report
