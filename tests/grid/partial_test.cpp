// Partial results: exact text round trip, merging recordings = binning them together, errors.
#include "peptflow/grid/partial.hpp"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "grid/scenes.hpp"
#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::grid;
using peptflow::test::push;

namespace {

GridOptions layout() {
  GridOptions o;
  o.radius_mm = 100.0;
  o.length_mm = 200.0;
  o.nr = 6;
  o.ntheta = 12;
  return o;
}

/// Tracer `id` circling at radius r (mm) with jittered sampling, 0..5000 ms, noise 1 mm.
void circle(LocationBatch& b, double id, double r, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> dt(2.0, 9.0);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double w = 2e-3 * M_PI;  // rad/ms
  for (double t = dt(rng); t < 5000.0; t += dt(rng))
    push(b, t, r * std::cos(w * t) + noise(rng), r * std::sin(w * t) + noise(rng), 0.0, id,
         -r * w * std::sin(w * t), r * w * std::cos(w * t), 0.0);
}

BlockOptions span() {
  BlockOptions b;
  b.count = 5;
  b.t_begin_ms = 0.0;
  b.t_end_ms = 5000.0;
  return b;
}

Partial one_class(const LocationBatch& b, const GridOptions& o) {
  return Partial{{"test"}, {PartialClass{"3 mm \"fine\"", 12.5, bin_class(b, o, span())}}};
}

void require_same(const ClassGrid& a, const ClassGrid& b, double rel) {
  REQUIRE(a.cell_count() == b.cell_count());
  REQUIRE(a.total_weight() == Approx(b.total_weight()).epsilon(rel));
  for (std::size_t i = 0; i < a.cell_count(); ++i) {
    const CellSums &x = a.sums()[i], &y = b.sums()[i];
    REQUIRE(x.w == Approx(y.w).epsilon(rel).margin(1e-15));
    REQUIRE(x.x == Approx(y.x).epsilon(rel).margin(1e-12));
    REQUIRE(x.omega == Approx(y.omega).epsilon(rel).margin(1e-12));
    REQUIRE(x.samples == y.samples);
    REQUIRE(x.passes == y.passes);
  }
}

}  // namespace

TEST_CASE("partial: the text form round-trips every sum exactly", "[grid][partial]") {
  LocationBatch b = test::empty_trajectories();
  circle(b, 0, 60.0, 1);
  const Partial p = one_class(b, layout());
  const std::string text = partial_to_text(p);
  const Partial q = partial_from_text(text, "p.partial");
  REQUIRE(partial_to_text(q) == text);
  REQUIRE(q.classes.at(0).name == "3 mm \"fine\"");
  require_same(q.classes[0].binned.total, p.classes[0].binned.total, 0.0);
  REQUIRE(q.classes[0].binned.blocks.size() == 5);
}

TEST_CASE("partial: recordings binned apart and merged = binned together (to rounding)",
          "[grid][partial]") {
  for (const auto weighting : {TracerWeighting::equal, TracerWeighting::by_time}) {
    GridOptions o = layout();
    o.weighting = weighting;
    LocationBatch a = test::empty_trajectories(), c = test::empty_trajectories(),
                  both = test::empty_trajectories();
    circle(a, 0, 60.0, 1);
    circle(c, 1, 85.0, 2);
    circle(both, 0, 60.0, 1);
    circle(both, 1, 85.0, 2);
    Partial merged = one_class(a, o);
    merge_partials(merged, partial_from_text(partial_to_text(one_class(c, o)), "c"), "c");
    const BinnedClass whole = bin_class(both, o, span());
    const BinnedClass& m = merged.classes[0].binned;
    require_same(m.total, whole.total, 1e-12);
    for (std::size_t k = 0; k < whole.blocks.size(); ++k)
      require_same(m.blocks[k], whole.blocks[k], 1e-12);
    REQUIRE(m.tracers == 2);
    REQUIRE(merged.provenance.size() == 2);
    // The occupancy of the merged grid is the fields' one: f sums to 1 (nothing outside).
    double f = 0.0;
    for (std::size_t i = 0; i < m.total.cell_count(); ++i) f += m.total.occupancy(i);
    REQUIRE(f == Approx(1.0).epsilon(1e-12));
  }
}

TEST_CASE("partial: mismatches and damaged text are errors that say where", "[grid][partial]") {
  LocationBatch b = test::empty_trajectories();
  circle(b, 0, 60.0, 1);
  const Partial p = one_class(b, layout());
  GridOptions other = layout();
  other.nr = 7;
  Partial q = one_class(b, other);
  REQUIRE_THROWS_WITH(merge_partials(q, p, "b.partial"),
                      Catch::Contains("b.partial") && Catch::Contains("grid layout"));
  Partial r = p;
  r.classes[0].mass_kg = 3.0;
  REQUIRE_THROWS_WITH(merge_partials(r, p, "x"), Catch::Contains("mass"));

  const std::string text = partial_to_text(p);
  // Truncated: the error names the source and a line.
  REQUIRE_THROWS_AS(partial_from_text(text.substr(0, text.size() / 2), "t.partial"), InputError);
  // A non-finite number on line 9 (the total grid's first cell).
  std::string bad = text;
  const std::size_t line9 = [&] {
    std::size_t pos = 0;
    for (int i = 0; i < 8; ++i) pos = bad.find('\n', pos) + 1;
    return pos;
  }();
  bad.replace(line9, bad.find(' ', line9) - line9, "nan");
  REQUIRE_THROWS_WITH(partial_from_text(bad, "n.partial"),
                      Catch::Contains("n.partial:9:") && Catch::Contains("not a finite"));
  REQUIRE_THROWS_WITH(partial_from_text("t,x,y\n1,2,3\n", "c.csv"),
                      Catch::Contains("not a peptflow partial"));
}
