// Tests of the synthetic camera and scenes against the physics they model.
//
// Tolerances: counts are Poisson / binomial, so a count n with expectation m passes when
// |n - m| < 5 sqrt(var); means of N samples pass within 5 standard errors (plus, where
// stated, a documented model allowance). A wrong factor (FWHM taken as sigma, a rate in
// s instead of ms, a fraction of the wrong total) fails by many standard errors.
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/random.hpp"
#include "peptflow/sim/scene.hpp"
#include "peptflow/sim/simulator.hpp"
#include "sim/producer.hpp"
#include "test_util.hpp"

using namespace peptflow;
using namespace peptflow::sim;
using Eigen::Vector3d;
using peptflow::test::option_error_name;

namespace {

LorBatch generate_all(const Scene& scene, const SimulationOptions& options,
                      std::size_t chunk = 1 << 16) {
  Simulator sim(scene, options);
  LorBatch all, part;
  while (sim.next(part, chunk)) all.append(part);
  return all;
}

Vector3d endpoint1(const LorBatch& b, std::size_t i) {
  return {b(i, LorBatch::x1), b(i, LorBatch::y1), b(i, LorBatch::z1)};
}
Vector3d endpoint2(const LorBatch& b, std::size_t i) {
  return {b(i, LorBatch::x2), b(i, LorBatch::y2), b(i, LorBatch::z2)};
}

/// Perpendicular distance of point p from the line through a and b.
double distance_to_line(const Vector3d& p, const Vector3d& a, const Vector3d& b) {
  const Vector3d d = (b - a).normalized();
  const Vector3d r = p - a;
  return (r - r.dot(d) * d).norm();
}

/// Checks a count against its Poisson/binomial expectation: |n - mean| < 5 sd.
void check_count(double n, double mean, double variance) {
  INFO("count " << n << ", expected " << mean << " +- " << std::sqrt(variance));
  CHECK(std::abs(n - mean) <= 5.0 * std::sqrt(variance));
}

Scene static_scene(const Vector3d& p) { return Scene{{Tracer{StaticPoint{p}, 1.0}}}; }

}  // namespace

TEST_CASE("Rng: reproducible streams with the right moments", "[sim]") {
  Rng a(42, 7), b(42, 7), c(42, 8), d(43, 7);
  bool differs_stream = false, differs_seed = false;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t x = a.next_u64();
    REQUIRE(x == b.next_u64());
    differs_stream |= x != c.next_u64();
    differs_seed |= x != d.next_u64();
  }
  CHECK(differs_stream);
  CHECK(differs_seed);

  const int n = 1'000'000;
  Rng g(1, 0);
  double su = 0, su2 = 0, sn = 0, sn2 = 0, se = 0;
  for (int i = 0; i < n; ++i) {
    const double u = g.uniform();
    REQUIRE(u >= 0.0);
    REQUIRE(u < 1.0);
    su += u;
    su2 += u * u;
    const double z = g.normal();
    sn += z;
    sn2 += z * z;
    se += g.exponential();
  }
  // Standard errors: uniform mean sqrt(1/12/n); normal mean 1/sqrt(n), variance
  // sqrt(2/n); exponential mean 1/sqrt(n).
  CHECK(std::abs(su / n - 0.5) < 5 * std::sqrt(1.0 / 12 / n));
  CHECK(std::abs(su2 / n - 1.0 / 3) < 5 * std::sqrt(4.0 / 45 / n));
  CHECK(std::abs(sn / n) < 5 / std::sqrt(double(n)));
  CHECK(std::abs(sn2 / n - 1.0) < 5 * std::sqrt(2.0 / n));
  CHECK(std::abs(se / n - 1.0) < 5 / std::sqrt(double(n)));
}

