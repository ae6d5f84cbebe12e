// Eulerian grid: time weighting, occupancy, passes, merging, frames, validation.
#include "peptflow/grid/eulerian.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "grid/scenes.hpp"
#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::grid;
using peptflow::test::push;

namespace {

GridOptions polar(double R = 100.0) {
  GridOptions o;
  o.radius_mm = R;
  o.length_mm = 200.0;
  o.nr = 10;
  o.ntheta = 36;
  return o;
}

BlockOptions nblocks(std::size_t n) {
  BlockOptions b;
  b.count = n;
  return b;
}

/// sum_i f_i X_i (mm): the first moment of the occupancy.
double moment_x(const ClassGrid& g) {
  double m = 0.0;
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    const CellField f = g.field(i);
    m += f.f * f.x_mm;
  }
  return m;
}

}  // namespace

TEST_CASE("grid: a tracer sampled 5x faster on one side: time weighting gives the true occupancy",
          "[grid][eulerian]") {
  // Uniform circular motion, r = 45 mm (mid-ring), 1 lap per 1000 ms: the true time fraction on the
  // X < 0 side is exactly 1/2. The camera samples every 2 ms there and every 10 ms on X > 0.
  LocationBatch b = test::empty_trajectories();
  const double T = 1000.0, r = 45.0, w = 2 * std::numbers::pi / T;  // rad/ms
  const int laps = 20;
  double t = 0.0;
  std::size_t left_count = 0;
  while (t < laps * T) {
    const double x = r * std::cos(w * t), y = r * std::sin(w * t);
    push(b, t, x, y, 0.0, 0.0, -w * y, w * x, 0.0);
    if (x < 0) ++left_count;
    t += x < 0 ? 2.0 : 10.0;
  }
  const double count_fraction = static_cast<double>(left_count) / static_cast<double>(b.size());
  CHECK(count_fraction == Approx(5.0 / 6.0).margin(0.01));  // what counting would report

  const BinnedClass bc = bin_class(b, polar(), nblocks(1));
  const ClassGrid& g = bc.total;
  double left = 0.0, inside = 0.0;
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    inside += g.occupancy(i);
    if (g.field(i).x_mm < 0) left += g.occupancy(i);
  }
  CHECK(inside == Approx(1.0).margin(1e-12));
  CHECK(g.fraction_outside() == 0.0);
  // Error bound: at most half a 10 ms step per side change, two changes a lap -> 1%.
  CHECK(left == Approx(0.5).margin(0.01));
  // Mean angular velocity and tangential speed where the tracer passes: w (rad/ms -> rad/s).
  std::uint64_t passes = 0;
  for (std::size_t i = 0; i < g.cell_count(); ++i) {
    const CellField f = g.field(i);
    if (!f.occupied) continue;
    CHECK(f.omega == Approx(w * 1e3).epsilon(1e-9));
    CHECK(f.vt == Approx(w * r).epsilon(1e-9));
    CHECK(f.vr == Approx(0.0).margin(1e-12));
    CHECK(f.speed == Approx(w * r).epsilon(1e-9));
    CHECK(f.var_omega == Approx(0.0).margin(1e-9));
    // One entry per lap into each of the cells on the circle (the first lap starts inside one).
    CHECK(f.passes >= static_cast<std::uint64_t>(laps));
    CHECK(f.passes <= static_cast<std::uint64_t>(laps + 1));
    passes += f.passes;
  }
  CHECK(passes == static_cast<std::uint64_t>(36 * laps));  // 36 sectors crossed each lap
  CHECK(g.observed_time_s() == Approx(bc.t_end_ms * 1e-3 - bc.t_begin_ms * 1e-3).epsilon(1e-9));
}

TEST_CASE("grid: gaps do not count as time, isolated samples are ignored", "[grid][eulerian]") {
  LocationBatch b = test::empty_trajectories();
  for (double t : {0.0, 10.0, 20.0}) push(b, t, 10.0, -10.0, 0.0, 1.0, 0, 0, 0);
  for (double t : {500.0, 510.0, 520.0}) push(b, t, -10.0, -10.0, 0.0, 1.0, 0, 0, 0);
  push(b, 2000.0, 50.0, 50.0, 0.0, 1.0, 0, 0, 0);  // isolated: weight 0
  GridOptions o = polar();
  o.max_gap_ms = 100.0;
  o.weighting = TracerWeighting::by_time;
  const BinnedClass bc = bin_class(b, o, nblocks(1));
  CHECK(bc.samples_used == 6);
  CHECK(bc.samples_ignored == 1);
  CHECK(bc.total.total_weight() == Approx(0.040));  // 2 x 20 ms, in seconds
  const std::size_t a = *bc.total.cell_index(10.0, -10.0), c = *bc.total.cell_index(-10.0, -10.0);
  CHECK(bc.total.occupancy(a) == Approx(0.5));
  CHECK(bc.total.occupancy(c) == Approx(0.5));
  CHECK(bc.total.sums()[a].passes == 1);
  CHECK(bc.total.sums()[c].passes == 1);
  // Re-entering the same cell after a gap is a new pass.
  LocationBatch r = test::empty_trajectories();
  for (double t : {0.0, 10.0, 500.0, 510.0}) push(r, t, 10.0, -10.0, 0.0, 0.0, 0, 0, 0);
  CHECK(bin_class(r, o).total.sums()[a].passes == 2);
}

