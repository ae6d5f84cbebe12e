// Tests of the ring camera (CameraGeometry::ring) against the physics it models, and of the
// threaded simulator's output against the single-thread one.
//
// Tolerances as in sim_test.cpp: counts within 5 sd of their Poisson / binomial
// expectation; reconstructed positions within bounds derived from the blur (stated at each
// check). Geometry identities (endpoints on the cylinder) hold to rounding (1e-9 mm).
#include <Eigen/Geometry>
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <string>

#include "peptflow/core/error.hpp"
#include "peptflow/io/ecat.hpp"
#include "peptflow/io/reader.hpp"
#include "peptflow/reconstruct/reconstruct.hpp"
#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/evaluate.hpp"
#include "peptflow/sim/random.hpp"
#include "peptflow/sim/simulator.hpp"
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

SimulationOptions ring_options() {
  SimulationOptions o;
  o.camera.geometry = CameraGeometry::ring;
  return o;
}

Scene static_scene(const Vector3d& p) { return Scene{{Tracer{StaticPoint{p}, 1.0}}}; }

void check_count(double n, double mean, double variance) {
  INFO("count " << n << ", expected " << mean << " +- " << std::sqrt(variance));
  CHECK(std::abs(n - mean) <= 5.0 * std::sqrt(variance));
}

/// Distance from the z axis of the transverse projection of the line a-b.
double line_axis_distance(const LorBatch& b, std::size_t i) {
  const double ax = b(i, LorBatch::x1), ay = b(i, LorBatch::y1);
  const double bx = b(i, LorBatch::x2), by = b(i, LorBatch::y2);
  return std::abs(ax * by - ay * bx) / std::hypot(bx - ax, by - ay);
}

}  // namespace

TEST_CASE("Ring: HR++ defaults are the ECAT reader's geometry", "[sim][ring]") {
  const io::EcatOptions e;
  const CameraOptions c;
  CHECK(c.ring_radius_mm == e.ring_radius_mm + e.depth_of_interaction_mm);  // 419 mm
  CHECK(c.ring_length_mm == Approx(e.rings * e.ring_spacing_mm));           // 232.8 mm
  // The reader's bins reach |tang| < bins / 2: a chord R |sin(pi tang / N)| from the axis.
  CHECK(c.ring_fov_radius_mm == Approx(419.0 * std::sin(std::numbers::pi / 4)));
  CameraOptions ring = c;
  ring.geometry = CameraGeometry::ring;
  CHECK(ring.centre() == Vector3d::Zero());
  CHECK(ring.in_field_of_view({0, 418, 116}));
  CHECK_FALSE(ring.in_field_of_view({0, 0, 116.5}));
  CHECK_FALSE(ring.in_field_of_view({300, 300, 0}));  // 424 mm from the axis
  CHECK(camera_geometry_from_string("ring") == CameraGeometry::ring);
  CHECK(option_error_name([] { camera_geometry_from_string("cube", "--camera"); }) == "--camera");
  ring.ring_fov_radius_mm = 500;
  CHECK(option_error_name([&] { ring.validate(); }) == "ring_fov_radius_mm");
  ring.ring_fov_radius_mm = 296;
  ring.blur_fwhm_mm = 300;
  CHECK(option_error_name([&] { ring.validate(); }) == "blur_fwhm_mm");
  SimulationOptions o = ring_options();
  CHECK(option_error_name([&] { Simulator(static_scene({0, 0, 200}), o); }) == "tracer 1 position");
  // A circle of 60 mm about a centre 380 mm from the axis reaches 440 mm: outside.
  CHECK(option_error_name([&] {
          Simulator(Scene{{Tracer{Circle{{380, 0, 0}}, 1.0}}}, o);
        }) == "tracer 1 radius");
}

TEST_CASE("Ring: acceptance, closed form on the axis and direct sampling elsewhere",
          "[sim][ring]") {
  CameraOptions cam;
  cam.geometry = CameraGeometry::ring;
  const double h = 0.5 * cam.ring_length_mm, r = cam.ring_radius_mm;
  CHECK(cam.acceptance({0, 0, 0}) == Approx(h / std::hypot(r, h)).epsilon(1e-12));  // 0.268
  CHECK(cam.acceptance({0, 0, 117}) == 0.0);
  CHECK(cam.acceptance({420, 0, 0}) == 0.0);
  // Isotropic lines through p: hits on the cylinder within |z| <= h, line in the fan.
  Rng g(7, 0);
  for (const Vector3d& p : {Vector3d(150, -80, 40), Vector3d(0, 320, -100), Vector3d(5, 0, 0)}) {
    const int n = 400000;
    int hits = 0;
    for (int i = 0; i < n; ++i) {
      const double uz = 2 * g.uniform() - 1, phi = 2 * std::numbers::pi * g.uniform();
      const Vector3d d(std::sqrt(1 - uz * uz) * std::cos(phi),
                       std::sqrt(1 - uz * uz) * std::sin(phi), uz);
      const double a = d.x() * d.x() + d.y() * d.y(), b = p.x() * d.x() + p.y() * d.y();
      const double c = p.x() * p.x() + p.y() * p.y() - r * r;
      const double q = std::sqrt(b * b - a * c);
      const double z2 = p.z() + (-b + q) / a * d.z(), z1 = p.z() + (-b - q) / a * d.z();
      const double axis = std::abs(p.x() * d.y() - p.y() * d.x()) / std::sqrt(a);
      hits += std::abs(z1) <= h && std::abs(z2) <= h && axis <= cam.ring_fov_radius_mm;
    }
    const double expect = cam.acceptance(p);
    INFO("p = " << p.transpose() << ": sampled " << double(hits) / n << ", formula " << expect);
    // Binomial sd (< 7e-4) plus the quadrature's allowance (1e-4, camera.hpp).
    CHECK(std::abs(double(hits) / n - expect) < 5 * std::sqrt(expect * (1 - expect) / n) + 1e-4);
  }
}

