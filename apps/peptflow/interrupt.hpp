// apps/peptflow/interrupt.hpp - Ctrl-C (SIGINT) and SIGTERM stop a run cleanly.
//
// main() installs a handler that only sets a flag; the library stages poll it (their
// Options' `cancel`, core/cancel.hpp) and the commands' own streaming loops call
// check_interrupted(). Either throws peptflow::Cancelled, which unwinds through the
// writers (uncommitted outputs are discarded: AtomicOutput removes its temporary file),
// and main() prints "peptflow: interrupted" and exits with 128 + the signal number (130
// for Ctrl-C). The handler is one-shot (SA_RESETHAND): a second Ctrl-C kills at once,
// leaving at most a temporary file that the next run of the same output removes.
#pragma once

#include "peptflow/core/cancel.hpp"

namespace peptflow::cli {

/// Installs the SIGINT/SIGTERM handler (once, from main).
void install_interrupt_handler();
/// The flag the handler sets, for a stage's Options::cancel.
CancelFlag interrupt_flag() noexcept;
/// The signal that set the flag (0 if none).
int interrupt_signal() noexcept;
/// Throws Cancelled if a signal has arrived.
inline void check_interrupted() { throw_if_cancelled(interrupt_flag()); }

}  // namespace peptflow::cli
