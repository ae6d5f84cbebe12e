// The tables of GridOptions and BlockOptions (grid/eulerian.hpp): the keys of [grid] and
// [blocks].
#include "peptflow/grid/eulerian.hpp"

namespace peptflow::grid {
namespace {

namespace op = options;
using G = GridOptions;

/// Cell counts: GridOptions::validate() allows 1..100000 per axis.
op::Bounds cells(double lo) { return op::between(lo, 100000); }

op::Table<G> make_grid_table() {
  return op::Table<G>({
      op::choice<G>(
          "kind", "polar (nr rings x ntheta sectors) or cartesian (nx x ny)",
          {"polar", "cartesian"}, [](auto& o) -> auto& { return o.kind; },
          [](GridKind k) { return to_string(k); },
          [](std::string_view v, const std::string& n) { return grid_kind_from_string(v, n); }),
      op::count<G>(
          "nr", "", "polar: rings of width radius/nr", [](auto& o) -> auto& { return o.nr; },
          cells(1)),
      op::count<G>(
          "ntheta", "", "polar: sectors (a multiple of 4 keeps X = 0 and Y = 0 on cell edges)",
          [](auto& o) -> auto& { return o.ntheta; }, cells(4)),
      op::count<G>(
          "nx", "", "cartesian: columns over [-radius, radius]",
          [](auto& o) -> auto& { return o.nx; }, cells(1)),
      op::count<G>(
          "ny", "", "cartesian: rows over [-radius, radius]", [](auto& o) -> auto& { return o.ny; },
          cells(1)),
      op::real<G>(
          "max_gap_ms", "ms", "a longer sampling interval is a gap, not time in a cell",
          [](auto& o) -> auto& { return o.max_gap_ms; }, op::positive()),
      op::choice<G>(
          "weighting", "equal (each tracer counts once) or by_time (pooled observation time)",
          {"equal", "by_time"}, [](auto& o) -> auto& { return o.weighting; },
          [](TracerWeighting w) { return to_string(w); },
          [](std::string_view v, const std::string& n) {
            return tracer_weighting_from_string(v, n);
          }),
      op::count<G>(
          "threads", "", "threads of the binning (0: all cores)",
          [](auto& o) -> auto& { return o.threads; }, op::between(0, 1024)),
  });
}

/// block_s: the block length in seconds, stored as block_ms.
op::Entry<BlockOptions> block_s_entry() {
  auto e = op::make_entry<BlockOptions>("block_s", op::Type::real, "s",
                                        "block length instead of a count (e.g. 10 revolutions)");
  e.get = [](const BlockOptions& o) { return op::format_real(o.block_ms / 1000.0); };
  e.set = [n = e.name](BlockOptions& o, std::string_view v) {
    const double s = op::parse_real(v, n);
    op::check_bounds(s, op::positive(), n, v);
    o.block_ms = 1000.0 * s;
  };
  return e;
}

}  // namespace

const options::Table<GridOptions>& grid_option_table() {
  static const options::Table<GridOptions> table = make_grid_table();
  return table;
}

const options::Table<BlockOptions>& block_option_table() {
  static const options::Table<BlockOptions> table({
      op::count<BlockOptions>(
          "count", "", "time blocks for the standard errors",
          [](auto& o) -> auto& { return o.count; }, op::at_least(1)),
      block_s_entry(),
  });
  return table;
}

}  // namespace peptflow::grid