TEST_CASE("Ring: endpoints on the cylinder, fractions and rate as set", "[sim][ring]") {
  SimulationOptions o = ring_options();
  o.camera.scatter_fraction = 0.15;
  o.camera.random_fraction = 0.25;
  o.duration_ms = 5000;
  const Vector3d p(40, -25, 10);
  const LorBatch lors = generate_all(static_scene(p), o);
  const double r = o.camera.ring_radius_mm, h = 0.5 * o.camera.ring_length_mm;
  const ExtraColumn* origin = lors.find_extra(kOriginColumn);
  REQUIRE(origin != nullptr);
  std::size_t randoms = 0, scattered = 0, off_cylinder = 0, outside_fan = 0;
  for (std::size_t i = 0; i < lors.size(); ++i) {
    for (int e : {LorBatch::x1, LorBatch::x2}) {
      if (std::abs(std::hypot(lors(i, e), lors(i, e + 1)) - r) > 1e-9) ++off_cylinder;
      if (std::abs(lors(i, e + 2)) > h) ++off_cylinder;
    }
    // The fan is tested before blur: a recorded line is at most a few sigma beyond it.
    if (line_axis_distance(lors, i) > o.camera.ring_fov_radius_mm + 6 * 4.0) ++outside_fan;
    randoms += origin->values[i] == 0.0;
    scattered += origin->values[i] < 0.0;
  }
  CHECK(off_cylinder == 0);
  CHECK(outside_fan == 0);
  // The geometric rate at p: randoms + (trues + scattered) x acceptance(p) / acceptance(0).
  const double acc = o.camera.acceptance(p) / o.camera.acceptance({0, 0, 0});
  const double rate = o.camera.lor_rate_per_s * (0.25 + 0.75 * acc);  // per s
  check_count(double(lors.size()), 5.0 * rate, 5.0 * rate);
  const double f_random = 0.25 / (0.25 + 0.75 * acc);
  const double n = double(lors.size());
  check_count(double(randoms), n * f_random, n * f_random * (1 - f_random));
  const double f_scatter = 0.15 * acc / (0.25 + 0.75 * acc);
  check_count(double(scattered), n * f_scatter, n * f_scatter * (1 - f_scatter));
}

TEST_CASE("Ring: constant rate model gives exactly the fractions asked", "[sim][ring]") {
  SimulationOptions o = ring_options();
  o.camera.rate_model = RateModel::constant;
  o.camera.scatter_fraction = 0.3;
  o.camera.random_fraction = 0.3;
  o.max_lors = 50000;
  const LorBatch lors = generate_all(static_scene({0, 200, -80}), o);
  REQUIRE(lors.size() == 50000);
  const ExtraColumn* origin = lors.find_extra(kOriginColumn);
  std::size_t randoms = 0, scattered = 0;
  for (double v : origin->values) randoms += v == 0.0, scattered += v < 0.0;
  check_count(double(randoms), 15000, 50000 * 0.3 * 0.7);
  check_count(double(scattered), 15000, 50000 * 0.3 * 0.7);
}

TEST_CASE("Ring: a static source reconstructs within the blur's error (birmingham, robust)",
          "[sim][ring]") {
  // sigma 4 mm per endpoint coordinate: a line misses the source by ~ 4 / sqrt(2) = 2.8 mm
  // (rms, per transverse axis), so a fit of ~100 kept lines is good to ~ 0.3 mm per axis; the
  // bounds below are about 2x the rms expected and a mean bias of 0.25 mm (0.1 x sigma).
  SimulationOptions o = ring_options();
  o.camera.rate_model = RateModel::constant;
  o.max_lors = 60000;
  const Vector3d p(60, -35, 25);
  const Scene scene = static_scene(p);
  const LorBatch lors = generate_all(scene, o);
  for (auto method :
       {reconstruct::ReconstructMethod::birmingham, reconstruct::ReconstructMethod::robust}) {
    reconstruct::ReconstructOptions ro;
    ro.method = method;
    ro.sample_size = 200;
    ro.birmingham.fopt = 0.5;
    const LocationBatch locs = reconstruct::reconstruct(lors, ro);
    REQUIRE(locs.size() == 300);
    const TruthErrors e = errors_against_scene(locs, scene);
    INFO("method " << reconstruct::to_string(method) << ": rms x " << e.rms_x << " y " << e.rms_y
                   << " z " << e.rms_z);
    CHECK(e.rms_3d < 1.5);
    Vector3d mean = Vector3d::Zero();
    for (std::size_t i = 0; i < locs.size(); ++i)
      mean +=
          Vector3d(locs(i, LocationBatch::x), locs(i, LocationBatch::y), locs(i, LocationBatch::z));
    mean /= double(locs.size());
    CHECK((mean - p).norm() < 0.25);
  }
}

