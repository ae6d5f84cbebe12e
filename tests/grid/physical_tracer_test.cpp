// Equal weighting averages physical tracers, not the tracker's fragments of one tracer.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "grid/scenes.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/power/estimators.hpp"

using namespace peptflow;
using namespace peptflow::grid;
using peptflow::test::push;

namespace {

GridOptions polar() {
  GridOptions o;
  o.radius_mm = 100.0;
  o.length_mm = 200.0;
  o.max_gap_ms = 100.0;
  return o;
}

BlockOptions one_block() {
  BlockOptions b;
  b.count = 1;
  return b;
}

// A tracer on a circle of 60 mm about (20, -30) mm at 1 rev/s, sampled 4x denser low in
// the mill (Y < -30 mm) than above, with a gap of 150 ms (> max_gap_ms) every `gap_every`
// ms. `fragment`: the tracer id changes at every gap (as a tracker that cannot re-link
// would number the pieces), the physical id stays. Fragments have unequal lengths.
LocationBatch fragmented_circle(double physical, double t_end_ms, bool fragment,
                                bool physical_col) {
  LocationBatch b = test::empty_trajectories();
  if (physical_col) b.add_extra("physical_tracer");
  const double w = 2.0 * std::numbers::pi / 1000.0;  // rad/ms
  double t = 0.0, next_gap = 170.0, id = physical * 1000.0;
  int piece = 0;
  while (t < t_end_ms) {
    const double x = 20.0 + 60.0 * std::cos(w * t), y = -30.0 + 60.0 * std::sin(w * t);
    push(b, t, x, y, 0.0, id, -60.0 * w * std::sin(w * t), 60.0 * w * std::cos(w * t), 0.0);
    if (physical_col) b.find_extra("physical_tracer")->values.back() = physical;
    t += y < -30.0 ? 1.0 : 4.0;
    if (t > next_gap) {
      t += 150.0;
      next_gap = t + 90.0 + 37.0 * (++piece % 5);  // pieces of 90-238 ms
      if (fragment) id += 1.0;
    }
  }
  return b;
}

}  // namespace

TEST_CASE("grid: fragments of one tracer give the unbroken path's occupancy and power",
          "[grid][eulerian][physical]") {
  const GridOptions o = polar();
  const BinnedClass whole = bin_class(fragmented_circle(1, 3000, false, false), o, one_block());
  const BinnedClass frag = bin_class(fragmented_circle(1, 3000, true, true), o, one_block());
  REQUIRE(frag.tracers >= 8);
  CHECK(frag.physical_tracers == 1);
  CHECK(whole.physical_tracers == 1);
  for (std::size_t i = 0; i < whole.total.cell_count(); ++i)
    CHECK(frag.total.occupancy(i) == Approx(whole.total.occupancy(i)).margin(1e-12));
  power::PowerOptions po;
  po.mill_speed_rad_s = 2.0 * std::numbers::pi;
  const double p_whole = power::lever_arm_power(whole.total, 2.0, po);
  const double p_frag = power::lever_arm_power(frag.total, 2.0, po);
  CHECK(p_frag == Approx(p_whole).epsilon(1e-12));
  // Lever arm of a full circle about X = 20 mm: P = Omega g M X_cm (up to the partial
  // last revolution and the gaps, which cut arcs out of the time line).
  CHECK(p_whole == Approx(2.0 * std::numbers::pi * 9.81 * 2.0 * 0.020).epsilon(0.15));
  // Without the physical ids the fragments would be averaged as tracers: a different
  // (wrong) answer, which is what this test guards against.
  const BinnedClass as_tracers = bin_class(fragmented_circle(1, 3000, true, false), o, one_block());
  CHECK(std::abs(power::lever_arm_power(as_tracers.total, 2.0, po) / p_whole - 1.0) > 0.01);
}

TEST_CASE("grid: two physical tracers observed for different times count equally",
          "[grid][eulerian][physical]") {
  // Physical tracer 1 is seen for 0.6 s at X = +20 mm, tracer 2 for 2.4 s at X = -40 mm,
  // each in fragments: equal weighting averages the two tracers, not the fragments.
  LocationBatch a = fragmented_circle(1, 600, true, true);
  const LocationBatch b = fragmented_circle(2, 2400, true, true);
  for (std::size_t i = 0; i < b.size(); ++i) {
    a.append(b, i, 1);
    a(a.size() - 1, LocationBatch::x) -= 60.0;  // circle about X = -40 mm
  }
  const BinnedClass g = bin_class(a, polar(), one_block());
  CHECK(g.physical_tracers == 2);
  const double xcm = [&] {
    double m = 0.0;
    for (std::size_t i = 0; i < g.total.cell_count(); ++i)
      m += g.total.occupancy(i) * g.total.field(i).x_mm;
    return m;
  }();
  // Each tracer's own time-weighted mean X (from its own grid), averaged equally.
  auto mean_x = [&](const LocationBatch& one) {
    const BinnedClass s = bin_class(one, polar(), one_block());
    double m = 0.0;
    for (std::size_t i = 0; i < s.total.cell_count(); ++i)
      m += s.total.occupancy(i) * s.total.field(i).x_mm;
    return m;
  };
  LocationBatch only_b;
  for (const auto& e : a.extras()) only_b.add_extra(e.name);
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a.find_extra("physical_tracer")->values[i] == 2.0) only_b.append(a, i, 1);
  const double x1 = mean_x(fragmented_circle(1, 600, true, true)), x2 = mean_x(only_b);
  CHECK(xcm == Approx(0.5 * (x1 + x2)).epsilon(1e-12));
  CHECK(x2 < x1 - 20.0);  // the two tracers are far apart: the weighting matters
  // by_time weights them by their observed times (about 1 : 4).
  GridOptions bt = polar();
  bt.weighting = TracerWeighting::by_time;
  const BinnedClass p = bin_class(a, bt, one_block());
  double xp = 0.0;
  for (std::size_t i = 0; i < p.total.cell_count(); ++i)
    xp += p.total.occupancy(i) * p.total.field(i).x_mm;
  const double t1 = bin_class(fragmented_circle(1, 600, true, true), polar(), one_block())
                        .total.observed_time_s(),
               t2 = bin_class(only_b, polar(), one_block()).total.observed_time_s();
  CHECK(t2 > 3.0 * t1);
  CHECK(xp == Approx((t1 * x1 + t2 * x2) / (t1 + t2)).epsilon(1e-12));
}
