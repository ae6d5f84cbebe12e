#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <regex>
#include <vector>

#include "peptflow/core/error.hpp"
#include "peptflow/report/json.hpp"
#include "peptflow/report/svg.hpp"

using namespace peptflow;
using namespace peptflow::report;

namespace {

/// Minimal XML well-formedness: every element closes in order, attributes are quoted,
/// no stray '<' or '&'. Enough to catch a broken SVG writer.
bool well_formed(const std::string& xml, std::string& why) {
  std::vector<std::string> stack;
  std::size_t i = 0;
  while ((i = xml.find('<', i)) != std::string::npos) {
    const std::size_t end = xml.find('>', i);
    if (end == std::string::npos) return why = "unclosed tag", false;
    std::string tag = xml.substr(i + 1, end - i - 1);
    if (tag.find('<') != std::string::npos) return why = "'<' inside a tag", false;
    std::size_t quotes = 0;
    for (char c : tag) quotes += c == '"';
    if (quotes % 2) return why = "odd quotes in <" + tag + ">", false;
    if (tag.front() == '/') {
      const std::string name = tag.substr(1);
      if (stack.empty() || stack.back() != name) return why = "mismatched </" + name + ">", false;
      stack.pop_back();
    } else if (tag.back() != '/') {
      stack.push_back(tag.substr(0, tag.find_first_of(" \n")));
    }
    i = end + 1;
  }
  static const std::regex bad_amp("&(?!(amp|lt|gt|quot|#39);)");
  if (std::regex_search(xml, bad_amp)) return why = "bare &", false;
  if (!stack.empty()) return why = "unclosed <" + stack.back() + ">", false;
  return true;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t i = s.find(what); i != std::string::npos; i = s.find(what, i + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("JSON writer: structure, escaping, and no NaN", "[report][json]") {
  JsonWriter j(false);
  j.begin_object().key("a").value(1.5).key("s").value("q\"\\\n\x01").key("n").null();
  j.key("list").begin_array().value(1).value(true).begin_object().end_object().end_array();
  j.end_object();
  REQUIRE(j.complete());
  CHECK(j.str() == R"({"a":1.5,"s":"q\"\\\n\u0001","n":null,"list":[1,true,{}]})");
  JsonWriter k;
  k.begin_object().key("x");
  CHECK_THROWS_AS(k.value(std::numeric_limits<double>::quiet_NaN()), Error);
  CHECK_THROWS_AS(k.value(std::numeric_limits<double>::infinity()), Error);
  JsonWriter m;
  m.begin_object();
  CHECK_THROWS_AS(m.value(1), Error);  // a value in an object needs a key
  // Shortest round-trip numbers.
  JsonWriter r(false);
  r.begin_array().value(0.1).value(1e-300).value(std::int64_t{-7}).end_array();
  CHECK(r.str() == "[0.1,1e-300,-7]");
}

TEST_CASE("nice ticks are 1-2-5 steps covering the range", "[report][svg]") {
  const auto u = nice_ticks(0, 1, 5);
  REQUIRE(u.size() == 6);
  CHECK(u[1] == Approx(0.2));
  CHECK(u[5] == Approx(1.0));
  // Raw step 149/6 = 24.8: the nearest 1-2-5 step is 20.
  const auto t = nice_ticks(-37, 112, 6);
  REQUIRE(t.size() == 7);
  CHECK(t.front() == -20);
  CHECK(t.back() == 100);
  CHECK(t[1] - t[0] == 20);
  CHECK(nice_ticks(5, 5, 5) == std::vector<double>{5});
  CHECK(nice_ticks(0, std::nan(""), 5).empty());
}

TEST_CASE("x-y plot: well-formed, one marker per finite point, error bars, legend",
          "[report][svg]") {
  Series a{.label = "measured",
           .x = {1, 2, 3, 4},
           .y = {10, 20, std::nan(""), 40},
           .yerr = {1, 2, 3, 4}};
  Series b{.label = "model & fit <1>",
           .x = {1, 2, 3, 4},
           .y = {12, 18, 31, 39},
           .style = Series::Style::line};
  PlotOptions o;
  o.title = "Power";
  o.x_label = "N";
  o.y_label = "P / W";
  const std::string svg = xy_plot_svg({a, b}, o);
  std::string why;
  INFO(why);
  CHECK(well_formed(svg, why));
  CHECK(count(svg, "<circle") == 3);  // NaN skipped; series b has no markers
  CHECK(count(svg, "h8M") == 3);      // error-bar caps for the finite points
  CHECK(svg.find("model &amp; fit &lt;1&gt;") != std::string::npos);
  CHECK(svg.find("nan") == std::string::npos);
  // Log axes skip non-positive values instead of plotting garbage.
  PlotOptions lo = o;
  lo.log_x = lo.log_y = true;
  const std::string log_svg = xy_plot_svg(
      {Series{.label = "s", .x = {0, 10, 100}, .y = {-1, 2, 3}, .style = Series::Style::markers}},
      lo);
  CHECK(well_formed(log_svg, why));
  CHECK(count(log_svg, "<circle") == 2);
  CHECK(log_svg.find("inf") == std::string::npos);
  // No data at all: still a valid figure that says so.
  CHECK(xy_plot_svg({}, o).find("no data") != std::string::npos);
}

TEST_CASE("cell map: polar sectors and Cartesian cells, blanks, overlays", "[report][svg]") {
  CellMap polar;
  polar.kind = CellMap::Kind::polar;
  polar.edges1 = {0, 50, 100, 150};
  for (int j = 0; j <= 8; ++j) polar.edges2.push_back(j * 2 * M_PI / 8);
  for (int c = 0; c < 24; ++c) polar.values.push_back(c - 12.0);
  polar.has_value.assign(24, true);
  polar.has_value[5] = false;
  MapOptions o;
  o.diverging = true;
  o.circle_radius = 150;
  o.title = "Cell power";
  Overlay toe{.kind = Overlay::Kind::points, .label = "toe", .x = {100}, .y = {-100}};
  Overlay arrows{.kind = Overlay::Kind::arrows,
                 .x = {0, 50},
                 .y = {0, 50},
                 .u = {1, 0},
                 .v = {0, 1},
                 .arrow_scale = 10.0,
                 .colour = "#333333"};
  const std::string svg = cell_map_svg(polar, {toe, arrows}, o);
  std::string why;
  INFO(why);
  CHECK(well_formed(svg, why));
  // 23 sectors with values, one path each, plus two arrow paths.
  const std::size_t sectors = count(svg, "stroke-width=\"0.3\"");
  CHECK(sectors == 23);
  CHECK(count(svg, "<circle") == 2);  // the shell and the toe marker

  CellMap cart;
  cart.kind = CellMap::Kind::cartesian;
  cart.edges1 = {-150, 0, 150};
  cart.edges2 = {-150, 0, 150};
  cart.values = {1, 2, 3, std::nan("")};
  const std::string c = cell_map_svg(cart, {}, MapOptions{});
  CHECK(well_formed(c, why));
  CHECK(count(c, "<rect") ==
        3 + 2 + 64 + 1);  // 3 cells, background + frame, colour bar steps + frame
}
