// `peptflow power` averages physical tracers, not the tracker's fragments of one tracer.
#include <catch2/catch.hpp>
#include <cmath>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/grid/eulerian.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/pipeline/classes.hpp"
#include "peptflow/pipeline/experiment.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;
using namespace peptflow;
using power::Estimator;

namespace {

/// Tracer `id` of the mill sample's 6 mm class as a location file (no velocities, no ids)
/// for t < t_end_ms, with rows removed in gaps of 1.2 s (longer than the tracker's re-link
/// gap of 1 s) ending at `gap_ends` (ms): the tracker cuts it into fragments of unequal length.
fs::path fragmented_file(const config::ExperimentConfig& cfg, double id, double t_end_ms,
                         std::initializer_list<double> gap_ends, const fs::path& path) {
  const LocationBatch b = io::read_all_locations({cfg.classes[1].data[0]});
  const auto* tracer = b.find_extra("tracer");
  LocationBatch out;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double t = b(i, LocationBatch::t);
    bool in_gap = false;
    for (double e : gap_ends) in_gap = in_gap || (t > e - 1200.0 && t <= e);
    if (tracer->values[i] == id && t < t_end_ms && !in_gap) out.append(b, i, 1);
  }
  out.extras().clear();
  auto w = io::create_location_writer(path);
  w->write(out);
  w->commit();
  return path;
}

config::ExperimentConfig one_class(std::vector<fs::path> data, grid::TracerWeighting w) {
  auto cfg = config::load_experiment(test::data_dir() / "mill" / "experiment.ini");
  cfg.classes.resize(1);
  cfg.classes[0].data = std::move(data);
  cfg.grid.weighting = w;
  return cfg;
}

/// The grid's centre of mass X (mm): sum of occupancy times mean X.
double x_cm(const grid::ClassGrid& g) {
  double x = 0.0;
  for (std::size_t c = 0; c < g.cell_count(); ++c) {
    const grid::CellField f = g.field(c);
    x += f.f * f.x_mm;
  }
  return x;
}

double lever_arm(const config::ExperimentConfig& cfg) {
  return pipeline::run_experiment(cfg).power[Estimator::lever_arm].value_w;
}

}  // namespace

TEST_CASE("power: fragments of one tracer are weighted by their observed time",
          "[experiment][physical]") {
  const fs::path dir = test::fresh_dir("physical_tracer");
  const auto base = config::load_experiment(test::data_dir() / "mill" / "experiment.ini");
  // Fragments of 3.3, 1.3, 11.5, 1.4 and 7.9 s.
  const fs::path f =
      fragmented_file(base, 0.0, 30000.0, {4500.0, 7000.0, 19700.0, 22300.0}, dir / "one.csv");
  const auto equal = one_class({f}, grid::TracerWeighting::equal);
  const auto r = pipeline::run_experiment(equal);
  REQUIRE(r.classes[0].source == pipeline::DataSource::locations);
  CHECK(r.classes[0].binned.tracers >= 5);  // the tracker's fragments
  CHECK(r.classes[0].binned.physical_tracers == 1);
  // One physical tracer: equal weighting is the time-weighted pool of its fragments.
  const double pooled = lever_arm(one_class({f}, grid::TracerWeighting::by_time));
  const double p = r.power[Estimator::lever_arm].value_w;
  CHECK(p == Approx(pooled).epsilon(1e-12));
  // Averaging the fragments as if they were tracers (the grid without physical ids) moves
  // the lever arm by more than 0.5 %: the short fragments would count as much as the long.
  LocationBatch traj = pipeline::class_trajectories(equal, equal.classes[0]);
  auto& extras = traj.extras();
  std::erase_if(extras, [](const ExtraColumn& c) { return c.name == "physical_tracer"; });
  const grid::BinnedClass frag =
      grid::bin_class(traj, equal.grid, pipeline::experiment_blocks(equal));
  const double x_frag = x_cm(frag.total);
  const double x_phys = x_cm(r.classes[0].binned.total);
  INFO("X_cm fragments " << x_frag << " mm, physical " << x_phys << " mm");
  CHECK(std::abs(x_frag / x_phys - 1.0) > 0.005);
}

TEST_CASE("power: two physical tracers seen for different times are averaged equally",
          "[experiment][physical]") {
  const fs::path dir = test::fresh_dir("physical_tracer_two");
  const auto base = config::load_experiment(test::data_dir() / "mill" / "experiment.ini");
  const fs::path a = fragmented_file(base, 0.0, 30000.0, {4500.0, 19700.0}, dir / "a.csv");
  const fs::path b = fragmented_file(base, 1.0, 9000.0, {3000.0}, dir / "b.csv");
  const auto both = pipeline::run_experiment(one_class({a, b}, grid::TracerWeighting::equal));
  CHECK(both.classes[0].binned.physical_tracers == 2);
  // The lever arm is linear in the occupancy: the plain mean of the two files' own.
  const double pa = lever_arm(one_class({a}, grid::TracerWeighting::equal));
  const double pb = lever_arm(one_class({b}, grid::TracerWeighting::equal));
  CHECK(both.power[Estimator::lever_arm].value_w == Approx(0.5 * (pa + pb)).epsilon(1e-9));
  // by_time pools them: the 30 s file weighs more than three times the 9 s file.
  const double pooled = lever_arm(one_class({a, b}, grid::TracerWeighting::by_time));
  CHECK(std::abs(pooled - 0.5 * (pa + pb)) > 0.2 * std::abs(pa - pb));
}
