// The CPUs a process may use: its affinity mask (sched_getaffinity), not the machine's count.
#include "peptflow/core/parallel.hpp"

#include <algorithm>
#include <thread>

#if defined(__linux__)
#include <sched.h>
#endif

namespace peptflow {

std::size_t available_cores() noexcept {
#if defined(__linux__)
  // A fixed cpu_set_t holds CPU_SETSIZE (1024) CPUs; on a larger machine the call fails
  // with EINVAL and the hardware count is used.
  cpu_set_t mask;
  CPU_ZERO(&mask);
  if (sched_getaffinity(0, sizeof mask, &mask) == 0) {
    const int n = CPU_COUNT(&mask);
    if (n > 0) return static_cast<std::size_t>(n);
  }
#endif
  return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace peptflow
