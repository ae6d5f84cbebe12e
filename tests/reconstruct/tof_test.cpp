// Time of flight in the Birmingham and robust methods: ordinary LoRs unchanged bit for bit,
// the ToF fit on simulated LoRs more precise along the camera axis, as the physics says.
#include "peptflow/core/tof.hpp"

#include <catch2/catch.hpp>
#include <cmath>

#include "peptflow/core/error.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/io/writer.hpp"
#include "peptflow/reconstruct/birmingham.hpp"
#include "peptflow/reconstruct/stream.hpp"
#include "peptflow/sim/simulator.hpp"
#include "peptflow/sim/tof.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::reconstruct;

namespace {

/// `n` LoRs of a static tracer at `at` seen by the standard camera (blur sigma 4 mm,
/// 10 % scattered, 10 % random), with time of flight of `fwhm_ps`.
LorBatch tof_lors(std::size_t n, double fwhm_ps, Eigen::Vector3d at = {300, 250, 300}) {
  sim::Scene scene;
  scene.tracers.push_back({sim::StaticPoint{at}, 1.0});
  sim::SimulationOptions so;
  so.max_lors = n;
  so.seed = 7;
  sim::Simulator simulator(scene, so);
  LorBatch lors, chunk;
  while (simulator.next(chunk, 1 << 16)) lors.append(chunk);
  sim::TofOptions to;
  to.fwhm_ps = fwhm_ps;
  sim::add_time_of_flight(lors, scene, to, 0);
  return lors;
}

std::span<const double> tof_of(const LorBatch& b) { return b.find_extra(kTofColumn)->values; }

/// RMS distance of the locations from `at` along each axis.
Eigen::Vector3d rms_error(const LocationBatch& loc, const Eigen::Vector3d& at) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < loc.size(); ++i)
    for (int k = 0; k < 3; ++k) s[k] += std::pow(loc(i, 1 + k) - at[k], 2);
  return (s / static_cast<double>(loc.size())).cwiseSqrt();
}

}  // namespace

TEST_CASE("time of flight off: ordinary LoRs give bit for bit the classic output", "[tof]") {
  const LorBatch lors = tof_lors(20000, 200);
  for (Method m : {Method::birmingham, Method::robust}) {
    BirminghamOptions o;
    o.method = m;
    const LocationBatch plain = birmingham(lors, o);
    CHECK(birmingham(lors, tof_of(lors), o) == plain);  // tof_fwhm_ps = 0: times ignored
    // The scalar ToF code with the time left out (a huge FWHM: w -> 0) is the classic fit:
    // same lines, the same point to far below the 0.4 mm precision of a sample.
    o.tof_fwhm_ps = 1e6;
    const LocationBatch wide = birmingham(lors, tof_of(lors), o);
    REQUIRE(wide.size() == plain.size());
    for (std::size_t i = 0; i < plain.size(); ++i)
      for (std::size_t c = 1; c < 4; ++c) CHECK(std::abs(wide(i, c) - plain(i, c)) < 1e-3);
  }
}

TEST_CASE("time of flight of 30 ps halves the error along the camera axis", "[tof]") {
  // Standard camera, samples of 200 LoRs (100 kept): the classic fit gets z only from the
  // lines' angles to the z axis (within ~50 deg), so z is its worst axis (0.54 mm against
  // 0.41 mm for x). 30 ps FWHM places each line to sigma_s = c 30 ps / (2 x 2.3548) = 1.9 mm
  // along it, better than the 4 mm blur across it: z, nearly along the lines, gains most
  // (peptflow_bench_tof: z 0.52 of the classic error, x and y 0.8). 1000 ps (64 mm) adds
  // little but the rejection of random lines whose ToF point is far from the tracer (within
  // 10 %). 400 samples give each RMS to 4 %: the bounds leave room for that, not for a fit
  // that ignores time of flight or one that trusts it too much.
  const Eigen::Vector3d at{300, 250, 300};
  for (Method m : {Method::birmingham, Method::robust}) {
    BirminghamOptions o;
    o.method = m;
    LorBatch lors = tof_lors(80000, 30, at);
    const Eigen::Vector3d plain = rms_error(birmingham(lors, o), at);
    o.tof_fwhm_ps = 30;
    ReconstructSummary s;
    const Eigen::Vector3d tof = rms_error(birmingham(lors, tof_of(lors), o, &s), at);
    INFO("method " << to_string(m) << ": plain " << plain.transpose() << ", ToF "
                   << tof.transpose());
    CHECK(s.locations > 390);
    CHECK(tof.z() < 0.7 * plain.z());
    CHECK(tof.z() > 0.35 * plain.z());
    CHECK(tof.x() < 0.95 * plain.x());
    CHECK(tof.y() < 0.95 * plain.y());
    lors = tof_lors(80000, 1000, at);
    o.tof_fwhm_ps = 1000;
    const Eigen::Vector3d coarse = rms_error(birmingham(lors, tof_of(lors), o), at);
    CHECK(coarse.norm() > 0.85 * plain.norm());
    CHECK(coarse.norm() < 1.05 * plain.norm());
  }
}

