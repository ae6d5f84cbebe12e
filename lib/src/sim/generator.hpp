// Internal: the candidate generator of the simulator (simulator.hpp) and the model it
// reads. One Generator a thread; a Model is shared read-only. The two-face geometry is in
// generator.cpp, the ring in ring.cpp, the time slices and threads in simulator.cpp and
// producer.cpp.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "peptflow/sim/camera.hpp"
#include "peptflow/sim/random.hpp"
#include "peptflow/sim/scene.hpp"

namespace peptflow::sim::detail {

/// Per tracer: what position(t) needs, precomputed.
struct Motor {
  int kind = 0;                             // 0 static, 1 circle, 2 trajectory
  Eigen::Vector3d point, e1, e2;            // static position / circle centre and basis
  double radius = 0, omega = 0, phase = 0;  // circle: mm, rad/ms, rad
  const Trajectory* trajectory = nullptr;
  std::size_t hint = 0;  // trajectory segment of the last call
  // Circle: cos and sin of the angle of the last call (valid within a slice), advanced by
  // a rotation through the small angle step instead of calling sin and cos again.
  bool trig_valid = false;
  double last_angle = 0, cos_a = 1, sin_a = 0;
};

/// The motors of a scene's tracers, in scene order (they point into `scene`).
std::vector<Motor> make_motors(const Scene& scene);

/// One generated LoR.
struct Row {
  double v[7];
  double origin;
};

/// The constants of a simulation, shared read-only by all generators.
struct Model {
  bool ring = false;                      // CameraGeometry::ring
  double sep = 0, width = 0, height = 0;  // faces
  double radius = 0, half_length = 0;     // ring: R, L / 2
  double fov_radius = 0;                  // ring: the fan's distance from the axis
  double sigma = 0, positron_range = 0;
  double cone_cos = 0;           // faces: sampling cone cos(theta) >= cone_cos about z
  double emission_rate = 0;      // pairs per ms, all directions
  double candidate_rate = 0;     // emissions sampled (cone or sphere) + randoms, per ms
  double random_rate = 0;        // per ms
  double random_share = 0;       // random_rate / candidate_rate
  double scatter_given_hit = 0;  // P(scattered | the unscattered pair is recorded)
  double scatter_cos_min = 0;
  double slice_ms = 0;
  bool constant_rate = false;               // RateModel::constant: redraw directions until both hit
  std::vector<double> cumulative_activity;  // normalised to end at 1
};

/// The model of `camera` for tracers with these activities (slice length from
/// `candidates_per_slice`).
Model make_model(const CameraOptions& camera, const Scene& scene, double candidates_per_slice);

/// RateModel::constant: direction draws per LoR before giving up on a tracer that the
/// camera cannot see (acceptance 0); the event is then lost.
inline constexpr int kMaxDirectionDraws = 1'000'000;

/// The ring's acceptance (CameraOptions::acceptance with geometry ring).
double ring_acceptance(const CameraOptions& camera, const Eigen::Vector3d& p) noexcept;

/// What became of an emission: no LoR, a LoR, or draw a new emission at the same time.
enum class Outcome { lost, recorded, retry };

/// Generates candidates with one Rng and its own trajectory hints and model copy (one per
/// thread).
class Generator {
 public:
  Generator(const Model& m, std::vector<Motor> motors) : m_(m), motors_(std::move(motors)) {}
  Rng rng;

  /// Starts time slice `slice`: its own random stream, no state carried from before (so a
  /// slice gives the same rows whoever generates it).
  void begin_slice(std::uint64_t seed, std::uint64_t slice) {
    rng = Rng(seed, slice);
    for (auto& mo : motors_) mo.trig_valid = false;
  }

  /// One candidate emission at time t: true if it gives a recorded LoR (in `row`).
  bool candidate(double t, Row& row);

 private:
  Eigen::Vector3d tracer_position(std::size_t k, double t);
  /// Blur of a face coordinate, truncated to [0, upper].
  double blur(double value, double upper);

  // Two faces (generator.cpp).
  void faces_random(Row& row);
  Outcome faces_pair(const Eigen::Vector3d& p, std::size_t k, Row& row);
  bool faces_scatter(const Eigen::Vector3d& from, const Eigen::Vector3d& direction, bool to_face2,
                     Eigen::Vector3d& hit);
  /// A Klein-Nishina deflection of unit `direction` (the energy window's angles only).
  Eigen::Vector3d deflect(const Eigen::Vector3d& direction);

  // Ring (ring.cpp).
  void ring_random(Row& row);
  Outcome ring_pair(const Eigen::Vector3d& p, std::size_t k, Row& row);
  /// The photon from `from` along unit `d` hits the ring at `hit` (false if it leaves
  /// through an end).
  bool ring_forward(const Eigen::Vector3d& from, const Eigen::Vector3d& d,
                    Eigen::Vector3d& hit) const noexcept;
  bool in_fan(const Eigen::Vector3d& a, const Eigen::Vector3d& b) const noexcept;
  Eigen::Vector3d ring_blur(const Eigen::Vector3d& hit);

  // A copy, not a reference: the generator reads it for every candidate, and the shared
  // model lives beside the caller's counters, which change with every slice handed out.
  const Model m_;
  std::vector<Motor> motors_;
};

}  // namespace peptflow::sim::detail
