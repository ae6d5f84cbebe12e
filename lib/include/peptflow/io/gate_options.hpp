// peptflow/io/gate_options.hpp - how GATE's world axes map onto the camera frame.
#pragma once

#include <array>
#include <string>
#include <string_view>

namespace peptflow::io {

/// GATE's world axes mapped onto the camera frame: camera axis k is sign[k] times GATE axis
/// axis[k]. Identity by default. Written as three letters with optional signs, camera
/// x, y, z in order: "xyz" (identity), "yzx" (camera z along GATE x: the Forte model, whose
/// heads face each other along GATE's x, then has its faces normal to z as in the
/// Birmingham and ADAC frames), "-x+zy" ...
struct GateAxes {
  std::array<int, 3> axis{0, 1, 2};
  std::array<double, 3> sign{1, 1, 1};
};

/// Parses "xyz", "yzx", "-yzx", ... (each of x, y, z once, each optionally after + or -).
/// Throws OptionError naming `option` otherwise.
GateAxes gate_axes_from_string(std::string_view text, std::string_view option = "--gate-axes");
/// The inverse of gate_axes_from_string ("xyz", "-yzx").
std::string to_string(const GateAxes& axes);

}  // namespace peptflow::io
