// peptflow/core/cancel.hpp - asking a long-running stage to stop.
//
// A stage whose Options carry a `CancelFlag cancel` polls it between chunks (never inside
// a chunk, so a stop costs at most one chunk's work) and, once the flag is set, throws
// peptflow::Cancelled after discarding what it has not committed. The caller owns the
// flag; a signal handler may set it (std::atomic<bool> is lock-free on every platform
// peptflow builds on, so setting it is async-signal-safe). No flag (nullptr): never
// cancelled.
#pragma once

#include <atomic>

#include "peptflow/core/error.hpp"

namespace peptflow {

/// The flag a stage polls; nullptr means "cannot be cancelled". Not owned.
using CancelFlag = const std::atomic<bool>*;

/// Throws Cancelled if `flag` is set.
inline void throw_if_cancelled(CancelFlag flag) {
  if (flag && flag->load(std::memory_order_relaxed)) throw Cancelled();
}

}  // namespace peptflow
