// peptflow/sim/scene.hpp - tracer scenes: where each tracer is at every time.
//
// A scene is a list of tracers; each tracer has a motion (static point, uniform circle,
// trajectory through given points) and a relative activity. Positions are in mm in the
// camera frame (camera.hpp), times in ms from the start of the simulation, velocities in
// mm/ms (= m/s). Tracer ids are 1-based positions in the list: tracer k of the scene is
// id k in the ground truth and in the LoRs' `origin` column (simulator.hpp).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "peptflow/core/batch.hpp"

namespace peptflow::sim {

struct CameraOptions;

/// A tracer at rest.
struct StaticPoint {
  Eigen::Vector3d position{300.0, 250.0, 300.0};  ///< mm
};

/// Uniform motion on a circle: position(t) = centre + radius (cos a e1 + sin a e2) with
/// a = 2 pi rev_per_s t / 1000 + phase_rad, counter-clockwise about `axis` (right-hand
/// rule; a negative speed turns the other way). (e1, e2, axis) is right-handed; e1 is the
/// camera x axis projected on the circle's plane (the y axis if `axis` is within 25 deg of
/// x), so for axis = z: e1 = x, e2 = y and phase 0 starts at centre + (radius, 0, 0).
struct Circle {
  Eigen::Vector3d centre{300.0, 250.0, 300.0};  ///< mm
  double radius_mm = 60.0;
  double rev_per_s = 1.0;               ///< revolutions per second (rpm / 60)
  Eigen::Vector3d axis{0.0, 0.0, 1.0};  ///< normal of the circle's plane; any length > 0
  double phase_rad = 0.0;               ///< angle at t = 0
};

/// Motion through given points, linearly interpolated in time; before the first time the
/// tracer rests at the first point, after the last at the last point.
struct Trajectory {
  std::vector<double> times_ms;            ///< strictly increasing
  std::vector<Eigen::Vector3d> positions;  ///< mm, one per time
};

using Motion = std::variant<StaticPoint, Circle, Trajectory>;

/// One tracer: its motion and its activity relative to the other tracers of the scene
/// (only ratios matter; the camera's rate option fixes the absolute rate).
struct Tracer {
  Motion motion;
  double activity = 1.0;
};

/// Position and velocity of a tracer at one time.
struct TracerState {
  Eigen::Vector3d position;  ///< mm
  Eigen::Vector3d velocity;  ///< mm/ms (= m/s)
};

/// The tracers of a simulation.
struct Scene {
  std::vector<Tracer> tracers;

  /// Throws OptionError naming the offending tracer and field: no tracers; non-finite
  /// values; activity not > 0; a static point or any point of a circle outside the
  /// camera's field of view (a tracer the camera can never see would give no LoRs);
  /// radius not > 0; axis of zero length; a trajectory without points, with times not
  /// strictly increasing or with non-finite values (trajectories may leave the field of
  /// view: the camera then records none of their LoRs).
  void validate(const CameraOptions& camera) const;
};

/// Position of `motion` at time t (ms).
Eigen::Vector3d position_at(const Motion& motion, double t_ms);
/// Position and velocity of `motion` at time t (ms). A trajectory's velocity is the slope
/// of the segment containing t (the later one at a knot; 0 outside the time span).
TracerState state_at(const Motion& motion, double t_ms);

/// The circle's in-plane unit vectors (e1, e2) as documented at Circle.
void circle_basis(const Circle& circle, Eigen::Vector3d& e1, Eigen::Vector3d& e2);

/// Trajectories from a location batch (t, x, y, z; other columns ignored). With a `tracer`
/// column, one trajectory per distinct tracer value, in increasing order of that value;
/// without one, a single trajectory. Rows of one tracer must have strictly increasing
/// times. Throws OptionError naming `option` (e.g. the CLI flag of the file).
std::vector<Trajectory> trajectories_from_locations(const LocationBatch& locations,
                                                    std::string_view option = "trajectory");

/// Parses one tracer description, e.g.
///   "static position=300,250,300"
///   "circle centre=300,250,300 radius=60 rev_per_s=1 axis=0,0,1 phase_deg=0 activity=2"
///   "circle rpm=42 ..."                     (instead of rev_per_s)
///   "trajectory file=path.csv tracer=2"     (a location file; tracer= picks one tracer)
/// Fields are key=value separated by blanks or ';'; omitted fields keep the defaults of
/// StaticPoint / Circle. Throws OptionError naming `option` for a bad spec, InputError /
/// IoError for a bad file.
Tracer parse_tracer(std::string_view spec, std::string_view option = "--tracer");

/// Parses "x,y,z" into a vector; throws OptionError naming `option`.
Eigen::Vector3d parse_vector3(std::string_view text, std::string_view option);

}  // namespace peptflow::sim
