#include "interrupt.hpp"

#include <csignal>

namespace peptflow::cli {

namespace {
// The only process-wide state of the CLI: a signal handler cannot reach anything else.
std::atomic<bool> g_interrupted{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "set from a signal handler");

extern "C" void on_signal(int signo) {
  g_signal.store(signo, std::memory_order_relaxed);
  g_interrupted.store(true, std::memory_order_relaxed);
}
}  // namespace

void install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART | SA_RESETHAND;  // reads and writes go on; a 2nd signal kills
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

CancelFlag interrupt_flag() noexcept { return &g_interrupted; }

int interrupt_signal() noexcept { return g_signal.load(std::memory_order_relaxed); }

}  // namespace peptflow::cli
