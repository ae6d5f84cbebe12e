// peptflow/report/svg.hpp - self-contained SVG figures for reports and benchmarks.
//
// Two kinds of figure, both returned as a complete <svg> element (UTF-8 text) that can be
// written to a .svg file or inlined in an HTML page: x-y plots (lines, markers, error
// bars; linear or log axes) and cell maps (a polar or Cartesian grid of cells coloured by
// value, with optional overlays such as the mill shell, descriptor points and velocity
// arrows). No external fonts, scripts or stylesheets.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace peptflow::report {

/// One data series of an x-y plot. `yerr`, when not empty, has one half-width per point.
struct Series {
  enum class Style { line, markers, line_markers };
  std::string label;
  std::vector<double> x, y, yerr;
  Style style = Style::line_markers;
  std::string colour;  ///< CSS colour; empty: the next colour of the palette
  bool dashed = false;
  std::vector<std::string> point_labels;  ///< optional text beside each point (e.g. "N=200")
};

struct PlotOptions {
  std::string title, x_label, y_label;
  int width = 640, height = 420;  ///< pixels
  bool log_x = false, log_y = false;
  std::optional<double> x_min, x_max, y_min, y_max;  ///< axis limits; default: the data
};

/// An x-y plot with axes, ticks, grid lines and a legend. Non-finite points are skipped
/// (and log axes skip non-positive values): a plot never shows garbage.
std::string xy_plot_svg(const std::vector<Series>& series, const PlotOptions& options);

/// Values on a grid of cells in a plane: polar (edges in r and theta, radians, theta measured
/// from +x towards +y) or Cartesian (edges in x and y). values[i * n2 + j] is the cell
/// (i, j) with i along r (or x) and j along theta (or y); cells with has_value false are
/// left blank.
struct CellMap {
  enum class Kind { polar, cartesian };
  Kind kind = Kind::polar;
  std::vector<double> edges1, edges2;  ///< r or x edges; theta or y edges
  std::vector<double> values;
  std::vector<bool> has_value;  ///< empty: every cell has a value
};

/// Something drawn on top of a cell map, in the map's x-y coordinates.
struct Overlay {
  enum class Kind { polyline, closed, points, arrows };
  Kind kind = Kind::points;
  std::string label;
  std::vector<double> x, y;
  std::vector<double> u, v;  ///< arrows only: vector components (scaled by arrow_scale)
  double arrow_scale = 1.0;
  std::string colour = "#000000";
};

struct MapOptions {
  std::string title, value_label;
  int size = 460;          ///< pixels of the square plot area
  bool diverging = false;  ///< signed data: blue-white-red centred on zero
  std::optional<double> v_min, v_max;
  std::optional<double> circle_radius;  ///< draws a circle (the mill shell) of this radius
  std::string x_label = "X", y_label = "Y";
};

/// A cell map with a colour bar (viridis, or blue-white-red when diverging).
std::string cell_map_svg(const CellMap& map, const std::vector<Overlay>& overlays,
                         const MapOptions& options);

/// "Nice" tick positions (1, 2, 5 × 10^k steps) covering [lo, hi], about `target` of them.
std::vector<double> nice_ticks(double lo, double hi, int target = 6);

/// Escapes &, <, >, " and ' for XML text and attributes.
std::string xml_escape(const std::string& text);

}  // namespace peptflow::report
