// peptflow/io/modular_options.hpp - geometry and clock of the Birmingham modular camera reader.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace peptflow::io {

/// Where one bucket (a module of 4 blocks x 8 segments x 4 planes of crystals) sits in the
/// camera frame: a crystal at in-module coordinates (u, v) is at origin + u * u_axis +
/// v * v_axis (mm). u runs along the blocks and segments, v across the planes.
struct ModularBucket {
  std::uint32_t bucket = 0;  ///< 0..31
  std::array<double, 3> origin{};
  std::array<double, 3> u_axis{};
  std::array<double, 3> v_axis{};
};

/// How to read a modular-camera file. The file says neither its tick length nor where the
/// modules stand: both must be given (the reader throws OptionError otherwise).
struct ModularOptions {
  /// Length of one time tick (ms). The time advances by 2 ticks per step of the 4-bit
  /// tag. Required: 0 means "not given".
  double tick_ms = 0;
  /// Placement of every bucket that has geometry (read_modular_geometry, or the example
  /// modular_pept_geometry()). Events with a bucket not listed are counted, never placed.
  std::vector<ModularBucket> buckets;
  /// In-module layout (pept's constants): u = block_pitch (2 - block) + u_offset -
  /// segment_width (7 - segment), v = plane_height * plane (mm).
  double block_pitch_mm = 91.0;
  double segment_width_mm = 6.25;
  double plane_height_mm = 13.5;
  double u_offset_mm = -23.625;

  /// Throws OptionError naming the first bad option (`modular.tick_ms` first).
  void validate() const;
};

}  // namespace peptflow::io
