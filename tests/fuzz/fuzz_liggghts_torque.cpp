// libFuzzer target: the LIGGGHTS `fix ave/time` shell-torque log reader, and the shell
// power over whatever it read.
#include <cstdint>

#include "fuzz_util.hpp"
#include "peptflow/core/error.hpp"
#include "peptflow/io/liggghts.hpp"
#include "peptflow/power/shell_power.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static peptflow::fuzz::ScratchFile file("torque.txt");
  const auto& path = file.write(data, size);
  peptflow::io::TorqueReadOptions options;
  options.dt_s = 1e-5;
  try {
    const peptflow::io::TorqueSeries t = peptflow::io::read_torque_log(path, options);
    if (!t.time_s.empty())
      (void)peptflow::power::shell_power(t, 1.0, t.time_s.front() - 1.0, t.time_s.back(), 0.1);
  } catch (const peptflow::Error&) {
  }
  return 0;
}