TEST_CASE("Ring: the multi method finds two tracers in the ring", "[sim][ring]") {
  // The multi method's field of view is the bounding box of a sample's endpoints: for the
  // ring the box around the cylinder, which holds every point of the ring's field of view.
  SimulationOptions o = ring_options();
  o.camera.rate_model = RateModel::constant;
  o.max_lors = 40000;
  const Scene scene{
      {Tracer{StaticPoint{{-80, 50, 30}}, 1.0}, Tracer{StaticPoint{{90, -40, -20}}, 1.0}}};
  const LorBatch lors = generate_all(scene, o);
  reconstruct::ReconstructOptions ro;
  ro.method = reconstruct::ReconstructMethod::multi;
  ro.sample_size = 400;
  ro.multi.tracers = 2;
  const LocationBatch locs = reconstruct::reconstruct(lors, ro);
  REQUIRE(locs.size() >= 150);  // 100 samples, 2 tracers each
  const TruthErrors e = errors_against_scene(locs, scene);
  INFO("rms " << e.rms_3d << ", per tracer " << e.per_tracer[0] << " / " << e.per_tracer[1]);
  CHECK(e.rms_3d < 1.5);
  CHECK(e.per_tracer[0] >= 75);
  CHECK(e.per_tracer[1] >= 75);
}

TEST_CASE("Ring: LoRs through the ECAT encoder and reader reconstruct to the source",
          "[sim][ring]") {
  // The simulator and the ECAT reader share the frame: simulated LoRs snapped to the
  // HR++ detectors (pitch 4.57 mm tangential, 4.85 mm axial) still meet at the source.
  SimulationOptions o = ring_options();
  o.camera.rate_model = RateModel::constant;
  o.camera.ring_fov_radius_mm = 270;  // within the reader's 296 mm after blur
  o.camera.scatter_fraction = o.camera.random_fraction = 0.0;
  o.max_lors = 20000;
  const Vector3d p(-45, 70, -30);
  LorBatch lors = generate_all(static_scene(p), o);
  lors.extras().clear();
  const auto dir = test::fresh_dir("ring_ecat");
  test::write_file(dir / "ring_1.lm", [&] {
    const auto bytes = io::encode_ecat(lors);
    return std::string(bytes.begin(), bytes.end());
  }());
  const LorBatch back = io::read_all_lors({dir / "ring_1.lm"});
  REQUIRE(back.size() == lors.size());
  reconstruct::ReconstructOptions ro;
  ro.sample_size = 200;
  const LocationBatch locs = reconstruct::reconstruct(back, ro);
  const TruthErrors e = errors_against_scene(locs, static_scene(p));
  INFO("rms " << e.rms_x << " " << e.rms_y << " " << e.rms_z);
  CHECK(e.rms_3d < 1.5);  // snapping adds ~ pitch / sqrt(12) = 1.3 mm per endpoint axis
}

TEST_CASE("Threads: the same rows for every thread count (ring and faces, both limits)",
          "[sim][threads]") {
  for (auto geometry : {CameraGeometry::faces, CameraGeometry::ring}) {
    SimulationOptions o;
    o.camera.geometry = geometry;
    o.camera.positron_range_mm = 0.5;
    const Scene scene{{Tracer{Circle{o.camera.centre(), 50.0, 2.0}, 1.0},
                       Tracer{StaticPoint{o.camera.centre() + Vector3d(20, 10, 5)}, 0.5}}};
    o.max_lors = 70001;
    const LorBatch one = generate_all(scene, o, 4099);
    SimulationOptions timed = o;
    timed.max_lors.reset();
    timed.duration_ms = 1234.5;
    const LorBatch one_timed = generate_all(scene, timed, 1000);
    for (unsigned threads : {2u, 3u, 5u}) {
      INFO("geometry " << to_string(geometry) << ", threads " << threads);
      o.threads = timed.threads = threads;
      CHECK(generate_all(scene, o, 777) == one);
      CHECK(generate_all(scene, timed, 65536) == one_timed);
      Simulator a(scene, o), b(scene, [&] {
        SimulationOptions s = o;
        s.threads = 1;
        return s;
      }());
      LorBatch x, y;
      while (a.next(x, 5000)) {
      }
      while (b.next(y, 5000)) {
      }
      CHECK(a.summary().true_lors == b.summary().true_lors);
      CHECK(a.summary().random_lors == b.summary().random_lors);
      CHECK(a.summary().scattered_lors == b.summary().scattered_lors);
    }
  }
}