TEST_CASE("Rng: normal and exponential tails have the right probabilities", "[sim]") {
  // Tail probabilities across the ziggurat's layers and beyond its base (r = 3.65 for the
  // normal, 7.70 for the exponential), each checked as a binomial count.
  const int n = 4'000'000;
  Rng g(9, 3);
  int z1 = 0, z2 = 0, z4 = 0, zneg = 0, e1 = 0, e3 = 0, e9 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = g.normal();
    z1 += std::abs(z) > 1.0;
    z2 += std::abs(z) > 2.0;
    z4 += std::abs(z) > 4.0;
    zneg += z < 0.0;
    const double e = g.exponential();
    REQUIRE(e >= 0.0);
    e1 += e > 1.0;
    e3 += e > 3.0;
    e9 += e > 9.0;
  }
  auto check_p = [n](int count, double p) {
    INFO("count " << count << " expected " << n * p);
    CHECK(std::abs(count - n * p) <= 5 * std::sqrt(n * p * (1 - p)));
  };
  check_p(z1, std::erfc(1.0 / std::sqrt(2.0)));
  check_p(z2, std::erfc(2.0 / std::sqrt(2.0)));
  check_p(z4, std::erfc(4.0 / std::sqrt(2.0)));
  check_p(zneg, 0.5);
  check_p(e1, std::exp(-1.0));
  check_p(e3, std::exp(-3.0));
  check_p(e9, std::exp(-9.0));
}

TEST_CASE("Camera: acceptance formula matches direct isotropic sampling", "[sim]") {
  CameraOptions cam;
  // Closed form at the centre: solid angle of a 600 x 500 face at 300 mm, over 2 pi.
  const double omega =
      4.0 * std::atan(300.0 * 250.0 / (300.0 * std::sqrt(300.0 * 300 + 250.0 * 250 + 300.0 * 300)));
  CHECK(cam.acceptance(cam.centre()) == Approx(omega / (2 * std::numbers::pi)).epsilon(1e-12));
  CHECK(cam.acceptance({300, 250, 0}) == 0.0);
  CHECK(cam.acceptance({300, 250, 600}) == 0.0);
  CHECK(cam.acceptance({300, 250, 700}) == 0.0);
  // Outside the faces' x range no line through the point can hit both faces.
  CHECK(cam.acceptance({-40, 250, 100}) == 0.0);
  CHECK(cam.acceptance({300, 510, 300}) == 0.0);

  // Monte Carlo with photons in isotropic directions over the full sphere (not the
  // simulator's cone): an independent path to the same number.
  Rng g(5, 0);
  for (const Vector3d& p : {Vector3d(300, 250, 300), Vector3d(50, 400, 120), Vector3d(10, 490, 20),
                            Vector3d(590, 10, 580)}) {
    const int n = 400'000;
    int hits = 0;
    for (int i = 0; i < n; ++i) {
      const double uz = 2 * g.uniform() - 1, phi = 2 * std::numbers::pi * g.uniform();
      const double ur = std::sqrt(1 - uz * uz);
      const Vector3d d(ur * std::cos(phi), ur * std::sin(phi), uz);
      if (d.z() == 0) continue;
      // photon +d and photon -d: one goes up to z = 600, the other down to z = 0.
      const Vector3d up = d.z() > 0 ? d : Vector3d(-d);
      const Vector3d h2 = p + (600 - p.z()) / up.z() * up;
      const Vector3d h1 = p - p.z() / up.z() * up;
      auto on_face = [](const Vector3d& h) {
        return h.x() >= 0 && h.x() <= 600 && h.y() >= 0 && h.y() <= 500;
      };
      if (on_face(h1) && on_face(h2)) ++hits;
    }
    const double a = cam.acceptance(p);
    INFO("point " << p.transpose() << " acceptance " << a);
    check_count(hits, n * a, n * a * (1 - a));
  }
}

