// peptflow/sim/camera.hpp - the synthetic positron camera: two parallel detector faces
// (CameraGeometry::faces, the default) or a ring of detectors (CameraGeometry::ring).
//
// Two faces. Camera frame (millimetres), the frame of the Birmingham text format: face 1 is the
// rectangle [0, face_width_mm] x [0, face_height_mm] of the plane z = 0, face 2 the same
// rectangle of the plane z = separation_mm. A LoR's first endpoint (x1, y1, z1 = 0) is on
// face 1, its second (x2, y2, z2 = separation) on face 2. The field of view is the box
// between the faces; its centre is (width / 2, height / 2, separation / 2).
//
// Ring. The frame of the ECAT HR++ reader (io/ecat_options.hpp): the detectors form the
// cylinder x^2 + y^2 = ring_radius_mm^2, -L/2 <= z <= L/2 (L = ring_length_mm), axis z,
// centre at the origin. Both endpoints of a LoR lie on that cylinder. The defaults are the
// HR++ of PEPT Cape Town as the ECAT reader has it: radius 412 + 7 mm (inner radius plus
// mean depth of interaction), 48 rings 4.85 mm apart (L = 232.8 mm), and only LoRs that
// pass within ring_fov_radius_mm of the axis are recorded (the scanner's coincidence fan:
// the reader's 288 bins of 576 detectors reach R sin(pi 288 / (2 576)) = 296.3 mm). The
// field of view is the open cylinder r < ring_radius_mm, |z| < L/2.
//
// Everything below holds for both geometries; where a sentence names faces, the ring's
// version is given in brackets [ring: ...].
//
// What the model contains (and nothing more; each part can be switched off):
// - Emission: a positron annihilates into two back-to-back 511 keV photons in an isotropic
//   direction. A pair is recorded only if both photons hit their faces: the acceptance
//   is geometric, so a tracer near the edge of the field of view yields fewer LoRs (see
//   acceptance()). No attenuation, no dead time, no acollinearity.
// - Detector blur: each recorded endpoint is the true hit plus a Gaussian error on x and y
//   of the face (standard deviation sigma = FWHM / 2.3548), truncated to the face (a
//   detector reports positions on its crystals only: a draw that falls outside is
//   redrawn, which biases positions within about a sigma of the edges slightly inward).
//   [ring: a Gaussian error along the tangent, the point then put back on the cylinder
//   radially (an arc error within 1e-4 of the tangent's for sigma = 4 mm), and a Gaussian
//   error along z truncated to the ring's length.]
// - Scattered LoRs: one of the two photons (each with probability 1/2) is Compton
//   scattered once on its way, at a point uniformly distributed along its straight path
//   from the annihilation point to its face, by a polar angle from the Klein-Nishina
//   distribution at 511 keV restricted to angles up to scatter_max_angle_deg (the energy
//   window rejects photons that lost more energy: 90 deg leaves 256 keV), with a uniform
//   azimuth. The scattered photon must still reach its own face [ring: the ring, and the
//   new line must pass within the fan]; the LoR then misses the annihilation point.
// - Random coincidences: two unrelated photons, i.e. two points uniform on the two faces
//   [ring: two points uniform on the cylinder, redrawn until their line passes within
//   the fan].
// - [ring: the fan is tested on the line before blur; blur can move a recorded line up
//   to a few sigma beyond ring_fov_radius_mm.]
// - Positron range (optional): the annihilation point is the tracer position plus an
//   isotropic displacement whose length is exponential with mean positron_range_mm. Its
//   projection on any axis has the cusp-shaped, long-tailed profile measured for
//   positrons in matter (e.g. F-18 in water: mean range about 0.6 mm).
//
// Rates (RateModel):
// - geometric (default, physical): rates and fractions are defined at a reference state,
//   every tracer at the centre of the field of view (positron range off). There the camera
//   records lor_rate_per_s LoRs per second (Poisson), of which the fractions
//   scatter_fraction are scattered and random_fraction are randoms, the rest true.
//   Elsewhere the true and scattered rates of a tracer scale with
//   acceptance(position) / acceptance(centre) (the tracer's activity is fixed, the camera
//   sees less of it), while the random rate stays constant. A tracer on a 60 mm circle
//   about the centre thus gives about 17,000 LoRs/s at the default 20,000.
// - constant: the camera records exactly lor_rate_per_s LoRs per second (Poisson) with
//   exactly these fractions wherever the tracers are; each LoR's tracer is drawn by
//   activity share and its direction by rejection until both photons hit. Not physical
//   (sensitivity does not vary), but it reproduces benchmark set-ups that fix the rate
//   and the corrupt fraction (the standard scene of docs/reconstruction.md).
#pragma once

#include <Eigen/Core>
#include <string>