TEST_CASE("a time difference the camera cannot record is not used, and counted", "[tof]") {
  LorBatch lors = tof_lors(200, 100);
  std::vector<double> dt(tof_of(lors).begin(), tof_of(lors).end());
  dt[17] = 1.0;  // 1 ms: the point 150 km beyond the line
  BirminghamOptions o;
  o.tof_fwhm_ps = 100;
  ReconstructSummary s;
  const LocationBatch loc = birmingham(lors, dt, o, &s);
  CHECK(loc.size() == 1);
  CHECK(s.tof_outside_lors == 1);
  CHECK(std::abs(loc(0, LocationBatch::z) - 300.0) < 3.0);  // 4 sigma of a 100-line z fit
  dt[3] = std::nan("");
  birmingham(lors, dt, o, &s);
  CHECK(s.rejected_for(RejectReason::non_finite_input) == 1);
  CHECK_THROWS_AS(birmingham(lors, o), OptionError);  // ToF asked, none given
  o.tof_fwhm_ps = -1;
  CHECK_THROWS_AS(o.validate(), OptionError);
}

TEST_CASE("streaming time-of-flight files equals the in-memory fit", "[tof]") {
  const auto dir = test::fresh_dir("tof_stream");
  const LorBatch lors = tof_lors(5000, 300);
  {
    auto w = io::create_lor_writer(dir / "tof.h5");
    w->write(lors);
    w->commit();
  }
  BirminghamOptions o;
  o.tof_fwhm_ps = 300;
  o.chunk_rows = 777;  // samples straddle chunks
  const LocationBatch expect = birmingham(lors, tof_of(lors), o);
  auto reader = io::open_lors({dir / "tof.h5"});
  auto writer = io::create_location_writer(dir / "loc.csv");
  const ReconstructSummary s = reconstruct_stream(*reader, *writer, o);
  writer->commit();
  CHECK(s.locations == expect.size());
  CHECK(io::read_all_locations({dir / "loc.csv"}) == expect);

  LorBatch plain = lors;
  plain.extras().clear();
  {
    auto w = io::create_lor_writer(dir / "plain.h5");
    w->write(plain);
    w->commit();
  }
  auto r2 = io::open_lors({dir / "plain.h5"});
  auto w2 = io::create_location_writer(dir / "loc2.csv");
  CHECK_THROWS_WITH(reconstruct_stream(*r2, *w2, o), Catch::Contains("tof_dt"));
}

TEST_CASE("simulated time of flight: the ToF points scatter by c sigma_t / 2", "[tof][sim]") {
  const Eigen::Vector3d at{300, 250, 300};
  const double fwhm = 200;  // sigma_t = 84.9 ps: sigma_s = 12.7 mm
  const LorBatch lors = tof_lors(40000, fwhm, at);
  const auto& origin = lors.find_extra("origin")->values;
  const auto dt = tof_of(lors);
  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    if (origin[i] <= 0) continue;  // true LoRs only
    const auto r = lors.row(i);
    const Eigen::Vector3d p1(r[1], r[2], r[3]), p2(r[4], r[5], r[6]);
    const double len = (p2 - p1).norm();
    const double s1 = 0.5 * (len - kLightMmPerMs * dt[i]);
    const double e = s1 - (at - p1).dot(p2 - p1) / len;
    sum += e;
    sum2 += e * e;
    ++n;
  }
  const double sigma_s = 0.5 * kLightMmPerMs * fwhm * 1e-9 / 2.3548200450309493;
  const double mean = sum / static_cast<double>(n), sd = std::sqrt(sum2 / static_cast<double>(n));
  CHECK(n > 30000);
  CHECK(std::abs(mean) < 5 * sigma_s / std::sqrt(static_cast<double>(n)));
  CHECK(std::abs(sd / sigma_s - 1.0) < 0.03);  // 5 standard errors of 0.4 %
  // Chunks give the same column.
  LorBatch a = lors, b;
  b.append(lors, 0, 1000);
  LorBatch c;
  c.append(lors, 1000, lors.size() - 1000);
  sim::TofOptions to;
  to.fwhm_ps = fwhm;
  sim::Scene scene;
  scene.tracers.push_back({sim::StaticPoint{at}, 1.0});
  sim::add_time_of_flight(b, scene, to, 0);
  sim::add_time_of_flight(c, scene, to, 1000);
  b.append(c);
  CHECK(b == a);
}