TEST_CASE("Options: validation names the option", "[sim]") {
  auto bad_camera = [](auto mutate) {
    CameraOptions c;
    mutate(c);
    return option_error_name([&] { c.validate(); });
  };
  CHECK(bad_camera([](CameraOptions& c) { c.separation_mm = 0; }) == "separation_mm");
  CHECK(bad_camera([](CameraOptions& c) { c.face_width_mm = -1; }) == "face_width_mm");
  CHECK(bad_camera([](CameraOptions& c) { c.face_height_mm = NAN; }) == "face_height_mm");
  CHECK(bad_camera([](CameraOptions& c) { c.blur_fwhm_mm = -1; }) == "blur_fwhm_mm");
  CHECK(bad_camera([](CameraOptions& c) { c.blur_fwhm_mm = 600; }) == "blur_fwhm_mm");
  CHECK(bad_camera([](CameraOptions& c) { c.lor_rate_per_s = 0; }) == "lor_rate_per_s");
  CHECK(bad_camera([](CameraOptions& c) { c.scatter_fraction = 1.5; }) == "scatter_fraction");
  CHECK(bad_camera([](CameraOptions& c) { c.random_fraction = -0.1; }) == "random_fraction");
  CHECK(bad_camera([](CameraOptions& c) {
          c.random_fraction = 0.6;
          c.scatter_fraction = 0.6;
        }) == "scatter_fraction");
  CHECK(bad_camera([](CameraOptions& c) { c.scatter_max_angle_deg = 200; }) ==
        "scatter_max_angle_deg");
  CHECK(bad_camera([](CameraOptions& c) { c.positron_range_mm = -1; }) == "positron_range_mm");
  CHECK(bad_camera([](CameraOptions&) {}) == "(no error)");

  SimulationOptions o;
  o.duration_ms = 0.0;
  CHECK(option_error_name([&] { o.validate(); }) == "duration_ms");
  o.duration_ms.reset();
  o.max_lors = 0;
  CHECK(option_error_name([&] { o.validate(); }) == "max_lors");
  o.max_lors.reset();
  o.threads = 0;
  CHECK(option_error_name([&] { o.validate(); }) == "threads");

  const CameraOptions cam;
  CHECK(option_error_name([&] { Scene{}.validate(cam); }) == "tracers");
  CHECK(option_error_name([&] {
          static_scene({300, 250, 650}).validate(cam);
        }) == "tracer 1 position");
  // On the boundary of the field of view the acceptance is 0: rejected too.
  CHECK(cam.acceptance({0, 250, 300}) == 0.0);
  CHECK(option_error_name([&] {
          static_scene({0, 250, 300}).validate(cam);
        }) == "tracer 1 position");
  CHECK(option_error_name([&] { static_scene({1, 1, 1}).validate(cam); }) == "(no error)");
  Circle big;
  big.radius_mm = 280;  // leaves the 500 mm height
  CHECK(option_error_name([&] {
          Scene{{Tracer{Circle{}}, Tracer{big}}}.validate(cam);
        }) == "tracer 2 radius");
  Circle flat;
  flat.axis = {1, 0, 0};
  flat.radius_mm = 280;  // in the y-z plane: 280 > 250 in y
  CHECK(option_error_name([&] { Scene{{Tracer{flat}}}.validate(cam); }) == "tracer 1 radius");
  Circle zero_axis;
  zero_axis.axis = Vector3d::Zero();
  CHECK(option_error_name([&] { Scene{{Tracer{zero_axis}}}.validate(cam); }) == "tracer 1 axis");
  CHECK(option_error_name([&] {
          Scene{{Tracer{StaticPoint{}, 0.0}}}.validate(cam);
        }) == "tracer 1 activity");
  Trajectory backwards{{0.0, 10.0, 5.0}, {Vector3d(1, 1, 1), Vector3d(2, 2, 2), Vector3d(3, 3, 3)}};
  CHECK(option_error_name([&] { Scene{{Tracer{backwards}}}.validate(cam); }) ==
        "tracer 1 trajectory");
  // The simulator validates on construction.
  SimulationOptions bad;
  bad.camera.lor_rate_per_s = -5;
  CHECK(option_error_name([&] {
          Simulator(static_scene({300, 250, 300}), bad);
        }) == "lor_rate_per_s");
}