namespace peptflow::sim {

/// Standard deviation of a Gaussian of full width at half maximum 1 (1 / 2.3548...).
inline constexpr double kSigmaPerFwhm = 0.42466090014400953;  // 1 / (2 sqrt(2 ln 2))

/// How the recorded rate depends on where the tracers are (see the file comment).
enum class RateModel { geometric, constant };

/// The detectors: two parallel faces or a ring (see the file comment).
enum class CameraGeometry { faces, ring };

/// "faces", "ring".
const char* to_string(CameraGeometry geometry) noexcept;
/// Inverse of to_string; throws OptionError naming `option`.
CameraGeometry camera_geometry_from_string(const char* name, const char* option = "geometry");

/// The ring defaults, from io::EcatOptions{} (so the simulator and the ECAT reader agree):
/// radius + depth of interaction (419 mm), rings x spacing (232.8 mm), and the distance
/// from the axis reached by the reader's bins, R sin(pi bins / (2 N)) (296.3 mm).
double hrpp_ring_radius_mm() noexcept;
double hrpp_ring_length_mm() noexcept;
double hrpp_ring_fov_radius_mm() noexcept;

/// "geometric", "constant".
const char* to_string(RateModel model) noexcept;
/// Inverse of to_string; throws OptionError naming `option`.
RateModel rate_model_from_string(const char* name, const char* option = "rate_model");

/// Geometry and response of the synthetic camera. Defaults: the standard scene of
/// docs/reconstruction.md (faces 600 x 500 mm, 600 mm apart, blur sigma = 4 mm, 20,000 LoRs/s, 20 %
/// corrupt LoRs: 10 % scattered, 10 % random).
struct CameraOptions {
  /// Two faces (the fields separation_mm .. face_height_mm) or a ring (ring_*).
  CameraGeometry geometry = CameraGeometry::faces;
  /// Distance between the faces (mm): face 2 is the plane z = separation_mm.
  double separation_mm = 600.0;
  /// Extent of each face along x (mm): the face covers x in [0, face_width_mm].
  double face_width_mm = 600.0;
  /// Extent of each face along y (mm): the face covers y in [0, face_height_mm].
  double face_height_mm = 500.0;
  /// Ring: radius of the cylinder the endpoints lie on (mm).
  double ring_radius_mm = hrpp_ring_radius_mm();
  /// Ring: axial length of the detectors (mm), centred on z = 0.
  double ring_length_mm = hrpp_ring_length_mm();
  /// Ring: only lines passing within this distance of the axis are recorded (mm),
  /// in (0, ring_radius_mm].
  double ring_fov_radius_mm = hrpp_ring_fov_radius_mm();
  /// Full width at half maximum of the Gaussian blur of each endpoint's x and y (mm);
  /// 0 = perfect detector. Default: sigma = 4 mm.
  double blur_fwhm_mm = 4.0 / kSigmaPerFwhm;
  /// Recorded LoRs per second (true + scattered + random): with the tracers at the
  /// centre of the field of view (geometric rate model) or always (constant).
  double lor_rate_per_s = 20000.0;
  /// Whether the rate follows the geometric acceptance at the tracers' positions.
  RateModel rate_model = RateModel::geometric;
  /// Fraction of the recorded LoRs that are scattered (at the reference state).
  double scatter_fraction = 0.1;
  /// Fraction of the recorded LoRs that are random coincidences (at the reference state).
  double random_fraction = 0.1;
  /// Largest Compton scattering angle (degrees) the energy window lets through, (0, 180].
  double scatter_max_angle_deg = 90.0;
  /// Mean 3-D positron range (mm); 0 = annihilation at the tracer.
  double positron_range_mm = 0.0;

  /// Throws OptionError naming the first invalid field (not finite, not positive where a
  /// length or rate must be, fractions outside [0, 1] or summing above 1, blur not smaller
  /// than the faces [ring: than the ring's length], ring_fov_radius_mm above the radius).
  /// Only the fields of the chosen geometry are checked.
  void validate() const;

  /// sigma of the endpoint blur (mm).
  double blur_sigma_mm() const noexcept { return blur_fwhm_mm * kSigmaPerFwhm; }
  /// Centre of the field of view (mm, camera frame); the origin for the ring.
  Eigen::Vector3d centre() const noexcept {
    if (geometry == CameraGeometry::ring) return Eigen::Vector3d::Zero();
    return {0.5 * face_width_mm, 0.5 * face_height_mm, 0.5 * separation_mm};
  }
  /// True if `p` lies inside the field of view: the open box 0 < x < width,
  /// 0 < y < height, 0 < z < separation [ring: x^2 + y^2 < R^2, |z| < L/2]
  /// (acceptance(p) > 0 exactly there).
  bool in_field_of_view(const Eigen::Vector3d& p) const noexcept;
  /// The field of view in words for error messages, e.g. "(0, 600) x (0, 500) x (0, 600) mm".
  std::string field_of_view_text() const;

  /// Geometric acceptance at `p`: the probability that an isotropic back-to-back photon
  /// pair emitted at `p` hits both faces (their rectangles). Exact (closed form: the
  /// accepted lines are those through a rectangle of face 2, whose solid angle is a sum of
  /// four arctangents). 0 outside the slab 0 < z < separation. About 0.30 at the centre of
  /// the default camera. [ring: both photons hit the cylinder within |z| <= L/2 and the
  /// line passes within ring_fov_radius_mm of the axis; an integral over the transverse
  /// direction (2048 points, exact in closed form at the axis: (L/2) / sqrt(R^2 + L^2/4),
  /// 0.268 for the HR++), within 1e-4 elsewhere.]
  double acceptance(const Eigen::Vector3d& p) const noexcept;
};

}  // namespace peptflow::sim
