// ReconstructOptions: one table for every method, validation by table name, the dispatch.
#include "peptflow/reconstruct/options.hpp"

#include <catch2/catch.hpp>
#include <set>
#include <sstream>

#include "peptflow/core/error.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/sim/scene.hpp"
#include "peptflow/sim/simulator.hpp"

using namespace peptflow;
using reconstruct::ReconstructMethod;
using reconstruct::ReconstructOptions;

namespace {

std::string option_error(const ReconstructOptions& o) {
  try {
    o.validate();
  } catch (const OptionError& e) {
    return e.option();
  }
  return "";
}

}  // namespace

TEST_CASE("the reconstruct table sets every method's options", "[reconstruct][options]") {
  const auto& t = reconstruct::reconstruct_option_table();
  ReconstructOptions o;
  t.set(o, "method", "robust");
  t.set(o, "sample_size", "300");
  t.set(o, "time-window", "20");  // the CLI's spelling of time_window_ms
  t.set(o, "fopt", "0.6");
  t.set(o, "robust_sigma_mm", "3.5");
  t.set(o, "cell", "4");
  t.set(o, "multi_min_used", "7");
  t.set(o, "min_lor_length_mm", "0.01");
  t.set(o, "fov", "-1,-2,-3,1,2,3");
  t.set(o, "split_levels", "0.3");
  CHECK(o.method == ReconstructMethod::robust);
  const auto b = o.birmingham_options();
  CHECK(b.method == reconstruct::Method::robust);
  CHECK(b.sample_size == 300);
  CHECK(b.time_window_ms == 20.0);
  CHECK(b.fopt == 0.6);
  CHECK(b.robust_sigma_mm == 3.5);
  CHECK(b.min_lor_length_mm == 0.01);
  const auto m = o.multi_options();
  CHECK(m.sample_size == 300);
  CHECK(m.time_window_ms == 20.0);
  CHECK(m.cell_mm == 4.0);
  CHECK(m.min_used == 7);
  CHECK(m.min_lor_length_mm == 0.01);
  CHECK(m.fov_set);
  CHECK(m.fov_min[1] == -2.0);
  CHECK(m.fov_max[2] == 3.0);
  CHECK(m.split_levels == std::vector<double>{0.3});
  t.set(o, "fov", "sample");
  CHECK_FALSE(o.multi_options().fov_set);
}

TEST_CASE("the table's defaults are the method structs' defaults", "[reconstruct][options]") {
  const ReconstructOptions o;
  const reconstruct::BirminghamOptions b;
  const reconstruct::MultiOptions m;
  CHECK(o.birmingham_options().to_string() == b.to_string());
  CHECK(o.multi_options().to_string() == m.to_string());
  CHECK(o.sample_size == b.sample_size);
  CHECK(o.sample_size == m.sample_size);
  CHECK(o.chunk_rows == b.chunk_rows);
  CHECK(o.chunk_rows == m.chunk_rows);
}

TEST_CASE("the provenance string names every result-changing option once, and parses back",
          "[reconstruct][options]") {
  const auto& t = reconstruct::reconstruct_option_table();
  ReconstructOptions o;
  o.method = ReconstructMethod::multi;
  o.multi.tracers = 3;
  o.birmingham.fopt = 0.3;
  const std::string s = o.to_string();
  std::set<std::string> seen;
  std::istringstream words(s);
  for (std::string w; words >> w;) {
    const auto eq = w.find('=');
    REQUIRE(eq != std::string::npos);
    CHECK(seen.insert(w.substr(0, eq)).second);
  }
  // Every option that changes the results, once; threads and chunk size only change how the
  // work is done and are left out, so outputs are byte-identical for every setting.
  std::size_t result_options = 0;
  for (const auto& e : t.entries()) {
    CHECK(seen.count(e.name) == (e.execution_only ? 0u : 1u));
    result_options += e.execution_only ? 0 : 1;
  }
  CHECK(seen.size() == result_options);
  CHECK(seen.count("threads") == 0);
  CHECK(seen.count("chunk_rows") == 0);
  CHECK_THAT(s, Catch::Contains("method=multi") && Catch::Contains("tracers=3") &&
                    Catch::Contains("fopt=0.3") && Catch::Contains("time_window_ms=0") &&
                    Catch::Contains("fov=sample") && Catch::Contains("split_levels=0.1,0.2,0.4"));
  ReconstructOptions back;
  for (const auto& e : t.entries()) e.set(back, e.get(o));
  CHECK(back.to_string() == s);
}

