// tests/report/polar_grid.hpp - the small polar test grid of the report tests.
#pragma once

#include "peptflow/grid/eulerian.hpp"

namespace peptflow::test {

/// A polar grid of 2 rings x 4 sectors over a mill of radius 100 mm, 200 mm long: 8 cells,
/// few enough to check every value of a table or a VTK array by hand.
inline grid::GridOptions small_polar_grid() {
  grid::GridOptions o;
  o.nr = 2;
  o.ntheta = 4;
  o.radius_mm = 100;
  o.length_mm = 200;
  return o;
}

}  // namespace peptflow::test