TEST_CASE("grid: outside the mill is reported, occupancy inside sums to 1 - outside",
          "[grid][eulerian]") {
  LocationBatch b = test::empty_trajectories();
  for (int k = 0; k < 400; ++k) {
    const double t = k * 1.0;
    const int phase = k / 100;  // 100 ms inside, 100 beyond the length, 100 inside, 100 beyond R
    const double z = phase == 1 ? 150.0 : 0.0;
    const double x = phase == 3 ? 120.0 : 30.0;
    push(b, t, x, 0.0, z, 0.0, 0, 0, 0);
  }
  const ClassGrid g = bin_class(b, polar()).total;
  double inside = 0.0;
  for (std::size_t i = 0; i < g.cell_count(); ++i) inside += g.occupancy(i);
  // 200 of 399 ms inside, within one sample of the phase boundaries.
  CHECK(g.fraction_outside() == Approx(0.5).margin(2.0 / 399));
  CHECK(inside + g.fraction_outside() == Approx(1.0).margin(1e-12));
}

TEST_CASE("grid: equal tracer weighting averages the tracers' time fractions", "[grid][eulerian]") {
  // Tracer 0 is seen for 100 ms in cell A, tracer 1 for 900 ms in cell B.
  LocationBatch b = test::empty_trajectories();
  for (int k = 0; k <= 100; ++k) push(b, k, 20.0, 0.0, 0.0, 0.0, 0, 0, 0);
  for (int k = 0; k <= 900; ++k) push(b, k, -20.0, 0.0, 0.0, 1.0, 0, 0, 0);
  GridOptions o = polar();
  const BinnedClass eq = bin_class(b, o, nblocks(1));
  const std::size_t A = *eq.total.cell_index(20, 0), B = *eq.total.cell_index(-20, 0);
  CHECK(eq.tracers == 2);
  CHECK(eq.total.occupancy(A) == Approx(0.5));
  CHECK(eq.total.occupancy(B) == Approx(0.5));
  o.weighting = TracerWeighting::by_time;
  const BinnedClass bt = bin_class(b, o, nblocks(1));
  CHECK(bt.total.occupancy(A) == Approx(0.1));
  CHECK(bt.total.occupancy(B) == Approx(0.9));
}

TEST_CASE("grid: time blocks and separately binned tracer sets add up", "[grid][eulerian]") {
  const test::Segment seg;
  const LocationBatch all = test::rigid_segment(seg, 2 * std::numbers::pi, 8.0, 24, 3);
  for (TracerWeighting w : {TracerWeighting::equal, TracerWeighting::by_time}) {
    GridOptions o = polar();
    o.weighting = w;
    const BinnedClass whole = bin_class(all, o, nblocks(4));
    REQUIRE(whole.blocks.size() == 4);
    ClassGrid sum(o);
    for (const ClassGrid& g : whole.blocks) sum.add(g);
    CHECK(sum.total_weight() == Approx(whole.total.total_weight()));
    // Split the tracers into two batches, bin each with the same time line, merge.
    LocationBatch p, q;
    for (std::size_t i = 0; i < all.size(); ++i)
      (all.find_extra("tracer")->values[i] < 40 ? p : q).append(all, i, 1);
    BlockOptions bo = nblocks(4);
    bo.t_begin_ms = whole.t_begin_ms;
    bo.t_end_ms = whole.t_end_ms;
    ClassGrid merged = bin_class(p, o, bo).total;
    merged.add(bin_class(q, o, bo).total);
    CHECK(merged.total_weight() == Approx(whole.total.total_weight()).epsilon(1e-12));
    for (std::size_t i = 0; i < merged.cell_count(); ++i) {
      CHECK(merged.sums()[i].w == Approx(whole.total.sums()[i].w).margin(1e-12));
      CHECK(merged.sums()[i].x == Approx(whole.total.sums()[i].x).margin(1e-9));
      CHECK(merged.sums()[i].omega == Approx(whole.total.sums()[i].omega).margin(1e-9));
      CHECK(merged.sums()[i].passes == whole.total.sums()[i].passes);
    }
  }
  GridOptions other = polar();
  other.nr = 5;
  ClassGrid a(polar()), c(other);
  CHECK_THROWS_AS(a.add(c), Error);
}

