// libFuzzer target: the torque and speed CSV logs of power/measured.hpp, and the
// whole-revolution average over them (torque log as both the loaded torque and, read as a
// speed log, the speed).
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/power/measured.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("log.csv");
  const auto& path = file.write(data, size);
  using namespace peptflow::power;
  TimeSeries torque;
  try {
    torque = read_torque_log(path);
    (void)measured_power(torque, Signal::of(60.0), Signal::of(0.0));
  } catch (const peptflow::Error&) {
  }
  try {
    TimeSeries speed = read_speed_log(path);
    if (!torque.t_s.empty())
      (void)measured_power(torque, Signal::of(std::move(speed)), Signal::of(0.1));
  } catch (const peptflow::Error&) {
  }
  return 0;
}