TEST_CASE("Static point: rate, fractions, faces and blur match the model", "[sim]") {
  SimulationOptions o;  // standard camera: 20,000 LoRs/s, 10 % scattered, 10 % random, sigma 4
  o.seed = 11;
  o.duration_ms = 10'000.0;
  const CameraOptions& cam = o.camera;
  const Vector3d p = cam.centre();
  const LorBatch b = generate_all(static_scene(p), o);
  const double n = static_cast<double>(b.size());
  const double expected = cam.lor_rate_per_s * *o.duration_ms / 1000.0;  // 200,000
  check_count(n, expected, expected);

  const ExtraColumn* origin = b.find_extra("origin");
  REQUIRE(origin != nullptr);
  REQUIRE(b.extras().size() == 1);
  double n_true = 0, n_scatter = 0, n_random = 0;
  double sum_d2 = 0, sum_expected_d2 = 0, sum_scatter_d = 0;
  const double sigma = cam.blur_sigma_mm();
  REQUIRE(sigma == Approx(4.0).epsilon(1e-12));
  const double w = p.z() / cam.separation_mm;
  const double s2 = sigma * sigma * ((1 - w) * (1 - w) + w * w);  // per-axis variance at z
  double previous_t = 0.0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    const double t = b(i, LorBatch::t);
    REQUIRE(t >= previous_t);
    REQUIRE(t < *o.duration_ms);
    previous_t = t;
    const Vector3d e1 = endpoint1(b, i), e2 = endpoint2(b, i);
    REQUIRE(e1.z() == 0.0);
    REQUIRE(e2.z() == cam.separation_mm);
    for (const Vector3d& e : {e1, e2}) {
      REQUIRE(e.x() >= 0.0);
      REQUIRE(e.x() <= cam.face_width_mm);
      REQUIRE(e.y() >= 0.0);
      REQUIRE(e.y() <= cam.face_height_mm);
    }
    const double o_i = origin->values[i];
    if (o_i == 1.0) {
      ++n_true;
      const double d = distance_to_line(p, e1, e2);
      sum_d2 += d * d;
      // The blurred line passes p + h, h ~ N(0, s2 I) horizontal; its squared distance
      // from p is |h|^2 - (h.u)^2 with u the line direction: mean s2 (2 - ux^2 - uy^2).
      const Vector3d u = (e2 - e1).normalized();
      sum_expected_d2 += s2 * (2.0 - u.x() * u.x() - u.y() * u.y());
    } else if (o_i == -1.0) {
      ++n_scatter;
      sum_scatter_d += distance_to_line(p, e1, e2);
    } else {
      REQUIRE(o_i == 0.0);
      ++n_random;
    }
  }
  check_count(n_scatter, n * cam.scatter_fraction,
              n * cam.scatter_fraction * (1 - cam.scatter_fraction));
  check_count(n_random, n * cam.random_fraction,
              n * cam.random_fraction * (1 - cam.random_fraction));
  // Mean squared distance: the squared distance of a 2-D Gaussian offset has sd about its
  // mean, so the standard error is mean / sqrt(n_true); allow 5 of them plus 1.5 % for the
  // truncation of the blur at the face edges (about 3 % of the hits lie within a sigma of
  // an edge there).
  const double ratio = sum_d2 / sum_expected_d2;
  INFO("mean squared distance of true LoRs / model: " << ratio);
  CHECK(std::abs(ratio - 1.0) < 5.0 / std::sqrt(n_true) + 0.015);
  // Scattered LoRs miss the tracer: their mean distance is many blur sigmas.
  CHECK(sum_scatter_d / n_scatter > 5 * sigma);
}