TEST_CASE("grid: a mill axis off the camera axes and the origin gives the same fields",
          "[grid][eulerian]") {
  // Build the camera scene independently of MillFrame: mill axes are Q e_x, Q e_y, Q e_z.
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d c(120.0, -40.0, 310.0);
  const test::Segment seg;
  LocationBatch m = test::rigid_segment(seg, 2 * std::numbers::pi, 10.0, 20, 2);
  // Give the scene some axial extent (Z), with Vz.
  for (std::size_t i = 0; i < m.size(); ++i) {
    m(i, LocationBatch::z) = std::fmod(static_cast<double>(i) * 7.3, 180.0) - 90.0;
    m.find_extra("vz")->values[i] = 0.01;
  }
  LocationBatch cam = m;
  for (std::size_t i = 0; i < cam.size(); ++i) {
    const Eigen::Vector3d p = c + Q * Eigen::Vector3d(m(i, 1), m(i, 2), m(i, 3));
    const Eigen::Vector3d v =
        Q * Eigen::Vector3d(m.find_extra("vx")->values[i], m.find_extra("vy")->values[i],
                            m.find_extra("vz")->values[i]);
    cam(i, 1) = p.x();
    cam(i, 2) = p.y();
    cam(i, 3) = p.z();
    cam.find_extra("vx")->values[i] = v.x();
    cam.find_extra("vy")->values[i] = v.y();
    cam.find_extra("vz")->values[i] = v.z();
  }
  const GridOptions o = polar();
  const ClassGrid direct = bin_class(m, o).total;
  // ccw about Q e_z and cw about -Q e_z describe the same physical mill.
  for (int sense = 0; sense < 2; ++sense) {
    MillGeometry g;
    g.centre = c + Q * Eigen::Vector3d(0, 0, 0);
    g.axis = sense == 0 ? Eigen::Vector3d(Q.col(2)) : Eigen::Vector3d(-Q.col(2));
    g.up = Q.col(1) + 0.3 * Q.col(2);  // not orthogonal to the axis
    g.diameter_mm = 200.0;
    g.length_mm = 200.0;
    g.rotation = sense == 0 ? Rotation::ccw : Rotation::cw;
    const MillFrame frame(g);
    const ClassGrid via = bin_class(frame.transformed(cam), o).total;
    CHECK(via.total_weight() == Approx(direct.total_weight()));
    CHECK(via.fraction_outside() == Approx(direct.fraction_outside()).margin(1e-12));
    for (std::size_t i = 0; i < via.cell_count(); ++i) {
      CHECK(via.sums()[i].w == Approx(direct.sums()[i].w).margin(1e-9));
      CHECK(via.sums()[i].x == Approx(direct.sums()[i].x).margin(1e-6));
      CHECK(via.sums()[i].omega == Approx(direct.sums()[i].omega).margin(1e-6));
    }
  }
}

TEST_CASE("grid: occupancy moments equal the samples' mean, polar or cartesian",
          "[grid][eulerian]") {
  const test::Segment seg;
  test::SceneTruth truth;
  const LocationBatch b = test::rigid_segment(seg, 2 * std::numbers::pi, 2.5, 24, 1, &truth);
  // The lattice of tracers (2.5 mm) approximates the continuous segment to ~0.1%.
  CHECK(truth.x_mean == Approx(seg.x_cm()).epsilon(0.003));
  GridOptions o = polar();
  CHECK(moment_x(bin_class(b, o).total) == Approx(truth.x_mean).epsilon(1e-9));
  o.kind = GridKind::cartesian;
  o.nx = 17;
  o.ny = 23;
  const ClassGrid cg = bin_class(b, o).total;
  CHECK(moment_x(cg) == Approx(truth.x_mean).epsilon(1e-9));
  for (std::size_t i = 0; i < cg.cell_count(); ++i)
    if (cg.field(i).occupied)
      CHECK(cg.field(i).omega == Approx(2 * std::numbers::pi).epsilon(1e-9));
}

TEST_CASE("grid: time-weighted variance", "[grid][eulerian]") {
  LocationBatch b = test::empty_trajectories();
  // Alternating vx = +1, -1 m/s with equal weights (1 ms steps); 3:1 time split for vy.
  for (int k = 0; k <= 1000; ++k)
    push(b, k, 30.0, 5.0, 0.0, 0.0, k % 2 ? 1.0 : -1.0, k % 4 == 0 ? 4.0 : 0.0, 0.0);
  const ClassGrid g = bin_class(b, polar()).total;
  const CellField f = g.field(*g.cell_index(30.0, 5.0));
  CHECK(f.vx == Approx(0.0).margin(2e-3));
  CHECK(f.var_vx == Approx(1.0).margin(2e-3));
  CHECK(f.vy == Approx(1.0).margin(5e-3));
  CHECK(f.var_vy == Approx(3.0).margin(2e-2));  // 4^2/4 - 1
}

