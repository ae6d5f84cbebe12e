// peptflow/io/ecat_options.hpp - ring geometry and orientation of the ECAT HR++ reader.
#pragma once

#include <cstdint>

namespace peptflow::io {

/// Geometry of the ring and what to keep; defaults are the HR++ (ECAT 966) values.
struct EcatOptions {
  /// Inner radius of the detector ring (mm).
  double ring_radius_mm = 412.0;
  /// Mean depth of interaction added to the radius (mm).
  double depth_of_interaction_mm = 7.0;
  /// Axial distance between neighbouring rings (mm).
  double ring_spacing_mm = 4.85;
  /// Detector rings; z of ring k is ring_spacing (k - (rings - 1) / 2).
  std::uint32_t rings = 48;
  /// Detectors per ring (N); views are N / 2.
  std::uint32_t detectors_per_ring = 576;
  /// Bins (tangential positions) per view; |tang| must be below bins / 2.
  std::uint32_t bins = 288;
  /// Rotation of the ring frame about its axis (z) into the camera frame (degrees,
  /// counter-clockwise): the file does not say which way is up.
  double rotation_deg = 0.0;
  /// Delayed-window (random) events become LoRs too; by default they are only counted.
  bool keep_randoms = false;

  /// Throws OptionError naming the first bad option.
  void validate() const;
};

}  // namespace peptflow::io