TEST_CASE("Static point: the true rate follows the geometric acceptance", "[sim]") {
  SimulationOptions o;
  o.camera.scatter_fraction = 0.0;
  o.camera.random_fraction = 0.0;
  o.camera.lor_rate_per_s = 50'000;
  o.duration_ms = 4'000.0;
  o.seed = 3;
  for (const Vector3d& p :
       {Vector3d(300, 250, 300), Vector3d(40, 420, 100), Vector3d(590, 5, 550)}) {
    const Scene scene = static_scene(p);
    Simulator sim(scene, o);
    const double mean = sim.expected_rate_per_ms({p}) * *o.duration_ms;
    CHECK(mean == Approx(o.camera.lor_rate_per_s * 4.0 * o.camera.acceptance(p) /
                         o.camera.acceptance(o.camera.centre())));
    LorBatch chunk;
    while (sim.next(chunk, 100'000)) {
    }
    INFO("point " << p.transpose());
    check_count(static_cast<double>(sim.summary().true_lors), mean, mean);
    CHECK(sim.summary().scattered_lors == 0);
    CHECK(sim.summary().random_lors == 0);
  }
}

TEST_CASE("Constant rate model: fixed rate and fractions wherever the tracers are", "[sim]") {
  SimulationOptions o;
  o.camera.rate_model = RateModel::constant;
  o.camera.scatter_fraction = 0.15;
  o.camera.random_fraction = 0.05;
  o.duration_ms = 5'000.0;
  o.seed = 8;
  // Off-centre tracers of unequal activity: the geometric model would give fewer LoRs.
  const Vector3d a(360, 250, 300), b(80, 60, 500);
  const Scene scene{{Tracer{StaticPoint{a}, 1.0}, Tracer{StaticPoint{b}, 3.0}}};
  Simulator sim(scene, o);
  CHECK(sim.expected_rate_per_ms({a, b}) == Approx(20.0));
  LorBatch chunk;
  double n1 = 0, n2 = 0, ns = 0, nr = 0, n = 0;
  while (sim.next(chunk, 10'000)) {
    const auto& origin = chunk.find_extra("origin")->values;
    for (std::size_t i = 0; i < chunk.size(); ++i) {
      n += 1;
      n1 += origin[i] == 1.0;
      n2 += origin[i] == 2.0;
      ns += origin[i] < 0.0;
      nr += origin[i] == 0.0;
      if (origin[i] == 1.0 || origin[i] == 2.0)
        REQUIRE(distance_to_line(origin[i] == 1.0 ? a : b, endpoint1(chunk, i),
                                 endpoint2(chunk, i)) < 6 * 4.0);
    }
  }
  const double expected = 20.0 * 5'000.0;
  check_count(n, expected, expected);
  check_count(nr, n * 0.05, n * 0.05 * 0.95);
  check_count(ns, n * 0.15, n * 0.15 * 0.85);
  // True LoRs split by activity share alone: 1 : 3.
  check_count(n1, (n1 + n2) * 0.25, (n1 + n2) * 0.25 * 0.75);
  CHECK(option_error_name([] { rate_model_from_string("flat", "--rate-model"); }) ==
        "--rate-model");
  CHECK(rate_model_from_string(to_string(RateModel::constant)) == RateModel::constant);
}

TEST_CASE("Determinism: same seed same rows for any chunk size; seeds differ", "[sim]") {
  Circle c;
  c.rev_per_s = 3.0;
  SimulationOptions o;
  o.seed = 2024;
  o.max_lors = 5'000;
  o.camera.positron_range_mm = 0.5;
  const Scene scene{{Tracer{c, 1.0}, Tracer{StaticPoint{{200, 200, 250}}, 0.5}}};
  const LorBatch all = generate_all(scene, o, 1 << 20);
  REQUIRE(all.size() == 5'000);
  CHECK(generate_all(scene, o, 1) == all);
  CHECK(generate_all(scene, o, 1000) == all);
  CHECK(generate_all(scene, o, 777) == all);

  // A longer stream starts with the same rows.
  SimulationOptions longer = o;
  longer.max_lors = 12'345;
  LorBatch prefix;
  const LorBatch more = generate_all(scene, longer, 4096);
  prefix.append(more, 0, 5'000);
  CHECK(prefix == all);

  // Parallel slice generation gives the same rows, with either limit.
  for (unsigned threads : {2u, 3u}) {
    SimulationOptions par = o;
    par.threads = threads;
    CHECK(generate_all(scene, par, 999) == all);
    SimulationOptions timed = o;
    timed.max_lors.reset();
    timed.duration_ms = 1234.5;
    timed.camera.lor_rate_per_s = 200'000;  // about 80 slices: several parallel rounds
    const LorBatch serial_timed = generate_all(scene, timed, 500);
    REQUIRE(serial_timed.size() > 150'000);
    timed.threads = threads;
    Simulator sim(scene, timed);
    LorBatch par_timed, part;
    while (sim.next(part, 1 << 12)) par_timed.append(part);
    CHECK(par_timed == serial_timed);
    CHECK(sim.summary().lors() == serial_timed.size());
    CHECK(sim.summary().time_ms == 1234.5);
  }

  SimulationOptions other = o;
  other.seed = 2025;
  const LorBatch different = generate_all(scene, other);
  REQUIRE(different.size() == all.size());
  std::size_t same = 0;
  for (std::size_t i = 0; i < all.size(); ++i)
    same += all(i, LorBatch::x1) == different(i, LorBatch::x1);
  CHECK(same == 0);
}

TEST_CASE("a worker's slice is published into a slot value for value", "[sim]") {
  // Streaming stores (producer.cpp): every size, odd byte counts (uint32 `tried`, 7 doubles a
  // row), and a slot that held a larger slice before, which keeps its allocation.
  detail::SliceRows slot;
  for (const std::size_t rows : {40u, 1u, 3u, 0u, 17u, 1000u, 2u}) {
    detail::SliceRows staged;
    for (std::size_t r = 0; r < rows; ++r) {
      for (int c = 0; c < 7; ++c) staged.core.push_back(1e3 * static_cast<double>(r) + c + 0.25);
      staged.origin.push_back(r % 3 == 0 ? 1.0 : -1.0);
      staged.tried.push_back(static_cast<std::uint32_t>(3 * r + 1));
    }
    staged.candidates = static_cast<std::uint32_t>(3 * rows + 5);
    staged.true_lors = rows, staged.scattered_lors = 2, staged.random_lors = 3;
    staged.slice_start = 12.5 * static_cast<double>(rows);
    detail::publish_slice(staged, slot);
    INFO(rows << " rows");
    CHECK(slot.core == staged.core);
    CHECK(slot.origin == staged.origin);
    CHECK(slot.tried == staged.tried);
    CHECK(slot.candidates == staged.candidates);
    CHECK((slot.true_lors == rows && slot.scattered_lors == 2 && slot.random_lors == 3));
    CHECK(slot.slice_start == staged.slice_start);
  }
}

TEST_CASE("Circle: truth lies on the circle at the right angular speed", "[sim]") {
  Circle c;
  c.centre = {310, 240, 290};
  c.radius_mm = 60;
  c.rev_per_s = 1.5;
  c.axis = {0, 1, 1};  // tilted plane
  c.phase_rad = 0.3;
  const Scene scene{{Tracer{c}}};
  const TruthOptions topt{0.5, 2000.0};
  const LocationBatch truth = sample_truth(scene, topt);
  REQUIRE(truth.size() == 4001);  // t = 0, 0.5, ..., 2000 inclusive
  const ExtraColumn* tracer = truth.find_extra("tracer");
  const ExtraColumn* vx = truth.find_extra("vx");
  REQUIRE(tracer);
  REQUIRE(vx);
  const Vector3d n = c.axis.normalized();
  const double omega = 2 * std::numbers::pi * 1.5 / 1000.0;  // rad/ms
  Vector3d e1, e2;
  circle_basis(c, e1, e2);
  CHECK(std::abs(e1.dot(n)) < 1e-12);
  CHECK(std::abs(e2.dot(n)) < 1e-12);
  CHECK(e1.cross(e2).dot(n) == Approx(1.0));
  for (std::size_t i = 0; i < truth.size(); ++i) {
    const double t = truth(i, LocationBatch::t);
    REQUIRE(t == Approx(0.5 * static_cast<double>(i)));
    REQUIRE(tracer->values[i] == 1.0);
    const Vector3d r = Vector3d(truth(i, 1), truth(i, 2), truth(i, 3)) - c.centre;
    REQUIRE(r.norm() == Approx(60.0).epsilon(1e-12));
    REQUIRE(std::abs(r.dot(n)) < 1e-9);
    // Angle in the (e1, e2) frame advances at omega from the phase.
    double expected = std::remainder(omega * t + 0.3, 2 * std::numbers::pi);
    double got = std::atan2(r.dot(e2), r.dot(e1));
    REQUIRE(std::abs(std::remainder(got - expected, 2 * std::numbers::pi)) < 1e-9);
    // Speed = radius x omega (mm/ms).
    const Vector3d v(vx->values[i], truth.extras()[2].values[i], truth.extras()[3].values[i]);
    REQUIRE(v.norm() == Approx(60.0 * omega).epsilon(1e-12));
    REQUIRE(std::abs(v.dot(r)) < 1e-9);
  }
  // Counter-clockwise about the axis: (r x v) points along n.
  const Vector3d r0 = Vector3d(truth(0, 1), truth(0, 2), truth(0, 3)) - c.centre;
  const Vector3d v0(vx->values[0], truth.extras()[2].values[0], truth.extras()[3].values[0]);
  CHECK(r0.cross(v0).dot(n) > 0);

  // True LoRs pass close to the tracer's position at their own time.
  SimulationOptions o;
  o.camera.blur_fwhm_mm = 0.0;
  o.max_lors = 2000;
  const LorBatch lors = generate_all(scene, o);
  const ExtraColumn* origin = lors.find_extra("origin");
  int checked = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    if (origin->values[i] != 1.0) continue;
    const Vector3d p = position_at(c, lors(i, LorBatch::t));
    REQUIRE(distance_to_line(p, endpoint1(lors, i), endpoint2(lors, i)) < 1e-9);
    ++checked;
  }
  CHECK(checked > 1000);
}

TEST_CASE("Several tracers: LoR shares follow activity x acceptance; truth per tracer", "[sim]") {
  const Vector3d a(300, 250, 300), b(100, 100, 150);
  const Scene scene{{Tracer{StaticPoint{a}, 1.0}, Tracer{StaticPoint{b}, 3.0}}};
  SimulationOptions o;
  o.camera.random_fraction = 0.0;
  o.camera.scatter_fraction = 0.0;
  o.camera.blur_fwhm_mm = 0.0;
  o.duration_ms = 5000.0;
  const LorBatch lors = generate_all(scene, o);
  const ExtraColumn* origin = lors.find_extra("origin");
  double n1 = 0, n2 = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const Vector3d& p = origin->values[i] == 1.0 ? a : b;
    REQUIRE((origin->values[i] == 1.0 || origin->values[i] == 2.0));
    (origin->values[i] == 1.0 ? n1 : n2) += 1;
    REQUIRE(distance_to_line(p, endpoint1(lors, i), endpoint2(lors, i)) < 1e-9);
  }
  const CameraOptions& cam = o.camera;
  const double per_ms = cam.lor_rate_per_s / 1000.0 / cam.acceptance(cam.centre());
  const double m1 = per_ms * 0.25 * cam.acceptance(a) * 5000.0;
  const double m2 = per_ms * 0.75 * cam.acceptance(b) * 5000.0;
  check_count(n1, m1, m1);
  check_count(n2, m2, m2);

  const LocationBatch truth = sample_truth(scene, {10.0, 100.0});
  REQUIRE(truth.size() == 22);
  for (std::size_t i = 0; i < truth.size(); ++i) {
    CHECK(truth.find_extra("tracer")->values[i] == static_cast<double>(i % 2 + 1));
    CHECK(truth(i, LocationBatch::t) == 10.0 * static_cast<double>(i / 2));
    CHECK(truth(i, LocationBatch::error) == 0.0);
  }
}

TEST_CASE("Trajectory: linear interpolation, holds at the ends, from location batches", "[sim]") {
  LocationBatch loc;
  loc.add_extra("tracer");
  // tracer 7: two points; tracer 2: three points (interleaved rows).
  loc.push_back({0, 100, 100, 100, 0, 0}, 7);
  loc.push_back({0, 200, 200, 200, 0, 0}, 2);
  loc.push_back({10, 110, 100, 100, 0, 0}, 2);
  loc.push_back({20, 100, 300, 100, 0, 0}, 7);
  loc.push_back({30, 110, 100, 400, 0, 0}, 2);
  const auto trajectories = trajectories_from_locations(loc);
  REQUIRE(trajectories.size() == 2);
  const Trajectory& t2 = trajectories[0];  // tracer 2 first (increasing id)
  const Trajectory& t7 = trajectories[1];
  REQUIRE(t2.times_ms.size() == 3);
  REQUIRE(t7.times_ms.size() == 2);
  CHECK(position_at(t7, 5.0).isApprox(Vector3d(100, 150, 100)));
  CHECK(position_at(t7, -5.0).isApprox(Vector3d(100, 100, 100)));
  CHECK(position_at(t7, 50.0).isApprox(Vector3d(100, 300, 100)));
  CHECK(position_at(t2, 5.0).isApprox(Vector3d(155, 150, 150)));
  CHECK(position_at(t2, 20.0).isApprox(Vector3d(110, 100, 250)));
  CHECK(state_at(t2, 20.0).velocity.isApprox(Vector3d(0, 0, 15)));

  // The simulator's LoRs follow the trajectory too.
  SimulationOptions o;
  o.camera.blur_fwhm_mm = 0.0;
  o.camera.random_fraction = 0.0;
  o.camera.scatter_fraction = 0.0;
  o.camera.lor_rate_per_s = 1e6;
  o.duration_ms = 40.0;
  const Scene scene{{Tracer{t2}}};
  const LorBatch lors = generate_all(scene, o, 100);
  REQUIRE(lors.size() > 10'000);
  for (std::size_t i = 0; i < lors.size(); ++i)
    REQUIRE(distance_to_line(position_at(t2, lors(i, 0)), endpoint1(lors, i), endpoint2(lors, i)) <
            1e-9);

  LocationBatch unordered;
  unordered.push_back({5, 1, 1, 1, 0, 0});
  unordered.push_back({5, 2, 2, 2, 0, 0});
  CHECK(option_error_name([&] { trajectories_from_locations(unordered, "--trajectory"); }) ==
        "--trajectory");
}

TEST_CASE("Positron range: exponential displacement widens true LoRs as modelled", "[sim]") {
  SimulationOptions o;
  o.camera.blur_fwhm_mm = 0.0;
  o.camera.random_fraction = 0.0;
  o.camera.scatter_fraction = 0.0;
  o.camera.positron_range_mm = 1.5;
  o.max_lors = 100'000;
  const Vector3d p(300, 250, 300);
  const LorBatch lors = generate_all(static_scene(p), o);
  // Displacement r u, r ~ Exp(mean L), u isotropic and independent of the line direction:
  // the squared distance of the tracer from the line is r^2 |u_perp|^2, mean 2 L^2 x 2/3.
  double sum = 0, sum_sq = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    const double d2 = std::pow(distance_to_line(p, endpoint1(lors, i), endpoint2(lors, i)), 2);
    sum += d2;
    sum_sq += d2 * d2;
  }
  const double n = static_cast<double>(lors.size());
  const double mean = sum / n, se = std::sqrt((sum_sq / n - mean * mean) / n);
  const double expected = 4.0 / 3.0 * 1.5 * 1.5;
  INFO("mean squared distance " << mean << " +- " << se << ", model " << expected);
  CHECK(std::abs(mean - expected) < 5 * se);
}

TEST_CASE("Scatter: deflected photons still reach their faces; angle bound honoured", "[sim]") {
  SimulationOptions o;
  o.camera.blur_fwhm_mm = 0.0;
  o.camera.random_fraction = 0.0;
  o.camera.scatter_fraction = 1.0;
  o.camera.scatter_max_angle_deg = 20.0;
  o.max_lors = 20'000;
  const Vector3d p(300, 250, 300);
  const LorBatch lors = generate_all(static_scene(p), o);
  // Every LoR is scattered: one endpoint is on the unscattered line through p, so the
  // line misses p, but (bounded scatter angle) only by a limited amount: the scatter point
  // is at most 300 / cos(52.5 deg) ~ 500 mm from p, deflected by at most 20 degrees.
  const ExtraColumn* origin = lors.find_extra("origin");
  double sum = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    REQUIRE(origin->values[i] == -1.0);
    const double d = distance_to_line(p, endpoint1(lors, i), endpoint2(lors, i));
    REQUIRE(d < 500.0 * std::sin(20.0 * std::numbers::pi / 180.0) + 1e-6);
    sum += d;
  }
  CHECK(sum / static_cast<double>(lors.size()) > 5.0);
}

TEST_CASE("parse_tracer: specs and their errors", "[sim]") {
  const Tracer s = parse_tracer("static position=10,20,30 activity=2");
  REQUIRE(std::holds_alternative<StaticPoint>(s.motion));
  CHECK(std::get<StaticPoint>(s.motion).position.isApprox(Vector3d(10, 20, 30)));
  CHECK(s.activity == 2.0);
  const Tracer c =
      parse_tracer("circle;centre=300,250,300;radius=50;rpm=42;axis=1,0,0;phase_deg=90");
  const Circle& circle = std::get<Circle>(c.motion);
  CHECK(circle.radius_mm == 50.0);
  CHECK(circle.rev_per_s == Approx(0.7));
  CHECK(circle.phase_rad == Approx(std::numbers::pi / 2));
  CHECK(circle.axis.isApprox(Vector3d(1, 0, 0)));
  CHECK(option_error_name([] { parse_tracer("spiral"); }) == "--tracer");
  CHECK(option_error_name([] { parse_tracer("circle radius=abc"); }) == "--tracer");
  CHECK(option_error_name([] { parse_tracer("circle colour=red"); }) == "--tracer");
  CHECK(option_error_name([] { parse_tracer("static position=1,2"); }) == "--tracer");
  CHECK(option_error_name([] { parse_tracer("circle rpm=1 rev_per_s=1"); }) == "--tracer");
  CHECK(option_error_name([] { parse_tracer("trajectory"); }) == "--tracer");
}

TEST_CASE("Limits: duration and count stop the stream; next() replaces the batch", "[sim]") {
  SimulationOptions o;
  o.duration_ms = 50.0;
  Simulator sim(static_scene({300, 250, 300}), o);
  LorBatch b;
  b.add_extra("junk");
  b.push_back({1, 2, 3, 4, 5, 6, 7});
  std::size_t total = 0;
  while (sim.next(b, 64)) {
    REQUIRE(b.size() <= 64);
    REQUIRE(b.extra_names() == std::vector<std::string>{"origin"});
    total += b.size();
  }
  CHECK(b.empty());
  CHECK(total == sim.summary().lors());
  CHECK(sim.summary().time_ms == 50.0);
  CHECK_FALSE(sim.next(b, 64));
  CHECK_THROWS_AS(sim.next(b, 0), OptionError);
}