TEST_CASE("grid: bad input and options are reported", "[grid][eulerian]") {
  LocationBatch b = test::empty_trajectories();
  push(b, 0, 1, 1, 0, 0, 0, 0, 0);
  push(b, 1, 1, 1, 0, 0, 0, 0, 0);
  CHECK_NOTHROW(bin_class(b, polar()));
  LocationBatch nan = b;
  nan(1, LocationBatch::x) = std::nan("");
  CHECK_THROWS_AS(bin_class(nan, polar()), Error);
  LocationBatch partial;
  partial.add_extra("vx");
  partial.push_back({0, 1, 1, 0, 0, 0});
  partial.push_back({1, 1, 1, 0, 0, 0});
  CHECK_THROWS_AS(bin_class(partial, polar()), Error);
  LocationBatch isolated = test::empty_trajectories();
  push(isolated, 0, 1, 1, 0, 0, 0, 0, 0);
  push(isolated, 1000, 1, 1, 0, 0, 0, 0, 0);
  CHECK_THROWS_AS(bin_class(isolated, polar()), Error);
  // Without velocities the grid still has occupancy.
  LocationBatch novel;
  novel.push_back({0, 1, 1, 0, 0, 0});
  novel.push_back({1, 1, 1, 0, 0, 0});
  const BinnedClass nv = bin_class(novel, polar());
  CHECK_FALSE(nv.total.has_velocity());
  CHECK(nv.tracers == 1);

  auto option_of = [](const GridOptions& o) {
    try {
      o.validate();
    } catch (const OptionError& e) {
      return e.option();
    }
    return std::string("none");
  };
  GridOptions o = polar();
  CHECK(option_of(o) == "none");
  o.radius_mm = 0;
  CHECK(option_of(o) == "grid.radius_mm");
  o = polar();
  o.nr = 0;
  CHECK(option_of(o) == "grid.nr");
  o = polar();
  o.max_gap_ms = -1;
  CHECK(option_of(o) == "grid.max_gap_ms");
  o = polar();
  o.length_mm = std::nan("");
  CHECK(option_of(o) == "grid.length_mm");
  BlockOptions bo;
  bo.count = 0;
  CHECK_THROWS_AS(bo.validate(), OptionError);
}

TEST_CASE("grid: row order does not matter (interleaved tracers, shuffled rows)",
          "[grid][eulerian]") {
  const test::Segment seg;
  const LocationBatch sorted = test::rigid_segment(seg, 2 * std::numbers::pi, 8.0, 24, 2);
  std::vector<std::size_t> perm(sorted.size());
  for (std::size_t i = 0; i < perm.size(); ++i) perm[i] = i;
  std::mt19937_64 rng(7);
  std::shuffle(perm.begin(), perm.end(), rng);
  LocationBatch shuffled = test::empty_trajectories();
  for (std::size_t i : perm) shuffled.append(sorted, i, 1);
  const ClassGrid a = bin_class(sorted, polar()).total;
  const ClassGrid b = bin_class(shuffled, polar()).total;
  for (std::size_t i = 0; i < a.cell_count(); ++i) {
    CHECK(b.sums()[i].w == Approx(a.sums()[i].w).margin(1e-12));
    CHECK(b.sums()[i].passes == a.sums()[i].passes);
  }
}

TEST_CASE("grid: several threads give the same grids as one", "[grid][eulerian]") {
  const test::Segment seg;
  const LocationBatch b = test::rigid_segment(seg, 2 * std::numbers::pi, 3.0, 40, 4);
  REQUIRE(b.size() > 4 * 65536);  // enough rows for 4 threads
  GridOptions one = polar();
  GridOptions four = polar();
  four.threads = 4;
  const BinnedClass a = bin_class(b, one, nblocks(7));
  const BinnedClass c = bin_class(b, four, nblocks(7));
  CHECK(c.samples_used == a.samples_used);
  for (std::size_t k = 0; k < 7; ++k) {
    CHECK(c.blocks[k].total_weight() == Approx(a.blocks[k].total_weight()).epsilon(1e-12));
    for (std::size_t i = 0; i < a.total.cell_count(); ++i) {
      CHECK(c.blocks[k].sums()[i].w == Approx(a.blocks[k].sums()[i].w).margin(1e-12));
      CHECK(c.blocks[k].sums()[i].omega == Approx(a.blocks[k].sums()[i].omega).margin(1e-9));
      CHECK(c.blocks[k].sums()[i].passes == a.blocks[k].sums()[i].passes);
      CHECK(c.blocks[k].sums()[i].samples == a.blocks[k].sums()[i].samples);
    }
  }
}
