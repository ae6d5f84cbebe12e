// Mill frame: axes, signs for both rotation senses, validation.
#include "peptflow/grid/mill_frame.hpp"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include "peptflow/core/error.hpp"

using namespace peptflow;
using namespace peptflow::grid;

namespace {

MillGeometry skewed_mill(Rotation rot) {
  MillGeometry g;
  g.centre = Eigen::Vector3d(37.0, -12.5, 210.0);
  g.axis = Eigen::Vector3d(0.3, 0.2, 1.0);
  g.up = Eigen::Vector3d(0.1, 1.0, -0.25);  // not orthogonal to the axis: gets orthogonalised
  g.diameter_mm = 200.0;
  g.length_mm = 150.0;
  g.rotation = rot;
  return g;
}

}  // namespace

TEST_CASE("mill frame: shell turns +Omega about +Z and rises on +X, for ccw and cw",
          "[grid][frame]") {
  for (Rotation rot : {Rotation::ccw, Rotation::cw}) {
    for (bool skewed : {false, true}) {
      MillGeometry g = skewed ? skewed_mill(rot) : MillGeometry{};
      if (!skewed) {
        g.diameter_mm = 200.0;
        g.length_mm = 100.0;
        g.rotation = rot;
      }
      const MillFrame f(g);
      const double s = rot == Rotation::ccw ? 1.0 : -1.0;
      const double Omega = 3.0;  // rad/s
      // The shell's angular velocity in camera coordinates, by the right-hand rule.
      const Eigen::Vector3d w_cam = s * Omega * g.axis.normalized();
      // Orthonormal, right-handed.
      const Eigen::Matrix3d R = f.rotation();
      CHECK((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-12);
      CHECK(R.determinant() == Approx(1.0).margin(1e-12));
      // Y is the part of `up` across the axis: up, seen in the mill frame, has X = 0, Y > 0.
      const Eigen::Vector3d up_m = f.velocity_to_mill(g.up);
      CHECK(std::abs(up_m.x()) < 1e-12);
      CHECK(up_m.y() > 0.0);
      // Z is along +axis for ccw, -axis for cw.
      CHECK(f.z_axis().dot(g.axis.normalized()) == Approx(s));
      // Points on the shell: the shell velocity w x r seen in the mill frame is Omega z x p.
      for (double ang = -3.0; ang < 3.2; ang += 0.5) {
        const Eigen::Vector3d p_m(100.0 * std::cos(ang), 100.0 * std::sin(ang), 20.0);
        const Eigen::Vector3d p_c = f.to_camera(p_m);
        const Eigen::Vector3d v_c = w_cam.cross(p_c - g.centre);
        const Eigen::Vector3d v_m = f.velocity_to_mill(v_c);
        CHECK(v_m.x() == Approx(-Omega * p_m.y()).margin(1e-9));
        CHECK(v_m.y() == Approx(Omega * p_m.x()).margin(1e-9));
        CHECK(std::abs(v_m.z()) < 1e-9);
        CHECK((f.to_mill(p_c) - p_m).norm() < 1e-9);
      }
      // The rising side: shell at X = +R moves up; at the bottom it moves towards +X.
      const Eigen::Vector3d right = f.to_camera({100.0, 0.0, 0.0});
      const Eigen::Vector3d bottom = f.to_camera({0.0, -100.0, 0.0});
      CHECK(f.velocity_to_mill(w_cam.cross(right - g.centre)).y() > 0.0);
      CHECK(f.velocity_to_mill(w_cam.cross(bottom - g.centre)).x() > 0.0);
    }
  }
}

TEST_CASE("mill frame: explicit ccw example with the axis along camera +z", "[grid][frame]") {
  // Looking down +z (from +z towards the origin) with y up, ccw rotation about +z moves the
  // shell at the bottom (0, -R) towards +x: the charge rises on +x, so X = +x.
  MillGeometry g;
  g.diameter_mm = 100.0;
  g.length_mm = 100.0;
  g.rotation = Rotation::ccw;
  MillFrame f(g);
  CHECK((f.x_axis() - Eigen::Vector3d(1, 0, 0)).norm() < 1e-15);
  CHECK((f.z_axis() - Eigen::Vector3d(0, 0, 1)).norm() < 1e-15);
  g.rotation = Rotation::cw;  // now the shell rises on -x: X = -x, Z = -z
  MillFrame h(g);
  CHECK((h.x_axis() - Eigen::Vector3d(-1, 0, 0)).norm() < 1e-15);
  CHECK((h.z_axis() - Eigen::Vector3d(0, 0, -1)).norm() < 1e-15);
}

TEST_CASE("mill frame: batches transform positions and velocities", "[grid][frame]") {
  const MillFrame f(skewed_mill(Rotation::cw));
  LocationBatch b;
  b.add_extra("vx");
  b.add_extra("vy");
  b.add_extra("vz");
  b.push_back({1.0, 10.0, 20.0, 30.0, 0.7, 100.0});
  b.extras()[0].values[0] = 1.0;
  b.extras()[1].values[0] = -2.0;
  b.extras()[2].values[0] = 0.5;
  const LocationBatch m = f.transformed(b);
  const Eigen::Vector3d p = f.to_mill({10.0, 20.0, 30.0});
  const Eigen::Vector3d v = f.velocity_to_mill({1.0, -2.0, 0.5});
  CHECK(m(0, LocationBatch::x) == Approx(p.x()));
  CHECK(m(0, LocationBatch::y) == Approx(p.y()));
  CHECK(m(0, LocationBatch::z) == Approx(p.z()));
  CHECK(m.find_extra("vx")->values[0] == Approx(v.x()));
  CHECK(m.find_extra("vy")->values[0] == Approx(v.y()));
  CHECK(m.find_extra("vz")->values[0] == Approx(v.z()));
  CHECK(m(0, LocationBatch::t) == 1.0);
  CHECK(m(0, LocationBatch::error) == 0.7);

  LocationBatch partial;
  partial.add_extra("vx");
  partial.push_back({0, 0, 0, 0, 0, 0});
  CHECK_THROWS_AS(f.to_mill(partial), Error);
}

TEST_CASE("mill frame: validation names the option", "[grid][frame]") {
  auto option_of = [](const MillGeometry& g) {
    try {
      g.validate();
    } catch (const OptionError& e) {
      return e.option();
    }
    return std::string("none");
  };
  MillGeometry g;
  g.diameter_mm = 100;
  g.length_mm = 100;
  CHECK(option_of(g) == "none");
  MillGeometry a = g;
  a.up = Eigen::Vector3d(0, 0, 2);  // parallel to the axis
  CHECK(option_of(a) == "mill.up");
  a = g;
  a.axis = Eigen::Vector3d::Zero();
  CHECK(option_of(a) == "mill.axis");
  a = g;
  a.diameter_mm = -1;
  CHECK(option_of(a) == "mill.diameter_mm");
  a = g;
  a.length_mm = std::nan("");
  CHECK(option_of(a) == "mill.length_mm");
  a = g;
  a.centre.x() = std::numeric_limits<double>::infinity();
  CHECK(option_of(a) == "mill.centre");
  CHECK(rotation_from_string("cw") == Rotation::cw);
  CHECK_THROWS_AS(rotation_from_string("left"), OptionError);
}
