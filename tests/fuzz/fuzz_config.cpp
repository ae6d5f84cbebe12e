// libFuzzer target: the experiment configuration parser (config::parse_experiment), from
// text: no file is needed.
#include <cstdint>
#include <string>

#include "peptflow/config/experiment.hpp"
#include "peptflow/core/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)peptflow::config::parse_experiment(text, "/nonexistent/fuzz/experiment.ini");
  } catch (const peptflow::Error&) {
  }
  return 0;
}