TEST_CASE("bad values and inconsistent options are named by their table name",
          "[reconstruct][options]") {
  const auto& t = reconstruct::reconstruct_option_table();
  struct Bad {
    std::string key, value, expect;
  };
  const Bad cases[] = {
      {"fopt", "2", "option 'fopt': must be in (0, 1], got '2'"},
      {"fopt", "0.5x", "option 'fopt': expected a number, got '0.5x'"},
      {"sample_size", "-5", "option 'sample_size': expected a whole number >= 0, got '-5'"},
      {"sample_size", "1", "option 'sample_size': must be >= 2, got '1'"},
      {"time_window_ms", "inf", "option 'time_window_ms': expected a finite number, got 'inf'"},
      {"threads", "5000", "option 'threads': must be in [0, 4096], got '5000'"},
      {"method", "pept-ml",
       "option 'method': unknown method 'pept-ml' (expected birmingham, robust or multi)"},
      {"refine", "mean", "option 'refine': unknown refinement 'mean'"},
      {"fov", "1,2,3", "option 'fov': expected 'sample' or xmin,ymin,zmin,xmax,ymax,zmax"},
      {"min_angle_deg", "90", "option 'min_angle_deg': must be in [0, 90), got '90'"},
  };
  for (const auto& c : cases) {
    INFO(c.key << " = " << c.value);
    ReconstructOptions o;
    try {
      t.set(o, c.key, c.value);
      FAIL("accepted");
    } catch (const OptionError& e) {
      CHECK_THAT(e.what(), Catch::StartsWith(c.expect));
    }
  }
  // Across options: validate() names the option by its table name, per method.
  ReconstructOptions o;
  o.overlap = 200;
  CHECK(option_error(o) == "overlap");
  o.overlap = 0;
  o.method = ReconstructMethod::multi;
  o.sample_size = 5000;  // multi's samples are at most 4096 LoRs
  CHECK(option_error(o) == "sample_size");
  o.sample_size = 200;
  o.multi.min_used = 1;
  CHECK(option_error(o) == "multi_min_used");
  o.multi.min_used = 5;
  CHECK(option_error(o).empty());
}

TEST_CASE("reconstruct() runs the method the options name", "[reconstruct][options]") {
  // A static tracer at (310, 230, 330) mm seen by the standard camera (blur 4 mm).
  sim::Scene scene;
  scene.tracers.push_back({sim::StaticPoint{Eigen::Vector3d(310, 230, 330)}, 1.0});
  sim::SimulationOptions so;
  so.duration_ms = 200;
  so.seed = 5;
  sim::Simulator simulator(scene, so);
  LorBatch lors, chunk;
  while (simulator.next(chunk, 1 << 16)) lors.append(chunk);
  REQUIRE(lors.size() > 2000);
  for (auto method :
       {ReconstructMethod::birmingham, ReconstructMethod::robust, ReconstructMethod::multi}) {
    INFO(reconstruct::to_string(method));
    ReconstructOptions o;
    o.method = method;
    o.multi.tracers = 1;
    reconstruct::ReconstructReport report;
    const LocationBatch out = reconstruct::reconstruct(lors, o, &report);
    CHECK(report.method == method);
    CHECK(report.lors() == lors.size());
    CHECK(report.locations() == out.size());
    REQUIRE(out.size() >= lors.size() / 200 / 2);
    // The multi method adds its cluster column; the single-tracer ones do not.
    CHECK((out.find_extra("cluster") != nullptr) == (method == ReconstructMethod::multi));
    // Each method's result equals its own function's: the dispatch adds nothing.
    const LocationBatch direct = method == ReconstructMethod::multi
                                     ? reconstruct::multi_tracer(lors, o.multi_options())
                                     : reconstruct::birmingham(lors, o.birmingham_options());
    CHECK(out == direct);
    // Per-sample precision ~ blur / sqrt(n_used) ~ 4 / sqrt(100) = 0.4 mm per axis, the
    // camera axis a few times worse: the mean over the samples is within 1 mm.
    double mx = 0, my = 0, mz = 0;
    for (std::size_t i = 0; i < out.size(); ++i)
      mx += out(i, LocationBatch::x), my += out(i, LocationBatch::y),
          mz += out(i, LocationBatch::z);
    const double n = static_cast<double>(out.size());
    CHECK(mx / n == Approx(310).margin(1.0));
    CHECK(my / n == Approx(230).margin(1.0));
    CHECK(mz / n == Approx(330).margin(1.0));
  }
}
